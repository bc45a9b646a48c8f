"""The simulated drivers' behaviour, whatever the engine: the force drive's lag and faults, the
arm's tracking of its commanded pose, the gel's frames with their rate and latency, and the pose
source. Each runs on a :class:`tacframe.sim.base.SimWorld`; an engine plugin subclasses them and
supplies its side (pushing the pads, a pad's contacts, following the commanded pose).

Each driver reads only what its real counterpart would measure; the controller sees nothing else.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from tacframe import ArmPose, GripperState, PoseSample, TactileFrame
from tacframe.geometry import matrix_from_rotvec, norm, rotvec_from_matrix, rpy_world
from tacframe.sim import gel
from tacframe.sim.base import SAMPLE_SLACK_S, SimWorld
from tacframe.sim.hand import R_HC, SIDES


class ForceGripper:
    """Two force-controlled pads. The applied force follows the command through a first-order
    lag (``time_constant_s``), as a current-controlled drive does. ``state().force_n`` is the
    mean of the two pads' measured normal contact forces, like a fingertip force sensor.

    An engine supplies :meth:`_drive` (push both pads with a force, N), :meth:`pad_forces_n` and
    :meth:`opening_m`."""

    def __init__(self, params: dict, ctx, world: SimWorld):
        self.world = world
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
        self._drive(self.applied_n)

    def _drive(self, force_n: float) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def pad_forces_n(self) -> tuple[float, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def opening_m(self) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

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
        left, right = self.pad_forces_n()
        return GripperState(1000.0 * self.opening_m(), 0.5 * (left + right), self.world.time_s,
                            self.fault)


class TrackingArm:
    """An arm whose commanded hand pose moves toward a goal at the commanded speeds, one physics
    step at a time; subclasses make the hand follow that pose (``_follow``)."""

    def __init__(self, params: dict, ctx, world: SimWorld):
        self.world = world
        self.max_ang_rad_s = math.radians(params["max_angular_speed_deg_s"])
        self.max_speed_m_s = params["max_speed_m_s"]
        self.speed_m_s = 0.0

    def open(self) -> None:
        pos, R = self.world.hand_pose0
        # The commanded position, now and at the goal, as (x, y, z) floats: the per-step motion
        # is a few scalar operations, cheaper as floats than as numpy calls.
        self.pos = self.goal_pos = tuple(float(v) for v in pos)
        self.R, self.goal_R = R.copy(), R.copy()             # the commanded rotation
        self._at_goal = True
        self._turning = False       # goal_R differs from R: a rotation still to go
        # self.R is replaced when the hand turns, never edited in place: the engines' _follow
        # keep its quaternion for as long as the same array comes back.
        self.world.add_step_hook(self._step)

    def close(self) -> None:
        self.world.remove_step_hook(self._step)     # the hand stays at its last commanded pose

    def _step(self, dt: float) -> None:
        if self._at_goal:
            return
        moved = False
        (gx, gy, gz), (px, py, pz) = self.goal_pos, self.pos
        sx, sy, sz = gx - px, gy - py, gz - pz
        dist = math.sqrt(sx * sx + sy * sy + sz * sz)
        if dist > 0:
            lim = self.speed_m_s * dt
            if dist <= lim:
                self.pos = self.goal_pos
            else:
                f = lim / dist
                self.pos = (px + sx * f, py + sy * f, pz + sz * f)
            moved = True
        if self._turning:
            rel = rotvec_from_matrix(self.goal_R @ self.R.T)
            ang = norm(rel)
            if ang > 0:
                lim = self.max_ang_rad_s * dt
                self.R = (self.goal_R.copy() if ang <= lim
                          else matrix_from_rotvec(rel * (lim / ang)) @ self.R)
                self._turning = not np.array_equal(self.goal_R, self.R)
                moved = True
        if moved:
            self._follow(self.pos, self.R)
        else:
            self._at_goal = True

    def _follow(self, pos: tuple, R: np.ndarray) -> None:  # pragma: no cover - abstract
        """Make the hand follow the commanded pose: ``pos`` (x, y, z) m, ``R`` R_GH."""
        raise NotImplementedError

    def pose(self) -> ArmPose:
        pos, R = self.world.hand_pose()
        return ArmPose(pos, R, self.world.time_s)

    def translate(self, delta_m: np.ndarray, speed_m_s: float) -> None:
        self.goal_pos = tuple(g + d for g, d in zip(self.goal_pos,
                                                    np.asarray(delta_m, dtype=float).tolist()))
        self.speed_m_s = min(abs(float(speed_m_s)), self.max_speed_m_s)
        self._at_goal = False

    def rotate(self, rpy_rad: np.ndarray) -> None:
        self.goal_R = rpy_world(np.asarray(rpy_rad, dtype=float)) @ self.goal_R
        self._turning = not np.array_equal(self.goal_R, self.R)
        self._at_goal = False

    def stop(self) -> None:
        self.goal_pos, self.goal_R = self.pos, self.R.copy()
        self._at_goal, self._turning = True, False


class GelSensor:
    """A Tac3D-like gel on one pad: 20 x 20 markers, frames at ``rate_hz`` with latency and noise.

    The field comes from the engine-independent gel model (tacframe.sim.gel), fed with the
    engine's contacts on the pad (:meth:`contacts_C`) and the object's pose relative to the pad.
    """

    def __init__(self, params: dict, ctx, world: SimWorld):
        self.world = world
        world.claim_pad(params["pad"], ctx.role)
        self.side = SIDES[params["pad"]]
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
        while self._queue and self._queue[0][0] <= t + SAMPLE_SLACK_S:
            self._latest = self._queue.popleft()[1]
        return self._latest

    def _sample(self, t: float) -> float:
        if t + SAMPLE_SLACK_S < self._next_t:
            return self._next_t
        self._next_t += self.period_s
        frame = self.measure(t)
        self._queue.append((t + self.latency_s, frame))
        return self._next_t

    def contacts_C(self, o_C: np.ndarray, R_GC: np.ndarray):  # pragma: no cover - abstract
        """The engine's contacts on this pad, in C: (positions (K, 2) mm in the face, forces on
        the pad (K, 3) N of the points that press it, and the force-weighted normal from the pad
        to the object if ``self.normals``, else None)."""
        raise NotImplementedError

    def measure(self, t: float) -> TactileFrame:
        t0 = time.perf_counter()
        w = self.world
        o_C, R_GC = w.pad_pose(self.side)
        R_GC = R_GC @ self.R_HC          # the link frame is aligned with H; C adds the pad's axes
        x, force, normal_C = self.contacts_C(o_C, R_GC)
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


class PoseSource:
    """Ground truth R_HO and the macroscopic slip, with optional noise and latency.

    Slip is the displacement, in the pad plane, of the object point that sat at the grasp centre
    when the source opened: pivoting about the grasp leaves it near zero; sliding does not.
    """

    def __init__(self, params: dict, ctx, world: SimWorld):
        self.world = world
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

    def _sample(self, t: float) -> float:
        if t + SAMPLE_SLACK_S < self._next_t:
            return self._next_t
        self._next_t += self.period_s
        self._queue.append((t + self.latency_s, self._measure(t)))
        return self._next_t

    def read(self) -> PoseSample | None:
        t = self.world.time_s
        while self._queue and self._queue[0][0] <= t + SAMPLE_SLACK_S:
            self._latest = self._queue.popleft()[1]
        return self._latest
