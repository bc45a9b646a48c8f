"""The engine-independent gel model (tacframe.sim.gel): pure shear, pure twist, slip onset at the
rim, saturation at μN, the elastic coupling."""
import numpy as np
import pytest

from tacframe import TactileFrame
from tacframe.method.features import sensor_features
from tacframe.sim import gel as tm

# Signatures hold for any parameters; these are a softer, less grippy gel than the defaults.
G = tm.GelParams(shear_stiffness_n_per_mm=0.05, contact_radius_mm=2.0, friction=0.8)
GRID = tm.marker_grid(G)
SQUARE = np.array([[-11.0, -11.0], [11.0, -11.0], [11.0, 11.0], [-11.0, 11.0]])


def frame(p, dt):
    d = np.column_stack([dt, -p / G.normal_stiffness_n_per_mm])
    return TactileFrame("s", 0, 0.0, np.column_stack([GRID, np.zeros(len(GRID))]) + d, d,
                        np.ones(len(GRID), bool))


def field(force_t, moment=0.0, motion=None, fn=10.0, poly=SQUARE, state=None):
    p = tm.pressure(GRID, poly, fn, G)
    st = state or tm.TangentialState()
    m = np.zeros((len(GRID), 2)) if motion is None else motion
    d, diag = tm.tangential_field(GRID, p, np.asarray(force_t, float), moment, st, m, G)
    return p, d, diag


def test_pressure_sums_to_the_normal_force_and_is_lowest_at_the_rim():
    p = tm.pressure(GRID, SQUARE, 8.0, G)
    assert p.sum() == pytest.approx(8.0)
    r = np.max(np.abs(GRID), axis=1)
    assert p[r < 4].min() > p[(r > 10) & (p > 0)].max()
    point = tm.pressure(GRID, np.array([[0.0, 0.0]]), 2.0, G)
    assert (point > 0).sum() < 100 and point.argmax() in np.flatnonzero(np.hypot(*GRID.T) < 1.0)


def test_pure_shear_is_uniform_with_S1_equal_to_the_force_over_the_stiffness():
    p, d, diag = field([0.8, -0.4])
    inside = p > 0
    assert diag["stuck_fraction"] == 1.0
    assert np.allclose(d[inside], d[inside][0])
    f = sensor_features(frame(p, d))
    assert np.allclose(f.s1_mm[:2], np.array([0.8, -0.4]) / (G.shear_stiffness_n_per_mm * inside.sum()))
    assert abs(f.s2_mm) < 1e-9


def test_pure_twist_gives_S2_and_no_S1():
    _, d_pos, _ = field([0.0, 0.0], moment=20.0)
    p, d_neg, _ = field([0.0, 0.0], moment=-20.0)
    fp, fn_ = sensor_features(frame(p, d_pos)), sensor_features(frame(p, d_neg))
    assert np.linalg.norm(fp.s1_mm[:2]) < 1e-9
    # +moment about +z drags the gel counter-clockwise: r~ points inward, so S2 < 0 (features.py).
    assert fp.s2_mm < -1e-3 and fn_.s2_mm == pytest.approx(-fp.s2_mm)
    # The relative rotation of the object, with no reported moment (a point contact), loads it too.
    R = np.array([[np.cos(0.01), -np.sin(0.01), 0], [np.sin(0.01), np.cos(0.01), 0], [0, 0, 1]])
    motion = tm.relative_surface_motion(GRID, R, np.zeros(3))
    p, d, _ = field([0.0, 0.0], motion=motion)
    assert sensor_features(frame(p, d)).s2_mm < -1e-3


