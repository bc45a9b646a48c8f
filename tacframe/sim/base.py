"""What every simulated world does the same way, whatever its engine: the clock with its step
hooks and samplers, the readings kept for a step, the initial layout, and the planned grasp's
explanations. An engine plugin subclasses :class:`SimWorld` and supplies the engine's side:
building the scene, stepping, the contacts on a pad, the pads' forces, and the hand's and
object's poses. The simulated drivers that run on it are :mod:`tacframe.sim.drivers`.
"""
from __future__ import annotations

import math

import numpy as np

from tacframe.geometry import rot_y
from tacframe.sim.hand import HAND_START_M

# A sample due at time t is taken at the first step whose time reaches t within this (s): the
# steps' times are products of the step count and dt, and round.
SAMPLE_SLACK_S = 1e-12


def turn_about_closing_deg(phase: dict) -> float:
    """The first phase's turn to its target about the closing axis (the hand's y), in degrees,
    signed: what the grasp planner plans a section's pivot axis through
    (tacframe.sim.facemap.turn_tilt_deg). 0 where the phase names no target, or its pivot axis is
    not the closing axis."""
    target = phase.get("target_deg")
    axis = np.asarray(phase.get("pivot_axis_hand") or [0.0, 1.0, 0.0], dtype=float)
    if not isinstance(target, (int, float)) or not np.isfinite(axis).all() \
            or abs(axis[1]) < 0.99 * np.linalg.norm(axis):
        return 0.0
    return float(target) * math.copysign(1.0, axis[1])


def success_tolerance_of(phase: dict) -> float:
    """The first phase's success window (task.success_tolerance_deg, or its default), degrees."""
    from tacframe.method.params import TASK_PARAMS
    from tacframe.params import default_of
    tolerance = phase.get("success_tolerance_deg")
    return float(tolerance) if isinstance(tolerance, (int, float)) else float(
        default_of(TASK_PARAMS, "success_tolerance_deg"))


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
        self.turn_deg = turn_about_closing_deg(first or {})
        self.success_tolerance_deg = success_tolerance_of(first or {})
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
        self._gel_roles: dict[str, str] = {}   # pad name -> the tactile role whose gel it is
        self.forget_readings()

    def claim_pad(self, pad: str, role: str) -> None:
        """A pad carries one gel: a second tactile sensor on it is a config error naming its
        key (the two would read the same contacts, and the other pad's none)."""
        other = self._gel_roles.setdefault(pad, role)
        if other != role:
            from tacframe.errors import ConfigError
            raise ConfigError(f"the {pad} pad's gel is already {other}: give each tactile "
                              "sensor its own pad", key=f"{role}.pad")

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
    def initial_layout(self, tilt_deg: float | None = None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(hand position, R_GH, R_HO) at the start, for the scenario. The grasp point is offset
        from the centre of mass along the long axis by ``grasp_offset_fraction`` of the length,
        so the longer, heavier side is toward +x_H; gravity then turns the object about +y_H.
        ``tilt_deg``: the long axis's tilt instead of the scenario's (``contact_tilt_deg``,
        ``air_tilt_deg``): a file object in contact laid out steeper
        (tacframe.sim.rolls.planned_layout)."""
        if tilt_deg is None:
            tilt_deg = (self.p["contact_tilt_deg"] if self.scenario == "contact"
                        else self.p["air_tilt_deg"])
        R_HO = rot_y(math.radians(-tilt_deg)) @ self.R_KO  # R_HK R_KO: O is the base link's frame
        return np.array(HAND_START_M, dtype=float), np.eye(3), R_HO

    def grasp_x_m(self, length_m: float) -> float:
        """The grasp point along the long axis from the model's centre of mass (m): on the -x
        side, which the tilt lowers; in contact with the long end down, on the +x side."""
        offset = self.p["grasp_offset_fraction"] * length_m
        if self.scenario == "contact" and self.p["contact_end"] == "long":
            offset = -offset
        return -offset
