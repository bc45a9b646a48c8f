"""What a face map says about a section: the map an engine's ray tests draw along the closing
axis (the hand's y, K's y, over the object's long-middle plane; where material is and where its
two faces are), whether it covers the object, the faces' normals, how far a pinch is from
antipodal, and the pivot axis's tilt off the closing axis, at the start and through the turn to
the target. :mod:`tacframe.sim.grasp` chooses a section from these.
"""
from __future__ import annotations

import math

import numpy as np

from tacframe.geometry import rot_y

MAP_PITCH_M = 0.002        # the ray map's spacing in the long-middle plane
RAYS_AGREE = 0.95          # the share of collision points the ray map must cover
# The pivot axis. The object turns about the line between the pads' contacts, not about the
# closing axis; a line tilted by α off it turns the object about the other axes by about θ sin α
# as it turns θ, an error no pivot can take back. Loaded by a push or by gravity, the object
# rocks onto the face points near each pad's outermost one, so the line is taken between the
# centroids of the face points within BEARING_DEPTH_M of each pad's outermost.
BEARING_DEPTH_M = 0.002
# The line moves as the object turns: the pads stay in the hand while the object's faces turn
# under them, so other face points become each pad's outermost; turn_tilt_deg follows it every
# TURN_STEP_DEG of the turn to the target.
TURN_STEP_DEG = 2.5


def rays_agree(xs, zs, hit: np.ndarray, points_K: np.ndarray) -> float:
    """The share of collision points whose map cell, or a neighbour, has material."""
    near = hit.copy()
    near[1:] |= hit[:-1]
    near[:-1] |= hit[1:]
    near[:, 1:] |= hit[:, :-1]
    near[:, :-1] |= hit[:, 1:]
    ix = np.clip(np.round((points_K[:, 0] - xs[0]) / MAP_PITCH_M).astype(int), 0, len(xs) - 1)
    iz = np.clip(np.round((points_K[:, 2] - zs[0]) / MAP_PITCH_M).astype(int), 0, len(zs) - 1)
    return float(near[ix, iz].mean())


def mean(a: np.ndarray) -> float:
    """``a.mean()`` of a non-empty float array, the same sum and division without the method's
    Python wrapper (a candidate section takes a dozen)."""
    return float(np.add.reduce(a) / a.size)


def pad_reach(R_HK: np.ndarray, pad_half_m: float) -> tuple[float, float]:
    """How far from the centre along K's x and z a map cell under the pad can lie (m), with two
    cells' margin: the pad's square |u|, |v| <= ``pad_half_m`` in its axes (u, v) = A (dx, dz),
    A the hand's x and z rows of ``R_HK`` over K's x and z, so |dx| <= h (|A_zz| + |A_xz|) / |det A|
    and |dz| <= h (|A_zx| + |A_xx|) / |det A|."""
    a, b, c, d = R_HK[0, 0], R_HK[0, 2], R_HK[2, 0], R_HK[2, 2]
    det = abs(a * d - b * c)
    if det < 1e-9:
        return math.inf, math.inf
    return (pad_half_m * (abs(d) + abs(b)) / det + 2 * MAP_PITCH_M,
            pad_half_m * (abs(c) + abs(a)) / det + 2 * MAP_PITCH_M)


