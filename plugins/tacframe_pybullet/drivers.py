"""Gripper, tactile sensors and pose source on the PyBullet world (the arms: arms.py).

Each driver reads only what its real counterpart would measure; the controller sees nothing else.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np
import pybullet as pb

from tacframe import GripperState, PoseSample, TactileFrame
from tacframe.errors import ConfigError
from tacframe.geometry import matrix_from_rotvec
from tacframe.sim import gel
from tacframe_pybullet.world import LEFT, R_HC, RIGHT, PyBulletWorld


def _world(ctx, role: str) -> PyBulletWorld:
    if not isinstance(ctx.world, PyBulletWorld):
        raise ConfigError("needs the pybullet world: add `world: {driver: pybullet}`", key=role)
    return ctx.world


def pad_contacts(world: PyBulletWorld, side: int):
    """PyBullet's contact points between the object (A) and one pad (B)."""
    return pb.getContactPoints(bodyA=world.object_body, bodyB=world.hand, linkIndexB=side,
                               physicsClientId=world.client)


def pad_normal_force(world: PyBulletWorld, side: int) -> float:
    return float(sum(cp[9] for cp in pad_contacts(world, side)))


class SimGripper:
    """Two force-controlled pads (TORQUE_CONTROL on prismatic joints).

    The applied force follows the command through a first-order lag (``time_constant_s``), as a
    current-controlled drive does. ``state().force_n`` is the mean of the two pads' measured
    normal contact forces, like a fingertip force sensor; it equals the command within the
    tolerance documented in docs/simulation.md once the grasp has settled.
    """

    def __init__(self, params: dict, ctx):
        self.world = _world(ctx, ctx.role)
        self.tau = params["time_constant_s"]
        self.target_n = None
        self.applied_n = None
        self.fault: str | None = None

    def open(self) -> None:
        if self.applied_n is None:
            self.applied_n = self.target_n = self.world.grasp_force_n
        self.world.remove_step_hook(self._step)      # a reopen does not double the drive
        self.world.add_step_hook(self._step)

    def _step(self, dt: float) -> None:
        a = 1.0 if self.tau <= 0 else min(1.0, dt / self.tau)
        self.applied_n += a * (self.target_n - self.applied_n)
        w = self.world
        states = pb.getJointStates(w.hand, (LEFT, RIGHT), physicsClientId=w.client)
        # Fingers closed on nothing: the drive stops at its travel end rather than push on.
        forces = [0.0 if (st[0] <= 0.0005 and self.applied_n > 0) else -self.applied_n
                  for st in states]
        pb.setJointMotorControlArray(w.hand, (LEFT, RIGHT), pb.TORQUE_CONTROL, forces=forces,
                                     physicsClientId=w.client)

    def close(self) -> None:
        """Keeps the grip: the pads stay under force for as long as the world runs."""

    def set_force(self, force_n: float) -> None:
        if self.fault is None:                 # a faulted drive takes no commands
            self.target_n = float(force_n)

    def release(self) -> None:
        self.target_n = -2.0   # a small opening force (the explicit command, even on a fault)

    def inject_fault(self, reason: str = "overcurrent") -> None:
        """For tests of fault handling: the drive reports ``reason`` and, like a self-locking
        gripper (and the CAN device), keeps its torque; ``clear_fault()`` resets it."""
        self.fault = reason

    def clear_fault(self) -> None:
        self.fault = None

    def state(self) -> GripperState:
        w = self.world
        forces = [pad_normal_force(w, s) for s in (LEFT, RIGHT)]
        q = [pb.getJointState(w.hand, s, physicsClientId=w.client)[0] for s in (LEFT, RIGHT)]
        return GripperState(1000.0 * (q[0] + q[1]), 0.5 * (forces[0] + forces[1]), w.time_s,
                            self.fault)


