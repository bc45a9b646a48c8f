"""Gripper, tactile sensors and pose source on the PyBullet world (the arms: arms.py).

The drivers' behaviour is the simulated rig's (tacframe.sim.drivers); this is PyBullet's side of it.
Each driver reads only what its real counterpart would measure; the controller sees nothing else.
"""
from __future__ import annotations

import numpy as np
import pybullet as pb

from tacframe.errors import world_needed
from tacframe.sim.drivers import ForceGripper, GelSensor, PoseSource
from tacframe.sim.hand import PAD_TRAVEL_END_M
from tacframe_pybullet.world import (LEFT, RIGHT, PyBulletWorld, friction_on_pad_sign,
                                    pad_contacts, pad_normal_force)


def _world(ctx, role: str) -> PyBulletWorld:
    if not isinstance(ctx.world, PyBulletWorld):
        raise world_needed("pybullet", role)
    return ctx.world


class SimGripper(ForceGripper):
    """Two force-controlled pads (TORQUE_CONTROL on prismatic joints); the measured force is
    within the tolerance docs/simulation.md gives of the command once the grasp has settled."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))

    def _drive(self, force_n: float) -> None:
        w = self.world
        states = pb.getJointStates(w.hand, (LEFT, RIGHT), physicsClientId=w.client)
        # Fingers closed on nothing: the drive stops at its travel end rather than push on.
        forces = [0.0 if (st[0] <= PAD_TRAVEL_END_M and force_n > 0) else -force_n
                  for st in states]
        pb.setJointMotorControlArray(w.hand, (LEFT, RIGHT), pb.TORQUE_CONTROL, forces=forces,
                                     physicsClientId=w.client)

    def pad_forces_n(self) -> tuple[float, float]:
        return pad_normal_force(self.world, LEFT), pad_normal_force(self.world, RIGHT)

    def opening_m(self) -> float:
        w = self.world
        return sum(pb.getJointState(w.hand, s, physicsClientId=w.client)[0] for s in (LEFT, RIGHT))


class SimTactileSensor(GelSensor):
    """The gel on one pad, fed with PyBullet's contact manifold on it."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))

    def contacts_C(self, o_C: np.ndarray, R_GC: np.ndarray):
        # Per contact point, in C (mm, N): positionOnB, and the whole contact force on the pad:
        # the normal force along -n (n points from the pad to the object; on a curved object it
        # tilts off the pad's normal) plus the lateral friction. The flat gel is pressed by the
        # part along -z_C and sheared by the part in its plane.
        rows = [cp for cp in pad_contacts(self.world, self.side) if cp[9] > 0]
        if not rows:
            return np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(3)
        a = np.array([(*cp[6], *cp[7], *cp[11], *cp[13], cp[9], cp[10], cp[12]) for cp in rows])
        x = (a[:, 0:3] - o_C) @ R_GC * 1000.0
        sign = friction_on_pad_sign(a[:, 3:6], a[:, 6:9], a[:, 9:12])[:, None]
        force = (a[:, 3:6] * -a[:, 12:13] + a[:, 6:9] * (a[:, 13:14] * sign)
                 + a[:, 9:12] * (a[:, 14:15] * sign)) @ R_GC
        pressing = force[:, 2] < 0
        x, force = x[pressing, :2], force[pressing]
        normal_C = (a[pressing, 12] @ a[pressing, 3:6] @ R_GC   # pad -> object, by force
                    if self.normals else None)
        return x, force, normal_C


class SimPoseSource(PoseSource):
    """Ground truth R_HO and the macroscopic slip (tacframe.sim.drivers.PoseSource)."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))