def face_normals_K(face: np.ndarray, sign: float) -> np.ndarray:
    """The outward unit normals (in K) of the face y = ``face``(x, z) seen from ``sign`` y, from
    the map's slopes (central differences, one-sided at the material's edge; NaN where a cell
    has no neighbour with material along x or z). The outward normal of y = f(x, z) seen from +y
    is (-f_x, 1, -f_z) normalised, and from -y (f_x, -1, f_z)."""
    def slope(axis: int) -> np.ndarray:
        step = np.diff(face, axis=axis) / MAP_PITCH_M
        pad = [(0, 0), (0, 0)]
        pad[axis] = (0, 1)
        forward = np.pad(step, pad, constant_values=np.nan)
        pad[axis] = (1, 0)
        backward = np.pad(step, pad, constant_values=np.nan)
        return np.where(np.isnan(forward), backward,
                        np.where(np.isnan(backward), forward, (forward + backward) / 2.0))
    n = np.stack([-sign * slope(0), np.full(face.shape, sign), -sign * slope(1)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def pinch_angle_deg(points_plus: np.ndarray, normals_plus: np.ndarray,
                    points_minus: np.ndarray, normals_minus: np.ndarray) -> float:
    """How far from antipodal a pinch is: over every pair of a point where the +y pad touches
    and one where the -y pad does, the larger of the angles between the line joining them and
    the two faces' inward normals there; the smallest over the pairs (degrees). Two rigid
    contacts squeezed together hold only if their forces, along that line, lie within both
    friction cones: the pinch holds if this is at most atan μ (Nguyen's antipodal condition for
    a two-finger frictional grasp). Points as (n, 3) in K; normals outward, NaN where unknown."""
    keep_p = ~np.isnan(normals_plus).any(axis=1)
    keep_m = ~np.isnan(normals_minus).any(axis=1)
    if not keep_p.any() or not keep_m.any():
        return 0.0                              # a sliver: no slope to judge it by
    p, n_p = points_plus[keep_p], normals_plus[keep_p]
    q, n_q = points_minus[keep_m], normals_minus[keep_m]
    line = p[:, None, :] - q[None, :, :]          # from each -y contact to each +y contact
    line /= np.linalg.norm(line, axis=-1, keepdims=True)
    cos_p = np.einsum("ijk,ik->ij", line, n_p)    # the +y face pushed along -line
    cos_q = -np.einsum("ijk,jk->ij", line, n_q)   # the -y face pushed along +line
    worst = np.minimum(cos_p, cos_q)
    return float(np.degrees(np.arccos(np.clip(worst.max(), -1.0, 1.0))))


def axis_tilt_deg(X, Z, y_plus, y_minus, touching, top: float, bottom: float) -> float:
    """The angle between the closing axis and the line the object pivots about: from the centroid
    of the face points within BEARING_DEPTH_M of the -y pad's outermost one (``bottom``) to the
    centroid of those within it of the +y pad's (``top``), in degrees."""
    bear_p = touching & (y_plus >= top - BEARING_DEPTH_M)
    bear_m = touching & (y_minus <= bottom + BEARING_DEPTH_M)
    across = math.hypot(mean(X[bear_p]) - mean(X[bear_m]), mean(Z[bear_p]) - mean(Z[bear_m]))
    return math.degrees(math.atan2(across, top - bottom))


def turn_tilt_deg(xs, zs, y_plus, y_minus, hit, centre_x: float, centre_z: float,
                  R_HK: np.ndarray, pad_half_m: float, turn_deg: float) -> float:
    """The pivot axis's largest tilt off the closing axis (:func:`axis_tilt_deg`) as the object
    turns about the closing axis through the grasp centre from its start to ``turn_deg`` (the
    target, signed about the hand's y), every TURN_STEP_DEG: turned by θ, the object lies in the
    hand as R_y(θ) R_HK, so the pad's square falls on other cells of the map, and their outermost
    face points are where the pads then bear. 90 where a pad's square leaves the material."""
    steps = max(1, int(math.ceil(abs(turn_deg) / TURN_STEP_DEG)))
    turned = [rot_y(math.radians(turn_deg * k / steps)) @ R_HK for k in range(steps + 1)]
    reach = np.max([pad_reach(R, pad_half_m) for R in turned], axis=0)
    win = (slice(np.searchsorted(xs, centre_x - reach[0]),
                 np.searchsorted(xs, centre_x + reach[0], "right")),
           slice(np.searchsorted(zs, centre_z - reach[1]),
                 np.searchsorted(zs, centre_z + reach[1], "right")))
    X, Z = np.meshgrid(xs[win[0]], zs[win[1]], indexing="ij")
    yp, ym, material = y_plus[win], y_minus[win], hit[win]
    dx, dz = X - centre_x, Z - centre_z
    worst = 0.0
    for R in turned:
        touching = (material & (np.abs(R[0, 0] * dx + R[0, 2] * dz) <= pad_half_m)
                    & (np.abs(R[2, 0] * dx + R[2, 2] * dz) <= pad_half_m))
        if not touching.any():
            return 90.0
        top = float(np.maximum.reduce(yp[touching]))
        bottom = float(np.minimum.reduce(ym[touching]))
        worst = max(worst, axis_tilt_deg(X, Z, yp, ym, touching, top, bottom))
    return worst
