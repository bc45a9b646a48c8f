"""Where to pinch an object, from its geometry, and whether a two-finger pivot can turn it at all.

The grasp is planned with ray tests along the closing axis (the hand's y, the canonical frame K's
y): a map over the object's long-middle plane of where material is and where its two faces are.
A candidate centre is good when, within the pads' area around it, rays find material on both
sides over at least ``MIN_COVERAGE`` of the pad and the section (the outermost face point under
each pad) fits the opening. The requested centre lies on the long axis at the requested offset
from the composite centre of mass, at the middle of the material there; if it is not good, the
nearest good one along the long axis is taken (and how far it moved is reported).

Feasibility (:func:`refusal`) states, with the physics, why a pivot cannot work:

- too wide: no section fits the opening;
- too heavy: the weight exceeds what two pads hold by friction at the grip's maximum, 2 μ F_max;
- air only, a lever too short: at the grip's minimum the pads' torsional friction exceeds the
  torque gravity can put on the grasp, so nothing turns the object.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

MAP_PITCH_M = 0.002        # the ray map's spacing in the long-middle plane
MIN_COVERAGE = 0.25        # the share of the pad's area with material on both sides
GEL_CONFORM_M = 0.001      # face points within this of the outermost one touch the gel
CLEARANCE_M = 0.002        # the opening must exceed the section by this


@dataclass
class GraspPlan:
    centre_K: np.ndarray        # the grasp centre in K, from the composite centre of mass (m)
    width_m: float              # the section across the pads
    coverage: float             # the share of the pad's area with material on both sides
    patch_radius_m: float       # the touching face points' mean distance from the centre
    moved_m: float              # how far along the long axis from the requested centre
    fits: bool                  # a good centre was found


def _ray_map(client: int, body: int, com_G: np.ndarray, R_GK: np.ndarray, lo_K: np.ndarray,
             hi_K: np.ndarray):
    """The faces of the object along K's y over a grid in its x-z plane: (xs, zs, y_plus,
    y_minus, hit), y_plus the first material seen from +y (NaN where a ray misses). ``lo_K``,
    ``hi_K``: the object's extent in K."""
    reach = float(np.max(np.abs(np.concatenate([lo_K, hi_K])))) + 0.05
    xs = np.arange(lo_K[0] - MAP_PITCH_M, hi_K[0] + MAP_PITCH_M, MAP_PITCH_M)
    zs = np.arange(lo_K[2] - MAP_PITCH_M, hi_K[2] + MAP_PITCH_M, MAP_PITCH_M)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    pts_K = np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], axis=1)
    ey = R_GK[:, 1]
    base = com_G + pts_K @ R_GK.T
    faces = []
    for sign in (1.0, -1.0):
        start, end = base + sign * reach * ey, base - sign * reach * ey
        hits = []
        for k in range(0, len(base), 8000):        # rayTestBatch's limit per call
            hits += pb.rayTestBatch(start[k:k + 8000].tolist(), end[k:k + 8000].tolist(),
                                    physicsClientId=client)
        y = np.full(len(base), np.nan)
        for i, h in enumerate(hits):
            if h[0] == body:
                y[i] = float((np.asarray(h[3]) - com_G) @ ey)
        faces.append(y.reshape(X.shape))
    hit = ~np.isnan(faces[0]) & ~np.isnan(faces[1])
    return xs, zs, faces[0], faces[1], hit


def plan(client: int, body: int, com_G: np.ndarray, R_GK: np.ndarray, points_K: np.ndarray,
         x_request_m: float, R_HK: np.ndarray, pad_half_m: float,
         max_opening_m: float) -> GraspPlan:
    """The grasp centre nearest to ``x_request_m`` along the long axis that the pads can hold.

    ``R_HK``: K's orientation in the hand, so that the pad's square (the hand's x-z) is tested as
    the pad lies on the object; ``points_K``: the
    collision points in K, which bound the map."""
    xs, zs, y_plus, y_minus, hit = _ray_map(client, body, com_G, R_GK, points_K.min(axis=0),
                                            points_K.max(axis=0))
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    best_width = math.inf
    columns = np.flatnonzero(hit.any(axis=1))
    if not len(columns):
        return GraspPlan(np.array([x_request_m, 0.0, 0.0]), math.inf, 0.0, 0.0, 0.0, False)
    order = sorted(columns, key=lambda i: (abs(xs[i] - x_request_m), xs[i]))
    fallback = None
    for i in order:
        zc = float(np.mean(zs[hit[i]][[0, -1]]))          # the middle of the material there
        dx, dz = X - xs[i], Z - zc
        u = R_HK[0, 0] * dx + R_HK[0, 2] * dz              # in the pad's axes (hand x, z)
        v = R_HK[2, 0] * dx + R_HK[2, 2] * dz
        under = (np.abs(u) <= pad_half_m) & (np.abs(v) <= pad_half_m)
        touching = under & hit
        coverage = touching.sum() / max(under.sum(), 1)
        if not touching.any():
            continue
        top, bottom = float(np.nanmax(y_plus[touching])), float(np.nanmin(y_minus[touching]))
        width = top - bottom
        best_width = min(best_width, width)
        near = touching & ((y_plus >= top - GEL_CONFORM_M) | (y_minus <= bottom + GEL_CONFORM_M))
        radius = float(np.mean(np.hypot(dx[near], dz[near])))
        candidate = GraspPlan(np.array([xs[i], (top + bottom) / 2.0, zc]), width, float(coverage),
                              radius, abs(xs[i] - x_request_m), True)
        if width + CLEARANCE_M <= max_opening_m and coverage >= MIN_COVERAGE:
            return candidate
        if fallback is None:
            fallback = candidate
    fallback.fits, fallback.width_m = False, best_width
    return fallback


def refusal(plan_: GraspPlan, *, mass_kg: float, friction: float, force_range_n, lever_m: float,
            spin_m: float, scenario: str, max_opening_m: float) -> str | None:
    """Why a two-finger pivot cannot turn this object, with the numbers, or None.

    ``friction``: μ between pad and object (Bullet multiplies the two bodies' coefficients);
    ``lever_m``: the horizontal distance from the pivot axis to the centre of mass at the start;
    ``spin_m``: the torsional friction length each contact point adds (the pads' spinning
    friction as Bullet combines it)."""
    f_min, f_max = float(force_range_n[0]), float(force_range_n[1])
    if not plan_.fits:
        return (f"too wide: no section has material on both pads over {MIN_COVERAGE:.0%} of "
                f"their area within the {max_opening_m * 1000:.0f} mm opening (the narrowest "
                f"is {plan_.width_m * 1000:.0f} mm)")
    weight = mass_kg * 9.81
    capacity = 2.0 * friction * f_max
    if weight > capacity:
        return (f"too heavy: its weight, {weight:.2f} N, exceeds what two pads hold by friction "
                f"at the grip's maximum, 2 μ F_max = 2 × {friction:.2f} × {f_max:g} N = "
                f"{capacity:.2f} N")
    if scenario == "air":
        torsion = 2.0 * f_min * (friction * plan_.patch_radius_m + spin_m)
        torque = weight * lever_m
        if torque <= torsion:
            return (f"a lever too short: gravity's torque about the grasp, m g d = {weight:.2f} N "
                    f"× {lever_m * 1000:.1f} mm = {torque * 1000:.1f} N·mm, does not exceed the "
                    f"pads' torsional friction at the grip's minimum, 2 F_min (μ r + s) = "
                    f"{torsion * 1000:.1f} N·mm, so gravity cannot break it away")
    return None