def test_slip_starts_at_the_rim_and_spreads_inward():
    r = np.max(np.abs(GRID), axis=1)
    fractions, rim_first = [], []
    for load in (2.0, 5.0, 7.0, 9.0):
        p, d, diag = field([load, 0.0], fn=10.0)
        cap = G.friction * p / G.shear_stiffness_n_per_mm
        sat = (p > 0) & (np.hypot(*d.T) >= cap - 1e-12)
        fractions.append(diag["stuck_fraction"])
        if sat.any():
            if (~sat & (p > 0)).any():
                rim_first.append(r[sat].min() >= r[~sat & (p > 0)].max())
    assert fractions[0] == 1.0                         # light load: all stuck
    assert fractions == sorted(fractions, reverse=True) and fractions[-1] < fractions[1]
    assert all(rim_first)                              # saturated markers are outside stuck ones


def test_the_signed_distance_to_a_polygon_is_the_nearest_edge_s():
    """The one-product form against each edge's distance taken directly, for random sets of 1-8
    points ordered around their mean as the model orders them, over the grid; negative where
    every edge has the marker on its inner side."""
    rng = np.random.default_rng(3)
    for k in range(1, 9):
        pts = rng.normal(0.0, 5.0, (k, 2))
        s = tm.polygon_distance(GRID, pts)
        if k == 1:
            assert np.allclose(s, np.hypot(*(GRID - pts[0]).T))
            continue
        order = np.argsort(np.arctan2(*(pts - pts.mean(axis=0))[:, ::-1].T)) if k > 2 else [0, 1]
        poly = pts[order]
        edges = list(zip(poly, np.roll(poly, -1, axis=0)))[: 1 if k == 2 else None]
        near = np.full(len(GRID), np.inf)
        for a, b in edges:
            t = np.clip((GRID - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            near = np.minimum(near, np.hypot(*(GRID - (a + t[:, None] * (b - a))).T))
        assert np.allclose(np.abs(s), near, atol=1e-9)
        if k > 2:
            cross = [(b - a)[0] * (GRID - a)[:, 1] - (b - a)[1] * (GRID - a)[:, 0]
                     for a, b in edges]
            assert np.array_equal(s < 0, np.all(np.array(cross) > 0, axis=0) & (near > 1e-9))


def test_partial_slip_settles_before_the_pass_cap_and_carries_the_force():
    """In partial slip the rim stays saturated; the passes stop once a pass would move no marker
    by more than SETTLED_MM, with the field carrying F_t."""
    p, d, diag = field([7.0, 1.0], fn=10.0)
    assert 0.0 < diag["stuck_fraction"] < 1.0
    assert diag["passes"] < 8
    total = G.shear_stiffness_n_per_mm * d.sum(axis=0)
    assert np.allclose(total, [7.0, 1.0], atol=1e-4)


def test_the_field_saturates_at_mu_N():
    p, d_at, diag = field([G.friction * 10.0, 0.0], fn=10.0)
    _, d_over, _ = field([3 * G.friction * 10.0, 0.0], fn=10.0)
    total = G.shear_stiffness_n_per_mm * d_at.sum(axis=0)
    assert np.linalg.norm(total) == pytest.approx(G.friction * 10.0, rel=1e-6)
    assert np.allclose(d_at, d_over)                   # more load, no more field: it is sliding
    assert diag["stuck_fraction"] < 0.05


def test_the_field_stays_saturated_while_the_object_keeps_sliding_and_twisting():
    """Sliding at μN while also turning: the twist, which PyBullet's forces do not carry, comes
    from the bristles; frame after frame the field stops growing while the motion goes on."""
    st = tm.TangentialState()
    R = np.array([[np.cos(0.02), -np.sin(0.02), 0], [np.sin(0.02), np.cos(0.02), 0], [0, 0, 1]])
    motion = tm.relative_surface_motion(GRID, R, np.array([0.3, 0.0, 0.0]))
    s2 = []
    for _ in range(12):
        p, d, _ = field([G.friction * 10.0, 0.0], motion=motion, state=st)
        s2.append(sensor_features(frame(p, d)).s2_mm)
    total = G.shear_stiffness_n_per_mm * d.sum(axis=0)
    assert np.linalg.norm(total) <= G.friction * 10.0 + 1e-9
    assert s2[-1] < 0 and abs(s2[-1] - s2[-2]) < 1e-9 and abs(s2[-1]) >= abs(s2[0])


# Step 5, the elastic coupling: the field the sensor reports is the local one spread over the
# gel's thickness.
K = tm.coupling_matrix(G.rows, G.pitch_mm, G.coupling_length_mm)


def coupled_frame(p, dt):
    d = tm.couple(np.column_stack([dt, -p / G.normal_stiffness_n_per_mm]), K, K)
    return TactileFrame("s", 0, 0.0, np.column_stack([GRID, np.zeros(len(GRID))]) + d, d,
                        np.ones(len(GRID), bool))


def test_coupling_spreads_a_point_load_over_the_gel_thickness_and_keeps_its_sum():
    assert np.array_equal(tm.coupling_matrix(20, 1.2, 0.0), np.eye(20))
    sums = K.sum(axis=0)
    assert np.allclose(sums[5:15], 1.0) and 0.5 < sums[0] < 0.8  # an edge load spreads partly off
    local = np.zeros((len(GRID), 3))
    centre = 9 * G.cols + 9
    local[centre] = [0.3, -0.1, -0.2]
    d = tm.couple(local, K, K)
    assert np.allclose(d.sum(axis=0), local[centre])           # the interior load, all of it
    dist = np.hypot(*(GRID - GRID[centre]).T)
    assert d[centre, 0] < 0.3 * 0.25                           # the peak spreads ...
    assert np.all(np.sign(d[dist < 2.5]) == np.sign(local[centre]))   # ... to its neighbours
    spread = np.sqrt((np.abs(d[:, 0]) * (GRID[:, 0] - GRID[centre, 0]) ** 2).sum() / d[:, 0].sum())
    assert spread == pytest.approx(G.coupling_length_mm, rel=0.1)     # σ along each axis
    uniform = tm.couple(np.tile([0.1, 0.2, -0.05], (len(GRID), 1)), K, K)
    inner = np.max(np.abs(GRID), axis=1) < 7
    assert np.allclose(uniform[inner], [0.1, 0.2, -0.05])      # a uniform field stays uniform


def test_the_signatures_hold_through_the_coupling():
    p, d, _ = field([0.8, -0.4])                                # pure shear
    f = sensor_features(coupled_frame(p, d))
    assert f.s1_mm[:2] / np.linalg.norm(f.s1_mm[:2]) == pytest.approx(np.array([2, -1]) / 5 ** 0.5)
    assert abs(f.s2_mm) < 1e-9
    p, d_pos, _ = field([0.0, 0.0], moment=20.0)                # pure twist
    fp = sensor_features(coupled_frame(p, d_pos))
    assert np.linalg.norm(fp.s1_mm[:2]) < 1e-9 and fp.s2_mm < -1e-3
    _, d_at, _ = field([G.friction * 10.0, 0.0])                # saturation
    _, d_over, _ = field([3 * G.friction * 10.0, 0.0])
    assert np.allclose(coupled_frame(p, d_at).displacements_mm, coupled_frame(p, d_over).displacements_mm)


def test_a_point_contact_shows_a_wider_patch_and_less_S1_for_the_same_shear():
    """Why it matters: on a point contact (the mouse, a cylinder's line) the local model put the
    whole shear on the few markers under the patch; the gel spreads it, so the patch the
    controller sees is wider and |S1|, the mean over it, is smaller, as on a real gel."""
    point = np.array([[0.0, 0.0]])
    p, d, _ = field([0.4, 0.0], fn=3.0, poly=point)
    local, coupled = sensor_features(frame(p, d)), sensor_features(coupled_frame(p, d))
    assert coupled.contact_count > 1.3 * local.contact_count
    assert np.linalg.norm(coupled.s1_mm[:2]) < 0.8 * np.linalg.norm(local.s1_mm[:2])
