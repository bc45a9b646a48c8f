"""The loss and its finite-difference gradient (METHOD.md "Online optimisation"; Eqs. (7)-(10))."""
from __future__ import annotations

import math

import numpy as np

from tacframe.geometry import norm


def slip_loss(slip_mm: float) -> float:
    """L1 = |S1|^2 (Eq. (8)), |S1| the tangential magnitude (see features.py)."""
    return slip_mm * slip_mm


def rotation_loss(s2_mm: float, lambda0_mm: float) -> float:
    """L2 = (λ0 - S2)^2 - λ0^2 if S2 > 0, else S2^2 (Eq. (8)).

    For S2 > 0 this is S2^2 - 2 λ0 S2: it falls until S2 = λ0 and rises after, so it rewards
    rotation at the rate λ0 and penalises rotation the wrong way.
    """
    if s2_mm > 0.0:
        return (lambda0_mm - s2_mm) ** 2 - lambda0_mm ** 2
    return s2_mm * s2_mm


def loss(slip_mm: float, s2_mm: float, lambda0_mm: float) -> float:
    """L(q) = L1 + L2 (Eq. (7))."""
    return slip_loss(slip_mm) + rotation_loss(s2_mm, lambda0_mm)


def central_difference(loss_plus: np.ndarray, loss_minus: np.ndarray, eps: float) -> np.ndarray:
    """[∇L]_m ≈ (L(q + ε e_m) - L(q - ε e_m)) / (2ε), m = 1, 2, 3 (Eq. (9))."""
    return (np.asarray(loss_plus) - np.asarray(loss_minus)) / (2.0 * eps)


def gradient_step(q: np.ndarray, grad: np.ndarray, learning_rate: float,
                  max_step: float = math.inf) -> np.ndarray:
    """q^(k+1) = q^(k) - α ∇L (Eq. (10)), the step shortened to ``max_step`` (a trust region:
    a central difference over ±ε describes L only within about ε of q)."""
    step = learning_rate * grad
    size = norm(step)
    if size > max_step:
        step = step * (max_step / size)
    return q - step


def off_axis(q: np.ndarray, axis: np.ndarray | None) -> np.ndarray:
    """q - (q·a) a: n_task without its component along the unit pivot axis a (world frame), the
    one direction in which a push cannot turn the object about a (tacframe's deviation from the
    paper, ``n_task_in_pivot_plane``). ``axis`` None leaves q as it is."""
    return q if axis is None else q - float(q @ axis) * axis


def push_across_lever(offset: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The push that turns a grasped object resting on a table about the pivot axis without
    wedging it (tacframe's deviation from the paper, ``table_lever_from_plan``): with l the
    offset from the grasp centre to the point the object rests on, in the plane about the unit
    axis a, the push a × l is perpendicular to l, pointing down. Along l a push presses the
    object into the table, whose friction wedges it (docs/results.md, "the table's friction
    wedges a push straight down"); against l it lifts the object off. Returns (the push, the unit
    l), both world frame; l along a, or no offset, gives straight down and no constraint."""
    l = offset - float(offset @ axis) * axis
    size = norm(l)
    if not np.isfinite(size) or size < 1e-9:
        return np.array([0.0, 0.0, -1.0]), np.zeros(3)
    l = l / size
    push = np.cross(axis, l)
    return (push if push[2] <= 0.0 else -push), l


def toward(q: np.ndarray, l: np.ndarray) -> np.ndarray:
    """q without any component against the unit l (``push_across_lever``): a task direction or a
    coordinating translation that would move the grasp away from the point the object rests on
    (where the loss is lowest, the table no longer pushing back) keeps only its part across l.
    A zero l leaves q as it is."""
    k = float(q @ l)
    return q - k * l if k < 0.0 else q


def never_with(q: np.ndarray, sense: float) -> np.ndarray:
    """The coordinating rotation's rate about the pivot axis (q, one component) without any part
    in the target's ``sense`` (+1 or -1; 0 leaves q as it is): the in-hand turn is the object's
    turn less the hand's, so a hand turning in the target's sense takes back what the object
    turns in it (``n_coor_never_with_turn``)."""
    return np.where(q * sense > 0.0, 0.0, q)


def renormalise(q: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """n_task is a unit direction: renormalise after the step (METHOD.md)."""
    size = norm(q)
    if not np.isfinite(size) or size < 1e-12:
        return fallback
    return q / size
