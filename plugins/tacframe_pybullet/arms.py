"""The arms on the PyBullet world: the floating base and the Franka Panda.

Both move the hand toward a goal pose at the commanded speeds, one physics step at a time; they
differ in what makes the hand follow: a constraint to the world, or a Panda's joints through IK.
"""
from __future__ import annotations

import os

import numpy as np
import pybullet as pb

from tacframe.errors import ConfigError
from tacframe.sim.drivers import TrackingArm
from tacframe_pybullet.drivers import _world
from tacframe_pybullet.world import quat


class _TrackingArm(TrackingArm):
    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))


class FloatingArm(_TrackingArm):
    """The hand on a fixed constraint to the world whose pose tracks the commanded one."""

    _sent = (None, None)            # the last rotation followed, and its quaternion

    def _follow(self, pos, R: np.ndarray) -> None:
        # The commanded rotation is replaced when it turns, never edited in place: the same
        # array as last time keeps its quaternion (most steps only translate).
        if R is not self._sent[0]:
            self._sent = (R, quat(R))
        w = self.world
        pb.changeConstraint(w.hand_constraint, list(pos), self._sent[1],
                            maxForce=w.p["arm_max_force_n"], physicsClientId=w.client)


PANDA_URDF = "franka_panda/panda.urdf"      # from pybullet_data, which ships with pybullet
PANDA_ARM_JOINTS = tuple(range(7))
PANDA_EE_LINK = 11                           # panda_grasptarget
PANDA_REST = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
R_EE_H = np.diag([1.0, -1.0, -1.0])          # H in the grasp target's frame: z toward the palm


class PandaArm(_TrackingArm):
    """A Franka Panda (pybullet_data's URDF) carrying the hand at its grasp target, link 11.

    Each physics step the commanded hand pose goes through PyBullet's damped-least-squares IK
    (joint limits, ranges and a rest pose in the null space) to position-controlled joints with
    the Panda's rated torques. The hand hangs on the grasp target by a fixed constraint; the
    Panda's own links do not collide (its fingers would need the real finger geometry; the
    tacframe pads do the touching). ``pose()`` reads the hand itself, as the FloatingArm does.
    """

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx)
        self.base_m = np.asarray(params["base_position_m"], float)
        self.gain = params["position_gain"]
        self.iterations = params["ik_iterations"]
        self.role = ctx.role
        self.body = None
        self.ik_error_m = 0.0

    def open(self) -> None:
        import pybullet_data
        w, c = self.world, self.world.client
        if self.body is None:
            self.body = pb.loadURDF(os.path.join(pybullet_data.getDataPath(), PANDA_URDF),
                                    self.base_m.tolist(), useFixedBase=True, physicsClientId=c)
            for j in range(-1, pb.getNumJoints(self.body, physicsClientId=c)):
                pb.setCollisionFilterGroupMask(self.body, j, 0, 0, physicsClientId=c)
            # Null-space IK wants its lists over every movable joint (the arm's 7 and the
            # fingers' 2); the fingers rest half open and are never driven.
            info = [pb.getJointInfo(self.body, j, physicsClientId=c)
                    for j in range(pb.getNumJoints(self.body, physicsClientId=c))]
            movable = [i for i in info if i[2] != pb.JOINT_FIXED]
            self.lower = [i[8] for i in movable]
            self.upper = [i[9] for i in movable]
            self.ranges = [u - l for l, u in zip(self.lower, self.upper)]
            self.rest = list(PANDA_REST) + [0.5 * (i[8] + i[9]) for i in movable[7:]]
            self.max_torque = [info[j][10] for j in PANDA_ARM_JOINTS]
            pos, R = w.hand_pose0
            for j, v in zip(PANDA_ARM_JOINTS, PANDA_REST):
                pb.resetJointState(self.body, j, v, physicsClientId=c)
            # Place the arm on the hand: null-space IK from the rest pose picks an elbow-up
            # configuration within the limits; plain IK from there makes it exact.
            for null_space in (True,) * 10 + (False,) * 10:
                for j, v in zip(PANDA_ARM_JOINTS, self._ik(pos, R, null_space)):
                    pb.resetJointState(self.body, j, v, physicsClientId=c)
            err = self._ee_position_error(pos)
            if err > 1e-3:
                raise ConfigError(f"the Panda at {self.base_m.tolist()} cannot reach the hand's "
                                  f"start pose (off by {err * 1000:.1f} mm)",
                                  key=f"{self.role}.base_position_m")
            w.attach_hand(self.body, PANDA_EE_LINK, R_EE_H)
            self._follow(pos, R)
        super().open()

    def _ik(self, pos: np.ndarray, R_GH: np.ndarray, null_space: bool = False) -> list[float]:
        """Joint targets for the hand at (pos, R_GH). PyBullet's IK starts from the current joint
        state, so small steps stay in the configuration the placement chose; its null-space
        variant keeps the rest pose but lands about a millimetre off, so it only places."""
        extra = dict(lowerLimits=self.lower, upperLimits=self.upper, jointRanges=self.ranges,
                     restPoses=self.rest) if null_space else {}
        q = pb.calculateInverseKinematics(
            self.body, PANDA_EE_LINK, [float(v) for v in pos], quat(R_GH @ R_EE_H.T),
            maxNumIterations=self.iterations, residualThreshold=1e-6,
            physicsClientId=self.world.client, **extra)
        return list(q[:len(PANDA_ARM_JOINTS)])

    def _ee_position_error(self, pos: np.ndarray) -> float:
        ls = pb.getLinkState(self.body, PANDA_EE_LINK, computeForwardKinematics=True,
                             physicsClientId=self.world.client)
        return float(np.linalg.norm(np.asarray(ls[4]) - pos))

    def _follow(self, pos, R: np.ndarray) -> None:
        pb.setJointMotorControlArray(self.body, PANDA_ARM_JOINTS, pb.POSITION_CONTROL,
                                     targetPositions=self._ik(pos, R), forces=self.max_torque,
                                     positionGains=[self.gain] * len(PANDA_ARM_JOINTS),
                                     physicsClientId=self.world.client)

    def counters(self) -> dict:
        return {"joint_positions_rad": [round(st[0], 5) for st in pb.getJointStates(
            self.body, PANDA_ARM_JOINTS, physicsClientId=self.world.client)]}
