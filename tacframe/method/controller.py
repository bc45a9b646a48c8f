"""The controller: features -> the three superposed actions -> one command per cycle.

It reads only what a rig gives it: tactile frames, the gripper's state and the arm's pose. The
object's pose never reaches it. Ablation groups switch off exactly one part each (METHOD.md):

=====  ==================================================================================
CG     everything
NTO    no task-oriented action (contact: no v1 and so nothing to optimise; air: no force decrease)
NCB    no constraint-based action (no force increase)
NC     no coordinating action (contact: no v2; air: no rotation and so nothing to optimise)
NOA    no online adjustment: q keeps its initial value, no probes
=====  ==================================================================================

The insert scenario (the demonstration's last step) pushes along a given direction and has no
online optimisation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tacframe.errors import ConfigError
from tacframe.geometry import matrix_from_rotvec, norm, rotvec_from_matrix, rpy_from_matrix
from tacframe.interfaces import ArmPose, GripperState, TactileFrame
from tacframe.method import actions
from tacframe.method.features import Features, hand_features, sensor_features
from tacframe.method.loss import (loss, never_with, off_axis, push_across_lever, renormalise,
                                  toward)
from tacframe.method.optimiser import NOMINAL, PROBE, RETURN, FiniteDifferenceOptimiser, Plan

_ZERO3 = np.zeros(3)


@dataclass
class Observation:
    t_s: float
    frames: list[TactileFrame]
    grip: GripperState
    arm: ArmPose


@dataclass
class Command:
    """What the controller asks for this cycle, before the host's safety clamps."""

    grip_force_n: float
    translate_m: np.ndarray           # world frame, this cycle
    rotate_rpy_rad: np.ndarray        # world-frame RPY, this cycle
    speed_m_s: float
    features: Features
    loss: float
    plan: str                         # nominal, probe or return
    parts: dict = field(default_factory=dict)   # each action's contribution


