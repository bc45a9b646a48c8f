"""The emulated Tac3D-like gel: from a physics engine's contacts to a marker displacement field.

Pure numpy and engine-independent: an engine's tactile driver feeds a :class:`GelPad` each frame
with the contacts on its pad and the object's pose in the pad's frame. The equations and their limits are in
``docs/tactile-model.md``. In short, per frame and per pad (pad frame C: x, y in the face, +z the
normal toward the object; lengths in mm, forces in N):

1. **Contact region.** The engine's contact manifold on the pad (PyBullet: <= 4 points) spans a
   polygon P.
   The gel spreads it by a contact radius a = a0 (F_N / 1 N)^(1/3) (Hertz-like growth).
   For marker i, e_i = a - s(x_i, P) is its depth inside the widened patch, s the signed
   distance to P's boundary (negative inside).
2. **Normal pressure.** A thin, bonded, nearly incompressible layer carries no pressure at a free
   edge: the profile rises parabolically over a rim 2a wide, w_i = x (2 - x) with
   x = min(1, e_i / 2a), and is scaled so that Σ p_i = F_N (PyBullet's normal force).
   Indentation δ_i = p_i / k_n, so d_z,i = -δ_i.
3. **Tangential traction.** Each marker is a bristle of stiffness k_t. Its deflection is a slip
   state b_i plus a rigid stick field u + θ ẑ × r_i (r_i from the pressure centroid).
   b_i accumulates the object's surface motion over the marker relative to the pad (from the
   object's pose in the pad frame, frame to frame), capped at saturation: this is what PyBullet's
   rigid contact cannot report, the torsion of a point contact and the direction of sliding.
   u and θ carry the rest: the field's total force is PyBullet's tangential contact force F_t
   (u = (F_t - k_t Σ b_i) / (k_t N_c)), and its moment about the centroid is the moment M_n of
   PyBullet's per-point forces *plus* the bristles' own (θ = M_n / (k_t Σ r_i^2)), since
   PyBullet's reported forces omit a point contact's torsion.
4. **Partial slip.** Each marker's traction is limited to μ p_i. Saturated markers carry μ p_i;
   the stuck ones take up the rest (fixed-point passes re-solve u and θ on the stuck set until
   a pass would move no marker by more than SETTLED_MM).
   Slip starts where μ p_i is smallest, at the rim, and spreads inward; at gross slip
   (F_t = μ F_N in PyBullet's Coulomb law) every marker is saturated and the field stops growing
   while the object keeps moving.
5. **Elastic coupling.** Steps 2-4 give each marker's load; the gel's surface shows the elastic
   layer's response to it, which a bonded layer of thickness h spreads over about h around the
   load: the reported displacement field is the local one convolved with a Gaussian of
   σ = ``coupling_length_mm`` (h/2), which keeps a uniform field uniform and the field's sum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GelParams:
    rows: int = 20
    cols: int = 20
    pitch_mm: float = 1.2
    # The drivers' defaults (tacframe.sim.params TACTILE_PARAMS), in docs/tactile-model.md.
    normal_stiffness_n_per_mm: float = 0.1     # k_n per marker
    shear_stiffness_n_per_mm: float = 0.1      # k_t per marker
    contact_radius_mm: float = 3.0             # a0: patch growth at 1 N
    friction: float = 1.0                      # μ between gel and object
    coupling_length_mm: float = 1.0            # σ of the elastic spreading (h/2, h = 2 mm)


def marker_grid(g: GelParams) -> np.ndarray:
    """(rows*cols, 2) rest positions in mm, row i = cell (i // cols, i % cols), x fastest."""
    xs = (np.arange(g.cols) - (g.cols - 1) / 2.0) * g.pitch_mm
    ys = (np.arange(g.rows) - (g.rows - 1) / 2.0) * g.pitch_mm
    xx, yy = np.meshgrid(xs, ys)
    return np.stack([xx.ravel(), yy.ravel()], axis=1)


@dataclass(frozen=True)
class MarkerGrid:
    """The markers' rest positions in the forms the model's products take, computed once per pad:
    in-plane vectors as complex numbers x + i y (a rotation by θ of r is i θ r, the moment of d
    about the origin is Im(conj(r) d), and one ufunc call handles both components), and
    homogeneous rows (x, y, 1), so that an affine function of the position at every marker is a
    single matrix product."""

    xy: np.ndarray          # (N, 2) mm
    z: np.ndarray           # (N,) complex x + i y
    rows: np.ndarray        # (3, N): x, y, 1
    cols: np.ndarray        # (N, 3): the same, one marker a row
    r2: np.ndarray          # (N,) x^2 + y^2

    @classmethod
    def of(cls, grid) -> "MarkerGrid":
        if isinstance(grid, MarkerGrid):
            return grid
        xy = np.array(grid, dtype=float).reshape(-1, 2)
        cols = np.column_stack([xy, np.ones(len(xy))])
        return cls(xy, xy.view(np.complex128).ravel(), np.ascontiguousarray(cols.T), cols,
                   np.einsum("ij,ij->i", xy, xy))


def polygon_distance(points, poly: np.ndarray) -> np.ndarray:
    """Signed distance from each point (an (N, 2) array or a :class:`MarkerGrid`) to a convex
    polygon's boundary: negative inside. ``poly``: (K, 2), K >= 1 (a point or a segment has no
    inside). Each edge ab's three affine functions of the point p, the clamped projection's
    parameter t = (ab · ap) / |ab|^2, the side ab × ap and |ap|^2 - |p|^2, come for every edge
    and point from one matrix product; the squared distance to the edge is then
    |ap|^2 - t_c |ab|^2 (2 t - t_c), t_c = t clamped to [0, 1]."""
    m = MarkerGrid.of(points)
    k = len(poly)
    if k == 1:
        return np.abs(m.z - complex(poly[0, 0], poly[0, 1]))
    v = poly.tolist()
    if k > 2:  # order the vertices around their mean
        mx, my = sum(p[0] for p in v) / k, sum(p[1] for p in v) / k
        v.sort(key=lambda p: math.atan2(p[1] - my, p[0] - mx))
        edges = list(zip(v, v[1:] + v[:1]))
    else:
        edges = [(v[0], v[1])]
    n_e = len(edges)
    coef = [0.0] * (9 * n_e)            # rows: t of each edge, then its side, then |ap|^2 - |p|^2
    length2 = []
    for e, ((ax, ay), (bx, by)) in enumerate(edges):
        ux, uy = bx - ax, by - ay
        L2 = max(ux * ux + uy * uy, 1e-18)
        length2.append(L2)
        coef[3 * e:3 * e + 3] = (ux / L2, uy / L2, -(ax * ux + ay * uy) / L2)
        j = 3 * (n_e + e)
        coef[j:j + 3] = (-uy, ux, uy * ax - ux * ay)
        j = 3 * (2 * n_e + e)
        coef[j:j + 3] = (-2.0 * ax, -2.0 * ay, ax * ax + ay * ay)
    q = np.array(coef).reshape(3 * n_e, 3) @ m.rows          # (3E, N)
    t = q[:n_e]
    tc = np.minimum(np.maximum(t, 0.0), 1.0)                   # the nearest point of each edge
    t *= 2.0
    t -= tc
    t *= tc
    t *= np.array(length2)[:, None]
    d2 = q[2 * n_e:]
    d2 += m.r2
    d2 -= t
    dist = np.minimum.reduce(d2, axis=0)
    np.maximum(dist, 0.0, out=dist)
    np.sqrt(dist, out=dist)
    if k > 2:
        inside = np.minimum.reduce(q[n_e:2 * n_e], axis=0) >= -1e-12
        np.negative(dist, out=dist, where=inside)
    return dist


def pressure(grid, contact_xy_mm: np.ndarray, normal_force_n: float,
             g: GelParams) -> np.ndarray:
    """Per-marker normal force p_i (N), Σ p_i = F_N (steps 1-2). ``grid``: the markers, (N, 2) mm
    or a :class:`MarkerGrid`."""
    m = MarkerGrid.of(grid)
    if normal_force_n <= 0.0 or len(contact_xy_mm) == 0:
        return np.zeros(len(m.z))
    a = g.contact_radius_mm * normal_force_n ** (1.0 / 3.0)
    s = polygon_distance(m, contact_xy_mm)
    x = s * (-0.5 / a)                  # e / 2a, e = a - s the depth inside the widened patch
    x += 0.5
    np.maximum(x, 0.0, out=x)
    np.minimum(x, 1.0, out=x)
    w = 2.0 - x
    w *= x                              # x (2 - x): parabolic over a rim 2a wide
    total = np.add.reduce(w)
    if total <= 0.0:  # the patch fell between markers: give it to the nearest one
        w[np.argmin(s)] = 1.0
        total = 1.0
    w *= normal_force_n / total
    return w


@dataclass
class TangentialState:
    """The bristle slip state that persists between frames: per marker, the object's accumulated
    surface motion relative to the pad since the marker came into contact (mm, complex x + i y),
    each capped at the marker's saturation μ p_i / k_t."""

    slip_mm: np.ndarray | None = None


def relative_surface_motion(grid, R_delta: np.ndarray, t_delta_mm: np.ndarray) -> np.ndarray:
    """(N, 2) in-plane motion of the object's surface points at the markers (``grid``: (N, 2) mm
    or a :class:`MarkerGrid`), for a rigid relative motion x -> R_delta x + t_delta of the object
    in the pad frame since the last frame (mm). The markers lie in the plane z = 0, so only
    R_delta's upper-left block acts on them: (R - I) x + t, one product with the rows (x, y, 1)."""
    R = R_delta.tolist()
    A = np.array([[R[0][0] - 1.0, R[1][0]], [R[0][1], R[1][1] - 1.0],
                  [float(t_delta_mm[0]), float(t_delta_mm[1])]])
    return MarkerGrid.of(grid).cols @ A


# The partial-slip passes stop once a re-solve would move no marker by more than this (mm), far
# below the sensor's noise (0.003 mm, tacframe.sim.params).
SETTLED_MM = 1e-6


def _saturate(v: np.ndarray, mag: np.ndarray, cap: np.ndarray) -> None:
    """Scale each v_i whose magnitude ``mag`` (|v|, overwritten) exceeds ``cap`` down to it, in
    place. The factor cap / max(|v|, cap) is exactly 1 below the cap: the others keep every bit."""
    np.maximum(mag, cap, out=mag)
    np.divide(cap, mag, out=mag)
    v *= mag


def tangential_field(grid, p_n: np.ndarray, force_t_n: np.ndarray, moment_n_nmm: float,
                     state: TangentialState, motion_mm: np.ndarray, g: GelParams,
                     passes: int = 8) -> tuple[np.ndarray, dict]:
    """Per-marker tangential displacement (N, 2) in mm (steps 3-4), and diagnostics: the share
    of stuck markers and the partial-slip passes run (at most ``passes``).

    ``grid``: the markers, (N, 2) mm or a :class:`MarkerGrid`.
    ``force_t_n``: the tangential force the object applies to the pad (2,), N.
    ``moment_n_nmm``: the moment of the per-point contact forces about the pressure centroid, N·mm.
    ``motion_mm``: (N, 2) the object's surface motion over each marker since the last frame
    (:func:`relative_surface_motion`): it loads the bristles where PyBullet's rigid contact
    reports no force for it (the torsion of a point contact, the sliding direction).

    In-plane vectors are complex numbers x + i y here (:class:`MarkerGrid`).
    """
    m = MarkerGrid.of(grid)
    n_all = len(m.z)
    out = np.zeros(n_all, np.complex128)
    kt = g.shear_stiffness_n_per_mm
    if state.slip_mm is None or state.slip_mm.shape != (n_all,):
        state.slip_mm = np.zeros(n_all, np.complex128)
    b = state.slip_mm
    idx = np.nonzero(p_n > 0.0)[0]
    if not len(idx):
        b[:] = 0.0                               # a bristle that leaves the contact relaxes
        return out.view(float).reshape(n_all, 2), {"stuck_fraction": 0.0, "passes": 0}
    p = p_n[idx]
    cap = p * (g.friction / kt)                  # μ p_i / k_t, the most a marker can deflect (mm)
    bi = b[idx]
    bi += np.ascontiguousarray(motion_mm, dtype=float).view(np.complex128).ravel()[idx]
    _saturate(bi, np.abs(bi), cap)
    b[:] = 0.0
    b[idx] = bi
    z = m.z[idx]
    add = np.add.reduce                          # ndarray.sum without its Python wrapper
    r = z - np.dot(p, z) / add(p)                # from the pressure centroid
    r2 = np.abs(r)
    r2 *= r2
    # The rigid stick field on top of the bristle state, u + θ i r on the stuck markers. Force:
    # PyBullet reports the whole tangential force, sliding included, so the field must carry
    # exactly F_t. Moment: PyBullet omits the torsion of a point contact, which the bristle twist
    # supplies, so the reported moment comes on top of the bristles' own.
    force = complex(force_t_n[0], force_t_n[1]) / kt
    moment = moment_n_nmm / kt + float(np.vdot(r, bi).imag)
    n, polar = len(idx), max(float(add(r2)), 1e-12)
    reach = math.sqrt(polar)                     # no marker lies farther from the centroid
    u = (force - complex(add(bi))) / n
    theta = moment_n_nmm / (kt * polar)
    stuck_fraction = 1.0
    d = np.empty_like(bi)
    mag = np.empty(n)
    done = 0
    for done in range(1, passes + 1):
        np.multiply(r, 1j * theta, out=d)        # the twist: a rotation by θ moves r by i θ r
        d += bi
        d += u
        np.abs(d, out=mag)
        over = mag > cap
        n_over = int(np.count_nonzero(over))
        if n_over:
            _saturate(d, mag, cap)                        # the saturated ones to μ p_i / k_t
        stuck_fraction = 1.0 - n_over / n
        if not n_over or n_over == n:
            break
        # Re-solve u and θ on the stuck markers so the total force and moment are carried.
        du = (force - complex(add(d))) / (n - n_over)
        dtheta = (moment - float(np.vdot(r, d).imag)) / max(polar - float(np.dot(r2, over)), 1e-12)
        if abs(du) < SETTLED_MM and abs(dtheta) * reach < SETTLED_MM:
            break                                # the field would move by less than that
        u, theta = u + du, theta + dtheta
    out[idx] = d
    return out.view(float).reshape(n_all, 2), {"stuck_fraction": stuck_fraction, "passes": done}


def coupling_matrix(n: int, pitch_mm: float, length_mm: float) -> np.ndarray:
    """(n, n) spreading along one grid axis (step 5): column j is a Gaussian of σ =
    ``length_mm`` centred on marker j, sampled at the pitch and scaled to sum to 1 on an
    unbounded grid, so near the pad's edge part of a load spreads off the markers. σ = 0: none."""
    if length_mm <= 0.0:
        return np.eye(n)
    x = np.arange(n) * (pitch_mm / length_mm)
    K = np.exp(-0.5 * (x[:, None] - x[None, :]) ** 2)
    return K / np.exp(-0.5 * (np.arange(1 - n, n) * (pitch_mm / length_mm)) ** 2).sum()


def couple(field: np.ndarray, K_rows: np.ndarray, K_cols: np.ndarray) -> np.ndarray:
    """The displacement the gel's surface shows for a local field (step 5): (N, C) in grid order
    (row i = cell (i // cols, i % cols)), spread along y by ``K_rows`` and along x by
    ``K_cols`` (:func:`coupling_matrix`): K_rows F K_cols^T for each component's (rows, cols)
    image F. Returns a C-contiguous (N, C) array."""
    rows, cols = len(K_rows), len(K_cols)
    images = field.T.reshape(-1, rows, cols)
    return np.ascontiguousarray((K_rows @ images @ K_cols.T).reshape(-1, rows * cols).T)


@dataclass
class GelReading:
    """One frame of one pad, in the pad frame C (mm, N)."""

    displacements_mm: np.ndarray      # (N, 3), noise included
    forces_n: np.ndarray              # (N, 3) per marker: k_t times the local shear, and p_i
    valid: np.ndarray                 # (N,) bool: False for a dropped-out marker
    normals: np.ndarray | None        # (N, 3) when the pad reports normals
    normal_force_n: float
    stuck_fraction: float


class GelPad:
    """One pad's gel between frames: its slip state and the object's last pose in the pad frame.

    ``measure`` takes the contacts the engine reports on the pad, pressing ones only (the
    positions in the pad's face, mm, and each point's whole contact force on the pad, N, both in
    C), and the object's pose in C. Noise and dropouts draw from ``rng`` in that order."""

    def __init__(self, g: GelParams, rng: np.random.Generator, noise_mm: float = 0.0,
                 dropout_fraction: float = 0.0, normals: bool = False):
        self.g, self.rng = g, rng
        self.noise_mm, self.dropout = noise_mm, dropout_fraction
        self.normals = normals
        self.markers = MarkerGrid.of(marker_grid(g))
        self.grid = self.markers.xy
        self.K_rows = coupling_matrix(g.rows, g.pitch_mm, g.coupling_length_mm)
        self.K_cols = coupling_matrix(g.cols, g.pitch_mm, g.coupling_length_mm)
        self.state = TangentialState()
        self._R_CO_prev = None
        self._p_CO_prev = None

    def marker_normals(self, p: np.ndarray, normal_C: np.ndarray) -> np.ndarray:
        """The markers under the patch take the contact's mean normal, out of the gel toward
        the object (``normal_C``, the engine's normal on the pad times each point's normal force,
        summed); the others +z, the unloaded gel's. One normal per patch (docs/tactile-model.md,
        known limits)."""
        out = np.zeros((len(self.grid), 3))
        out[:, 2] = 1.0
        size = float(np.linalg.norm(normal_C))
        if size > 1e-12:
            out[p > 0.0] = normal_C / size
        return out

    def measure(self, contact_xy_mm: np.ndarray, force_C_n: np.ndarray, R_CO: np.ndarray,
                p_CO_mm: np.ndarray, normal_C: np.ndarray | None = None) -> GelReading:
        g, m = self.g, self.markers
        forces_K = force_C_n.tolist()           # the few contact points, as Python floats
        fx, fy, fz = (math.fsum(c) for c in zip(*forces_K)) if forces_K else (0.0, 0.0, 0.0)
        fn, f_pad_t = -fz, (fx, fy)
        p = pressure(m, contact_xy_mm, fn, g)
        # The object's rigid motion relative to the pad since the last frame, in C (mm).
        if self._R_CO_prev is None or not fn:
            motion = np.zeros((len(self.grid), 2))
        else:
            R_d = R_CO @ self._R_CO_prev.T
            motion = relative_surface_motion(m, R_d, p_CO_mm - R_d @ self._p_CO_prev)
        self._R_CO_prev, self._p_CO_prev = R_CO, p_CO_mm
        moment = 0.0
        total = float(np.add.reduce(p))
        if forces_K and fn > 0 and total > 0:
            c = complex(np.dot(p, m.z)) / total             # the pressure centroid
            moment = math.fsum((x - c.real) * f[1] - (y - c.imag) * f[0]
                               for (x, y), f in zip(contact_xy_mm.tolist(), forces_K))
        dt_xy, diag = tangential_field(m, p, f_pad_t, moment, self.state, motion, g)
        n = len(self.grid)
        local = np.empty((3, n))                # one row a component: the images couple() spreads
        local[:2] = dt_xy.T
        np.multiply(p, -1.0 / g.normal_stiffness_n_per_mm, out=local[2])
        d = couple(local.T, self.K_rows, self.K_cols)
        if self.noise_mm > 0:
            d += self.rng.normal(0.0, self.noise_mm, (n, 3))
        valid = np.ones(n, bool)
        if self.dropout > 0:
            valid &= self.rng.random(n) >= self.dropout
        forces = np.empty((n, 3))
        np.multiply(dt_xy, g.shear_stiffness_n_per_mm, out=forces[:, :2])
        forces[:, 2] = p
        normals = self.marker_normals(p, normal_C) if self.normals else None
        return GelReading(d, forces, valid, normals, fn, diag["stuck_fraction"])
