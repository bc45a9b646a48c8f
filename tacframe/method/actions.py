"""The three superposed actions (METHOD.md "Actions"; paper Eqs. (3)-(6) and (A1)-(A3)).

Every function here is one equation. Displacements are per control cycle: a speed times the cycle
period. Forces are in N, slip in mm.
"""
from __future__ import annotations

import numpy as np

from tacframe.geometry import matrix_from_rotvec, norm, rpy_from_matrix, rpy_world


def task_translation(n_task: np.ndarray, speed_m_s: float, period_s: float) -> np.ndarray:
    """Contact, task-oriented: v1 = v0 n_task, in the world frame G (Eq. (3)). Returns m/cycle."""
    return speed_m_s * period_s * n_task


def constraint_force(force_n: float, slip_mm: float, slip_threshold_mm: float,
                     force_step_n: float) -> float:
    """Constraint-based: F_n = F_(n-1) + ΔF if |S1| > d_lim, else F_(n-1) (Eqs. (4), (A2))."""
    return force_n + force_step_n if slip_mm > slip_threshold_mm else force_n


def air_task_force(force_n: float, slip_mm: float, slip_threshold_mm: float,
                   force_step_n: float, step_fraction: float = 0.0) -> float:
    """Air, task-oriented: F_n = F_(n-1) - ΔF if |S1| < d_lim, else F_(n-1) (Eq. (A1)).

    ``step_fraction`` > 0 replaces ΔF by that fraction of F_(n-1), a relative step (a deviation
    from the paper, tacframe's default; docs/findings.md, "The robustness sweep": near the breakaway force
    F_b the held angle follows cos θ = F / F_b, so a fixed ΔF turns a light object through the
    whole success window in one step)."""
    if not slip_mm < slip_threshold_mm:
        return force_n
    return force_n * (1.0 - step_fraction) if step_fraction > 0.0 else force_n - force_step_n


def brake_force(force_n: float, force_step_n: float, step_fraction: float = 0.0) -> float:
    """The rotation brake (a deviation from the paper, ``task.air_rotation_brake_ratio``): raise
    the grip by the air task's step, ΔF or ``step_fraction`` of F_(n-1), mirroring Eq. (A1)."""
    return force_n * (1.0 + step_fraction) if step_fraction > 0.0 else force_n + force_step_n


def tangential_direction(s1_tangential: np.ndarray, deadband_mm: float) -> np.ndarray:
    """e_tan = normalise(S1 - (S1·n) n) (Eq. (5), with METHOD.md's fix: project out n, not S1).

    Below ``deadband_mm`` the direction is noise, and the action is zero.
    """
    size = norm(s1_tangential)
    if size <= deadband_mm or size == 0.0:
        return np.zeros(3)
    return s1_tangential / size


def coordinating_translation(e_tan_hand: np.ndarray, R_GH: np.ndarray, speed_m_s: float,
                             period_s: float) -> np.ndarray:
    """Contact, coordinating: v2 = R_GH R_HC e_tan v0 (Eq. (6)). ``e_tan_hand`` is already
    R_HC e_tan, combined over the fingers. Returns m/cycle in G."""
    return speed_m_s * period_s * (R_GH @ e_tan_hand)


def coordinating_rotation(n_coor_rad: np.ndarray) -> np.ndarray:
    """Air, coordinating: R(θ1, θ2, θ3) = R(Z_G, θ1) R(Y_G, θ2) R(X_G, θ3), n_coor = [θ1, θ2, θ3]
    (Eqs. (A3)-(A4)). Returns the world-frame rotation for one cycle."""
    return rpy_world(n_coor_rad)


def pivot_rotation(rate_rad: float, pivot_world: np.ndarray) -> np.ndarray:
    """Air, coordinating, about the pivot axis only (a deviation from the paper,
    ``task.n_coor_about_pivot_axis``): the rotation R(a_G, s) by the rate s per cycle about the
    pivot axis in the world, a_G = R_GH a_H, as the [θ1, θ2, θ3] of Eq. (A3)."""
    return rpy_from_matrix(matrix_from_rotvec(rate_rad * pivot_world))


def clamp_force(force_n: float, force_range_n: tuple[float, float]) -> float:
    """Force is always clamped to the gripper's safe range [F_min, F_max] (METHOD.md)."""
    lo, hi = force_range_n
    return min(hi, max(lo, force_n))


def clip_angles(theta_rad: np.ndarray, limit_rad: float) -> np.ndarray:
    """Each angle limited to ``limit_rad`` per control cycle (3° in the paper)."""
    return np.clip(theta_rad, -limit_rad, limit_rad)