class Controller:
    """One phase of the method. ``phase`` is a validated ``task`` (or ``task.phases[i]``) mapping."""

    def __init__(self, phase: dict, period_s: float, R_HC: list[np.ndarray],
                 force_range_n: tuple[float, float], max_rotation_deg_per_cycle: float,
                 max_speed_m_s: float, grip_force_n: float | None = None,
                 table_offset_m: np.ndarray | None = None):
        """``grip_force_n``: the grip the phase starts from, when not the phase's own (the host's
        settled grasp). ``table_offset_m``: contact, where the planned grasp meets the table
        (``PlansGrasp``), world frame: with ``table_lever_from_plan`` the push starts across
        that lever (``push_across_lever``), and neither its updates nor the coordinating action
        move the grasp away from that point."""
        self.p = phase
        self.scenario = phase["scenario"]
        self.period_s = float(period_s)
        self.R_HC = [np.asarray(R, dtype=float) for R in R_HC]
        self.force_range_n = (float(force_range_n[0]), float(force_range_n[1]))
        self.max_rot_rad = math.radians(max_rotation_deg_per_cycle)
        self.v0_m_s = phase["speed_mm_s"] / 1000.0
        self.pivot = np.asarray(phase["pivot_axis_hand"], dtype=float)
        self.pivot /= norm(self.pivot)
        self.in_pivot_plane = False
        self.about_pivot = False
        self._R_GH = None           # the arm's latest rotation: the pivot axis in the world is R_GH a_H
        self.direction = 1.0 if phase["target_deg"] >= 0 else -1.0
        g = phase["ablation"]
        self.task_on, self.constraint_on, self.coordinating_on = g != "NTO", g != "NCB", g != "NC"
        if self.scenario == "insert":
            # No optimisation: the task direction is given (into the receptacle). The optimiser is
            # never ticked; it holds q for those who read ctrl.opt (the host, the recorder).
            self.optimising = False
            self.insert_dir = np.asarray(phase["insert_direction"], dtype=float)
            self.insert_dir = self.insert_dir / norm(self.insert_dir)
            self.opt = FiniteDifferenceOptimiser(self.insert_dir, 1.0, 0.0, 1, 1, lambda q: q)
        elif self.scenario == "contact":
            if 3.0 * self.v0_m_s > max_speed_m_s:
                raise ConfigError(f"3 × v0 = {3 * self.v0_m_s:.3f} m/s exceeds the speed limit "
                                  f"{max_speed_m_s} m/s: probes and their returns need that much "
                                  "headroom to stay exact", key="task.speed_mm_s")
            self.optimising = g != "NOA" and self.task_on
            q0 = np.asarray(phase["n_task_initial"], dtype=float)
            self.in_pivot_plane = bool(phase["n_task_in_pivot_plane"])
            # Across the planned lever from the first cycle, once the arm says where the pivot
            # axis is; _toward stays zero (no constraint) otherwise.
            self._table_offset = (np.asarray(table_offset_m, dtype=float)
                                  if table_offset_m is not None and phase["table_lever_from_plan"]
                                  else None)
            self._toward = np.zeros(3)
            self.opt = FiniteDifferenceOptimiser(
                q0, phase["fd_eps_task"], phase["learning_rate_task"],
                phase["probe_interval_cycles"], phase["probe_cycles"],
                lambda q, q0=renormalise(q0, q0): renormalise(
                    toward(off_axis(q, self._pivot_world()), self._toward), q0),
                max_step=phase["fd_max_step_task"])
        else:
            self.optimising = g != "NOA" and self.coordinating_on
            eps = math.radians(phase["fd_eps_coor_deg"])
            # Nominal n_coor keeps ε of headroom under the limit, so that every probe and its
            # return fit within the per-cycle rotation limit (METHOD.md: clip to 3°).
            self.coor_limit_rad = max(self.max_rot_rad - eps, 0.0)
            lr = phase["learning_rate_coor"] * math.pi / 180.0
            step = phase["fd_max_step_coor_deg"]
            # About the pivot axis, q is the one rate s about it, found from n_coor_initial_deg
            # at the first cycle, once the arm has said where the pivot axis is in the world.
            self.about_pivot = bool(phase["n_coor_about_pivot_axis"])
            q0 = np.zeros(1) if self.about_pivot else np.radians(phase["n_coor_initial_deg"])
            # Never with the turn (n_coor_never_with_turn): the one rate about the pivot axis
            # keeps the sign against the target's, or zero.
            self._with_turn_sense = (self.direction if self.about_pivot
                                     and phase["n_coor_never_with_turn"] else 0.0)
            self.opt = FiniteDifferenceOptimiser(
                q0, eps, lr, phase["probe_interval_cycles"], phase["probe_cycles"],
                lambda q: actions.clip_angles(never_with(q, self._with_turn_sense),
                                              self.coor_limit_rad),
                max_step=math.inf if step is None else math.radians(step))
        self.force_n = actions.clamp_force(phase["grip_force_n"] if grip_force_n is None
                                           else grip_force_n, self.force_range_n)
        # Probe bookkeeping, in command space: the deviation from the un-probed trajectory.
        self._offset_m = np.zeros(3)
        self._C = np.eye(3)           # rotation commanded since the probe started
        self._N = np.eye(3)           # rotation the nominal action would have commanded
        self.cycles = 0
        self.d_lim_mm = phase["slip_threshold_mm"]   # this cycle's d_lim (slip_threshold_mm)

    # -- features ----------------------------------------------------------------------------
    def features(self, frames: list[TactileFrame]) -> Features:
        per = [sensor_features(f, self.p["contact_threshold_mm"], self.p["max_displacement_mm"])
               for f in frames]
        return hand_features(per, self.R_HC, self.pivot, self.direction)

    def _pivot_world(self) -> np.ndarray | None:
        """The axis n_task is kept off (``n_task_in_pivot_plane``), or None: only at an update."""
        if not self.in_pivot_plane or self._R_GH is None:
            return None
        return self._R_GH @ self.pivot

    def slip_threshold_mm(self, feats: Features) -> float:
        """d_lim: the paper's fixed ``slip_threshold_mm``, or ``slip_threshold_ratio`` times the
        mean indentation (params.py says why)."""
        ratio = self.p["slip_threshold_ratio"]
        return self.p["slip_threshold_mm"] if ratio is None else ratio * feats.indentation_mm

    # -- one cycle ---------------------------------------------------------------------------
    def _n_coor(self, q: np.ndarray) -> np.ndarray:
        """n_coor = [θ1, θ2, θ3] per cycle (Eq. (A3)) for the optimiser's q: q itself, or, about
        the pivot axis (``n_coor_about_pivot_axis``), the rotation by q's one rate about it."""
        if not self.about_pivot:
            return q
        return actions.pivot_rotation(float(q[0]), self._R_GH @ self.pivot)

    def step(self, obs: Observation) -> Command:
        self.cycles += 1
        first = self._R_GH is None
        self._R_GH = obs.arm.rotation
        if first and self.scenario == "air" and self.about_pivot:
            # n_coor_initial_deg's part about the pivot axis, as the arm holds it now.
            w = rotvec_from_matrix(actions.coordinating_rotation(
                np.radians(self.p["n_coor_initial_deg"])))
            self.opt.q = self.opt.project(np.array([float(w @ (self._R_GH @ self.pivot))]))
        if first and self.scenario == "contact" and self._table_offset is not None:
            self.opt.q, self._toward = push_across_lever(self._table_offset,
                                                         self._R_GH @ self.pivot)
        feats = self.features(obs.frames)
        self.d_lim_mm = self.slip_threshold_mm(feats)
        L = loss(feats.slip_mm, feats.s2_mm, self.p["lambda0_mm"])
        plan = self.opt.tick(L) if self.optimising else Plan(NOMINAL, self.opt.q)
        if self.scenario == "contact":
            return self._contact(obs, feats, L, plan)
        if self.scenario == "insert":
            return self._insert(obs, feats, L, plan)
        return self._air(feats, L, plan)

    def _insert(self, obs: Observation, feats: Features, L: float, plan: Plan) -> Command:
        """Insertion (the paper's demonstration, step 4), from the same three actions: the task
        pushes along ``insert_direction`` at v0; the constraint-based action raises the force
        when the insertion load makes the grasp slip (Eq. (4)); the coordinating action gives way
        along the tangential slip direction (Eqs. (5)-(6)), the compliance that lets a chamfer
        or a wall steer the object in."""
        v1 = (actions.task_translation(self.insert_dir, self.v0_m_s, self.period_s)
              if self.task_on else _ZERO3)
        return self._translate_with(v1, obs, feats, L, plan)

    def _contact(self, obs: Observation, feats: Features, L: float, plan: Plan) -> Command:
        dt = self.period_s
        # 1. Task-oriented action first (METHOD.md: "execute it before the other two").
        v1 = _ZERO3
        if self.task_on:
            nominal = actions.task_translation(self.opt.q, self.v0_m_s, dt)
            v1 = nominal
            if plan.kind == PROBE:
                v1 = actions.task_translation(plan.q, self.v0_m_s, dt)
                self._offset_m = self._offset_m + (v1 - nominal)
            elif plan.kind == RETURN:
                back = _limit_norm(-self._offset_m, self.v0_m_s * dt)
                v1 = nominal + back
                self._offset_m = self._offset_m + back
                if not self._offset_m.any():
                    self.opt.returned()
        return self._translate_with(v1, obs, feats, L, plan)

    def _translate_with(self, v1: np.ndarray, obs: Observation, feats: Features, L: float,
                        plan: Plan) -> Command:
        """Steps 2 and 3 of a translating scenario (contact, insert) on top of the task's v1: the
        constraint-based action (Eq. (4)) and the coordinating translation (Eqs. (5)-(6))."""
        p = self.p
        before = self.force_n
        force = before
        if self.constraint_on:
            force = actions.constraint_force(force, feats.slip_mm, self.d_lim_mm,
                                             p["force_step_n"])
        v2 = _ZERO3
        if self.coordinating_on:
            e_tan = actions.tangential_direction(feats.s1_tangential_mm,
                                                 p["coordinating_deadband_mm"])
            v2 = actions.coordinating_translation(e_tan, obs.arm.rotation, self.v0_m_s,
                                                  self.period_s)
            if self.scenario == "contact":
                v2 = toward(v2, self._toward)     # never away from the table point
        self.force_n = actions.clamp_force(force, self.force_range_n)
        parts = {"task_m": v1, "coordinating_m": v2, "task_dn": 0.0,
                 "constraint_dn": force - before, "rotation_rpy_rad": _ZERO3}
        return self._command(v1 + v2, _ZERO3, feats, L, plan, parts)

    def _air(self, feats: Features, L: float, plan: Plan) -> Command:
        p = self.p
        before = self.force_n
        # 1. Task-oriented action first: lower the force while nothing slips (Eq. (A1)).
        force = before
        d_lim = self.d_lim_mm
        brake = p["air_rotation_brake_ratio"]
        braking = brake is not None and feats.s2_mm > brake * p["lambda0_mm"]
        if self.task_on and not braking:
            force = actions.air_task_force(force, feats.slip_mm, d_lim, p["force_step_n"],
                                           p["air_force_step_fraction"])
        after_task = force
        # 2. Constraint-based action (Eq. (A2)), and the brake on a fast rotation.
        if self.constraint_on:
            force = actions.constraint_force(force, feats.slip_mm, d_lim, p["force_step_n"])
            if braking and force == after_task:
                force = actions.brake_force(force, p["force_step_n"], p["air_force_step_fraction"])
        self.force_n = actions.clamp_force(force, self.force_range_n)
        # 3. Coordinating rotation R(n_coor) (Eqs. (A3)-(A4)).
        n_coor = self._n_coor(self.opt.q)     # the nominal [θ1, θ2, θ3], once a cycle
        rpy = _ZERO3
        if self.coordinating_on:
            if plan.kind == NOMINAL:
                rpy = n_coor.copy()
            else:
                nominal = actions.coordinating_rotation(n_coor)
                if plan.first:
                    self._C, self._N = np.eye(3), np.eye(3)
                if plan.kind == PROBE:
                    rpy = actions.clip_angles(self._n_coor(plan.q), self.max_rot_rad)
                    delta = actions.coordinating_rotation(rpy)
                else:
                    delta, rpy, done = self._return_rotation(nominal)
                    if done:
                        self.opt.returned()
                self._C = delta @ self._C
                self._N = nominal @ self._N
        parts = {"task_m": _ZERO3, "coordinating_m": _ZERO3, "task_dn": after_task - before,
                 "constraint_dn": force - after_task, "rotation_rpy_rad": rpy}
        return self._command(_ZERO3, rpy, feats, L, plan, parts, n_coor)

    def _return_rotation(self, nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """This cycle's rotation during a return: the nominal step times as much of the missing
        correction K = N C^T as the per-axis limit allows (all of it when it fits)."""
        K = self._N @ self._C.T
        delta = nominal @ K
        rpy = rpy_from_matrix(delta)
        if np.all(np.abs(rpy) <= self.max_rot_rad + 1e-12):
            return delta, rpy, True
        w = rotvec_from_matrix(K)
        t = 0.5
        while t > 1e-6:
            delta = nominal @ matrix_from_rotvec(t * w)
            rpy = rpy_from_matrix(delta)
            if np.all(np.abs(rpy) <= self.max_rot_rad):
                return delta, rpy, False
            t *= 0.5
        return nominal, rpy_from_matrix(nominal), False

    def _command(self, move: np.ndarray, rpy: np.ndarray, feats: Features, L: float, plan: Plan,
                 parts: dict, q: np.ndarray | None = None) -> Command:
        """The cycle's command; ``q`` is what the record names as q (the optimiser's own when
        None; the air's n_coor it gives)."""
        parts["q"] = (self.opt.q if q is None else q).copy()
        parts["d_lim_mm"] = self.d_lim_mm
        if plan.kind == PROBE:
            parts["probe"] = (plan.component, plan.sign)
        return Command(self.force_n, move, rpy, norm(move) / self.period_s,
                       feats, L, plan.kind, parts)


def _limit_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = norm(v)
    return v if n <= limit else v * (limit / n)