class SimTactileSensor:
    """A Tac3D-like gel on one pad: 20 x 20 markers, frames at ``rate_hz`` with latency and noise.

    The field comes from the engine-independent gel model (tacframe.sim.gel), fed with
    PyBullet's contact manifold on the pad and the object's pose relative to the pad.
    """

    def __init__(self, params: dict, ctx):
        self.world = _world(ctx, ctx.role)
        self.side = {"left": LEFT, "right": RIGHT}[params["pad"]]
        self.role = ctx.role
        g = gel.GelParams(rows=params["rows"], cols=params["cols"], pitch_mm=params["pitch_mm"],
                          normal_stiffness_n_per_mm=params["normal_stiffness_n_per_mm"],
                          shear_stiffness_n_per_mm=params["shear_stiffness_n_per_mm"],
                          contact_radius_mm=params["contact_radius_mm"],
                          friction=params["gel_friction"],
                          coupling_length_mm=params["coupling_length_mm"])
        self.pad = gel.GelPad(g, np.random.default_rng([ctx.seed, self.side, 7]),
                              params["noise_mm"], params["dropout_fraction"], params["normals"])
        self.normals = params["normals"]
        self.period_s = 1.0 / params["rate_hz"]
        self.latency_s = params["latency_s"]
        self.grid3 = np.column_stack([self.pad.grid, np.zeros(len(self.pad.grid))])
        self.R_HC = R_HC[self.side]
        self._queue: deque = deque()
        self._latest: TactileFrame | None = None
        self._index = 0
        self._next_t = 0.0
        self.compute_s: list[float] = []

    def open(self) -> None:
        self._next_t = self.world.time_s
        self.world.add_sampler(self._sample)

    def close(self) -> None:
        self.world.remove_sampler(self._sample)
        self._queue.clear()

    def zero(self) -> None:
        """The simulated gel has its unloaded reference by construction."""

    def read(self) -> TactileFrame | None:
        t = self.world.time_s
        while self._queue and self._queue[0][0] <= t + 1e-12:
            self._latest = self._queue.popleft()[1]
        return self._latest

    def _sample(self, t: float) -> None:
        if t + 1e-12 < self._next_t:
            return
        self._next_t += self.period_s
        frame = self.measure(t)
        self._queue.append((t + self.latency_s, frame))

    def measure(self, t: float) -> TactileFrame:
        t0 = time.perf_counter()
        w = self.world
        o_C, R_GC = w.pad_pose(self.side)
        R_GC = R_GC @ self.R_HC          # the link frame is aligned with H; C adds the pad's axes
        cps = pad_contacts(w, self.side)
        # Per contact point, in C (mm, N): positionOnB, and the whole contact force on the pad:
        # the normal force along -n (n points from the pad to the object; on a curved object it
        # tilts off the pad's normal) plus the lateral friction, which PyBullet reports as the
        # force on B, the pad (checked by pushing a held object: tests/plugins/pybullet). The
        # flat gel is pressed by the part along -z_C and sheared by the part in its plane.
        rows = [cp for cp in cps if cp[9] > 0]
        if rows:
            a = np.array([(*cp[6], *cp[7], *cp[11], *cp[13], cp[9], cp[10], cp[12])
                          for cp in rows])
            x = (a[:, 0:3] - o_C) @ R_GC * 1000.0
            force = (a[:, 3:6] * -a[:, 12:13] + a[:, 6:9] * a[:, 13:14]
                     + a[:, 9:12] * a[:, 14:15]) @ R_GC
            pressing = force[:, 2] < 0
            x, force = x[pressing, :2], force[pressing]
            normal_C = (a[pressing, 12] @ a[pressing, 3:6] @ R_GC   # pad -> object, by force
                        if self.normals else None)
        else:
            x, force, normal_C = np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(3)
        pos_K, R_GK = w.object_pose()
        reading = self.pad.measure(x, force, R_GC.T @ R_GK, R_GC.T @ (pos_K - o_C) * 1000.0,
                                   normal_C)
        self._index += 1
        d = reading.displacements_mm
        frame = TactileFrame(self.role, self._index, t, self.grid3 + d, d, reading.valid,
                             forces_n=reading.forces_n, normals=reading.normals,
                             extras={"stuck_fraction": reading.stuck_fraction,
                                     "normal_force_n": reading.normal_force_n,
                                     "reference_mm": self.grid3})
        self.compute_s.append(time.perf_counter() - t0)
        return frame


class SimPoseSource:
    """Ground truth R_HO and the macroscopic slip, with optional noise and latency.

    Slip is the displacement, in the pad plane, of the object point that sat at the grasp centre
    when the source opened: pivoting about the grasp leaves it near zero; sliding does not.
    """

    def __init__(self, params: dict, ctx):
        self.world = _world(ctx, ctx.role)
        self.noise_deg = params["noise_deg"]
        self.latency_s = params["latency_s"]
        self.period_s = 1.0 / params["rate_hz"]
        self.rng = np.random.default_rng([ctx.seed, 11])
        self._queue: deque = deque()
        self._latest = None

    def open(self) -> None:
        pos_h, R_GH = self.world.hand_pose()
        pos_o, R_GK = self.world.object_pose()
        self.grasp_K = R_GK.T @ (pos_h - pos_o)
        self._next_t = self.world.time_s
        self.world.add_sampler(self._sample)
        self._sample(self.world.time_s)

    def close(self) -> None:
        self.world.remove_sampler(self._sample)

    def _measure(self, t: float) -> PoseSample:
        pos_h, R_GH = self.world.hand_pose()
        pos_o, R_GK = self.world.object_pose()
        R_HO = R_GH.T @ R_GK
        if self.noise_deg > 0:
            R_HO = matrix_from_rotvec(self.rng.normal(0, math.radians(self.noise_deg), 3)) @ R_HO
        gap = R_GH.T @ (pos_o + R_GK @ self.grasp_K - pos_h)
        slip_mm = 1000.0 * math.hypot(gap[0], gap[2])
        return PoseSample(R_HO, t, slip_mm, position_m=pos_o)

    def _sample(self, t: float) -> None:
        if t + 1e-12 < self._next_t:
            return
        self._next_t += self.period_s
        self._queue.append((t + self.latency_s, self._measure(t)))

    def read(self) -> PoseSample | None:
        t = self.world.time_s
        while self._queue and self._queue[0][0] <= t + 1e-12:
            self._latest = self._queue.popleft()[1]
        return self._latest
