"""What every simulated rig does the same way, whatever its engine: the world's clock and step
hooks, the initial layout, and the drivers' behaviour (the force drive's lag and faults, the
arm's tracking of its commanded pose, the gel's frames with their rate and latency, the pose
source). An engine plugin subclasses these and supplies the engine's side: stepping, the
contacts on a pad, the pads' forces, and the hand's and object's poses.

Each driver reads only what its real counterpart would measure; the controller sees nothing else.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from tacframe import ArmPose, GripperState, PoseSample, TactileFrame
from tacframe.geometry import (matrix_from_rotvec, norm, rot_y, rotvec_from_matrix, rpy_world)
from tacframe.sim import gel
from tacframe.sim.hand import HAND_START_M, R_HC, SIDES

# A sample due at time t is taken at the first step whose time reaches t within this (s): the
# steps' times are products of the step count and dt, and round.
SAMPLE_SLACK_S = 1e-12


class SimWorld:
    """The shared resource of a simulated rig: a fixed-step clock with hooks before each physics
    step (drives, arms) and samplers after it (sensors). Subclasses build the scene in ``open``
    and step the engine in :meth:`_physics_step`; they set ``R_KO`` (the object's canonical frame
    K from its base frame O) and ``hand_pose0`` (the hand's pose once grasped)."""

    def __init__(self, params: dict, ctx) -> None:
        self.p = params
        self.seed = int(ctx.seed)
        self.rng = np.random.default_rng(self.seed)
        self.time_s = 0.0
        self.dt = float(params["time_step_s"])
        task = (ctx.config or {}).get("task") or {}
        first = (task.get("phases") or [task])[0] if isinstance(task, dict) else {}
        scenario = params["scenario"]
        if scenario == "auto":
            scenario = (first or {}).get("scenario") or task.get("scenario") or "air"
        self.scenario = scenario
        # The grip's safe range (safety.grip_force_n), for the feasibility check.
        from tacframe.config import SAFETY_PARAMS
        from tacframe.params import default_of
        safety = (ctx.config or {}).get("safety") or {}
        self.force_range_n = safety.get("grip_force_n") or default_of(SAFETY_PARAMS,
                                                                         "grip_force_n")
        self.grasp_plan = None
        # What a planned grasp's explanation needs, and its levers (sim.feasibility.check).
        self.grasp_physics = None
        self.grasp_levers_m: dict | None = None
        self.grasp_object: dict | None = None
        self._step_hooks: list = []       # called before every physics step
        self._samplers: list = []         # called after a physics step once one is due
        self._sample_due = -math.inf      # the earliest time a sampler asked to be called at
        self.last_picture: str | None = None
        self.steps = 0
        self.forget_readings()

    # -- the object's file ------------------------------------------------------------------
    def object_urdf(self) -> str:
        """The URDF ``world.object`` loads from (tacframe.sim.mesh.object_urdf); a bare mesh's
        is removed by :meth:`release_files`."""
        from tacframe.sim.mesh import object_urdf
        path, self._files = object_urdf(self.p["object"], self.p["object_mass_kg"])
        return path

    def release_files(self) -> None:
        files, self._files = getattr(self, "_files", None), None
        if files is not None:
            files.cleanup()

    # -- time ------------------------------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        """Step the physics for ``dt_s``: before each step the step hooks, after it the samplers
        once one is due. A sampler ``fn(t)`` samples if it is due at ``t`` and returns the time
        it is next due at; the samplers are called together, each sampling only when due, so
        that between those times the loop calls none of them."""
        dt, hooks, samplers, physics_step = self.dt, self._step_hooks, self._samplers, \
            self._physics_step                   # this loop runs every physics step
        for _ in range(max(1, int(round(dt_s / dt)))):
            for hook in hooks:
                hook(dt)
            physics_step()
            self.steps += 1
            t = self.time_s = self.steps * dt
            if t + SAMPLE_SLACK_S >= self._sample_due:
                self._sample_due = min([sampler(t) for sampler in samplers], default=math.inf)

    def _physics_step(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def forget_readings(self) -> None:
        """Drop :meth:`step_cached`'s readings, as a new scene is built."""
        self._read_at: tuple[int, dict] = (-1, {})

    def step_cached(self, key, read):
        """``read()``, kept under ``key`` for the physics step it was read at once the world
        runs: the gripper's measured force and the tactile frames read a pad's contacts at the
        same step. Before the first step (the grasp closing, the scene set up) it reads afresh."""
        if not self.steps:
            return read()
        step, readings = self._read_at
        if step != self.steps:
            readings = {}
            self._read_at = (self.steps, readings)
        value = readings.get(key)
        if value is None:
            value = readings[key] = read()
        return value

    def explain_grasp(self, force_n: float) -> str | None:
        """Why a planned grasp (a URDF object's) cannot hold at ``force_n``, or None
        (tacframe.sim.feasibility.explain; tacframe.interfaces.ExplainsGrasp)."""
        if self.grasp_plan is None or self.grasp_physics is None:
            return None
        from tacframe.sim.feasibility import explain
        loads = (self.pad_normal_force(0), self.pad_normal_force(1))
        return explain(self.grasp_plan, lever_m=self.grasp_levers_m["gravity"], force_n=force_n,
                       scenario=self.scenario, loads_n=loads, **self.grasp_physics)

    def explain_drop(self, floor_n: float) -> str | None:
        """Whether the pads still hold the object the tactile sensors lost, each carrying at
        least ``floor_n`` (tacframe.sim.feasibility.still_held; tacframe.interfaces.ExplainsDrop)."""
        from tacframe.sim.feasibility import still_held
        return still_held((self.pad_normal_force(0), self.pad_normal_force(1)), floor_n)

    def grasp_report(self) -> dict | None:
        """The planned grasp of a URDF object for the run's record (tacframe.sim.grasp.GraspPlan
        .summary; tacframe.interfaces.ReportsGrasp), with the object as measured and the
        feasibility check's quantities (tacframe.sim.feasibility.margins) once it has run; or
        None."""
        if self.grasp_plan is None:
            return None
        report = self.grasp_plan.summary()
        if self.grasp_physics is not None:
            from tacframe.sim.feasibility import margins
            report["object"] = self.grasp_object
            report["margins"] = margins(self.grasp_plan, levers_m=self.grasp_levers_m,
                                        force_range_n=self.force_range_n,
                                        scenario=self.scenario, **self.grasp_physics)
        return report

    def table_offset_m(self) -> np.ndarray | None:
        """Where a planned grasp (a URDF object's) meets the table, from the grasp centre, world
        frame, m (tacframe.sim.feasibility.check; tacframe.interfaces.PlansGrasp), or None."""
        if self.grasp_levers_m is None:
            return None
        return np.array(self.grasp_levers_m["table_offset"], dtype=float)

    def pad_normal_force(self, side: int) -> float:  # pragma: no cover - abstract
        """The normal load between one pad and the object in the engine (N)."""
        raise NotImplementedError

    def save_picture(self, render) -> None:
        """``render(world, path)`` to ``world.picture_path`` if one is set; a picture never
        fails a run."""
        if not self.p["picture_path"]:
            return
        try:
            self.last_picture = render(self, self.p["picture_path"])
        except Exception as exc:
            print(f"{type(self).__module__}: could not render the picture: {exc}")

    def set_gravity(self, g_m_s2) -> None:  # pragma: no cover - abstract
        """Gravity in the world frame (m/s²), e.g. (0, 0, 0) for a test of the grasp alone."""
        raise NotImplementedError

    def add_step_hook(self, fn) -> None:
        self._step_hooks.append(fn)

    def add_sampler(self, fn) -> None:
        self._samplers.append(fn)
        self._sample_due = -math.inf           # asked at the next step when it is next due

    def remove_sampler(self, fn) -> None:
        if fn in self._samplers:
            self._samplers.remove(fn)

    def remove_step_hook(self, fn) -> None:
        if fn in self._step_hooks:
            self._step_hooks.remove(fn)

    # -- the initial grasp -------------------------------------------------------------------
    def initial_layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(hand position, R_GH, R_HO) at the start, for the scenario. The grasp point is offset
        from the centre of mass along the long axis by ``grasp_offset_fraction`` of the length,
        so the longer, heavier side is toward +x_H; gravity then turns the object about +y_H."""
        tilt = self.p["contact_tilt_deg"] if self.scenario == "contact" else self.p["air_tilt_deg"]
        R_HO = rot_y(math.radians(-tilt)) @ self.R_KO     # R_HK R_KO: O is the base link's frame
        return np.array(HAND_START_M, dtype=float), np.eye(3), R_HO

    def grasp_x_m(self, length_m: float) -> float:
        """The grasp point along the long axis from the model's centre of mass (m): on the -x
        side, which the tilt lowers; in contact with the long end down, on the +x side."""
        offset = self.p["grasp_offset_fraction"] * length_m
        if self.scenario == "contact" and self.p["contact_end"] == "long":
            offset = -offset
        return -offset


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
