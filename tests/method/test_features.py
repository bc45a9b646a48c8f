"""S1 and S2 on synthetic marker fields with known answers, and their invariances."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tacframe import TactileFrame
from tacframe.geometry import rot_z
from tacframe.method.features import hand_features, sensor_features
from tests.method.synth import GRID, R_LEFT, R_RIGHT, frame


def test_uniform_shear_gives_S1_the_shear_and_S2_zero():
    f = sensor_features(frame(shear_mm=(0.3, -0.1), indent_mm=0.2))
    assert np.allclose(f.s1_mm, [0.3, -0.1, -0.2])
    assert abs(f.s2_mm) < 1e-12
    assert f.contact_count == 400


def test_pure_twist_about_the_patch_centroid():
    phi = 0.01
    f = sensor_features(frame(twist_rad=phi, patch_radius_mm=6.0, centre_mm=(2.4, -1.2)))
    assert np.allclose(f.s1_mm[:2], 0.0, atol=1e-12)
    assert np.allclose(f.centroid_mm[:2], [2.4, -1.2], atol=0.05)
    # r~ points from the marker to the centroid, so +φ about n gives S2 = -φ mean|r|.
    inside = np.hypot(GRID[:, 0] - 2.4, GRID[:, 1] + 1.2) <= 6.0
    mean_r = np.hypot(GRID[inside, 0] - 2.4, GRID[inside, 1] + 1.2).mean()
    assert f.s2_mm == pytest.approx(-phi * mean_r, rel=0.02)
    assert sensor_features(frame(twist_rad=-phi, patch_radius_mm=6.0,
                                 centre_mm=(2.4, -1.2))).s2_mm == pytest.approx(phi * mean_r, rel=0.02)


def test_twist_of_the_object_about_the_pivot_is_positive_S2_in_the_hand():
    """The object turning +φ about hand +y: about +n for the left pad, -n for the right pad."""
    left = sensor_features(frame(twist_rad=0.01, patch_radius_mm=6))
    right = sensor_features(frame(twist_rad=-0.01, patch_radius_mm=6))
    pivot = np.array([0.0, 1.0, 0.0])
    h = hand_features([left, right], [R_LEFT, R_RIGHT], pivot, +1.0)
    assert h.s2_mm > 0 and h.slip_mm < 1e-9
    assert hand_features([left, right], [R_LEFT, R_RIGHT], pivot, -1.0).s2_mm == -h.s2_mm


def test_indentation_is_not_slip():
    """Both pads indent along their own -z: that is grip, and |S1| (tangential) stays zero."""
    f = [sensor_features(frame(indent_mm=0.6)) for _ in range(2)]
    h = hand_features(f, [R_LEFT, R_RIGHT], np.array([0.0, 1.0, 0.0]), 1.0)
    assert h.slip_mm < 1e-12
    assert np.allclose(h.normal_hand, [0, 1, 0])


def test_object_slip_along_the_hand_is_seen_by_both_pads():
    # The object slides along hand -z: for the left pad (sensor y -> hand -z ... ) work it out by R^T.
    slide_hand = np.array([0.0, 0.0, -0.2])
    left = sensor_features(frame(shear_mm=(R_LEFT.T @ slide_hand)[:2]))
    right = sensor_features(frame(shear_mm=(R_RIGHT.T @ slide_hand)[:2]))
    h = hand_features([left, right], [R_LEFT, R_RIGHT], np.array([0.0, 1.0, 0.0]), 1.0)
    assert np.allclose(h.s1_tangential_mm, slide_hand) and h.slip_mm == pytest.approx(0.2)


def test_partial_slip_rim_saturated():
    """A stuck core with a slipping rim: S1 is the mean over the contact markers only."""
    r = np.hypot(GRID[:, 0], GRID[:, 1])
    extra = np.zeros((400, 3))
    patch = r <= 7.0
    core = r <= 4.0
    extra[patch & ~core, 0] = 0.1          # the rim has slid further
    f = sensor_features(frame(shear_mm=(0.2, 0.0), patch_radius_mm=7.0, extra=extra))
    expected = 0.2 + 0.1 * (patch & ~core).sum() / patch.sum()
    assert f.s1_mm[0] == pytest.approx(expected) and f.contact_count == patch.sum()
    assert abs(f.s2_mm) < 1e-9


def test_markers_out_of_contact_do_not_dilute():
    a = sensor_features(frame(shear_mm=(0.2, 0.0), patch_radius_mm=5.0))
    assert a.s1_mm[0] == pytest.approx(0.2) and a.contact_count < 400


def test_nan_inf_invalid_and_out_of_range_markers_are_excluded():
    base = frame(shear_mm=(0.2, 0.1))
    d = base.displacements_mm.copy()
    p = base.positions_mm.copy()
    d[0] = np.nan
    d[1, 0] = np.inf
    p[2, 1] = np.nan
    d[3, 0] = 50.0                          # out of range
    valid = np.ones(400, bool)
    valid[4] = False
    d[4] = 99.0                              # the driver flagged it
    f = sensor_features(TactileFrame("s", 0, 0.0, p, d, valid))
    assert f.contact_count == 395
    assert np.allclose(f.s1_mm, [0.2, 0.1, -0.2])
    # Five missing markers make the patch slightly asymmetric; with unit r~ a uniform shear then
    # leaks (mean r~) x d into S2, here ~6e-5 mm against ~4e-2 mm for a 0.01 rad twist.
    assert abs(f.s2_mm) < 1e-4


def test_no_contact_gives_zero_features():
    f = sensor_features(frame(indent_mm=0.0))
    assert f.contact_count == 0 and not f.s1_mm.any() and f.s2_mm == 0.0
    h = hand_features([f, f], [R_LEFT, R_RIGHT], np.array([0.0, 1.0, 0.0]), 1.0)
    assert not h.in_contact and h.slip_mm == 0.0


def test_normals_from_the_sensor_are_used():
    base = frame(shear_mm=(0.1, 0.0))
    tilt = np.array([0.0, math.sin(0.3), math.cos(0.3)])
    f = sensor_features(TactileFrame("s", 0, 0.0, base.positions_mm, base.displacements_mm,
                                     base.valid, normals=np.tile(tilt, (400, 1))))
    assert np.allclose(f.normal, tilt)


def test_a_sensor_giving_its_normals_as_plus_z_reads_what_one_giving_none_does():
    """S2 about +z without normals (two products) and from the normals' cross product agree."""
    base = frame(shear_mm=(0.1, -0.05), twist_rad=0.01, patch_radius_mm=7.0, centre_mm=(1.2, 2.4))
    up = TactileFrame("s", 0, 0.0, base.positions_mm, base.displacements_mm, base.valid,
                      normals=np.tile([0.0, 0.0, 1.0], (400, 1)))
    a, b = sensor_features(base), sensor_features(up)
    assert a.s2_mm != 0.0
    assert math.isclose(a.s2_mm, b.s2_mm, rel_tol=1e-12) and np.allclose(a.s1_mm, b.s1_mm)


shear = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))


@settings(max_examples=60, deadline=None)
@given(shear=shear, twist=st.floats(-0.02, 0.02), seed=st.integers(0, 2**31 - 1))
def test_invariant_to_marker_order(shear, twist, seed):
    f = frame(shear_mm=shear, twist_rad=twist, patch_radius_mm=8.0)
    perm = np.random.default_rng(seed).permutation(400)
    g = TactileFrame("s", 0, 0.0, f.positions_mm[perm], f.displacements_mm[perm], f.valid[perm])
    a, b = sensor_features(f), sensor_features(g)
    assert np.allclose(a.s1_mm, b.s1_mm, atol=1e-12) and math.isclose(a.s2_mm, b.s2_mm, abs_tol=1e-12)


@settings(max_examples=60, deadline=None)
@given(shear=shear, twist=st.floats(-0.02, 0.02), psi=st.floats(-math.pi, math.pi))
def test_rotating_the_sensor_frame(shear, twist, psi):
    """Mount the sensor turned by ψ about its normal (and say so in R_HC): S1 turns with the
    frame in the sensor, S2 does not change, and the hand-frame features are the same."""
    f = frame(shear_mm=shear, twist_rad=twist, patch_radius_mm=8.0)
    Rz = rot_z(psi)
    g = TactileFrame("s", 0, 0.0, f.positions_mm @ Rz.T, f.displacements_mm @ Rz.T, f.valid)
    a, b = sensor_features(f), sensor_features(g)
    assert np.allclose(Rz @ a.s1_mm, b.s1_mm, atol=1e-12)
    assert math.isclose(a.s2_mm, b.s2_mm, rel_tol=1e-9, abs_tol=1e-12)
    pivot = np.array([0.0, 1.0, 0.0])
    ha = hand_features([a], [R_LEFT], pivot, 1.0)
    hb = hand_features([b], [R_LEFT @ Rz.T], pivot, 1.0)
    assert np.allclose(ha.s1_mm, hb.s1_mm, atol=1e-12) and math.isclose(ha.s2_mm, hb.s2_mm,
                                                                         rel_tol=1e-9, abs_tol=1e-12)


def test_a_driver_contact_mask_replaces_the_indentation_test():
    """A 2D gel (z = 0) says which markers touch: they count, uniformly weighted."""
    from tacframe.interfaces import TactileFrame
    from tacframe.method.features import sensor_features
    xs, ys = np.meshgrid(np.arange(-2.0, 3.0), np.arange(-2.0, 3.0))
    ref = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(25)])
    d = np.zeros((25, 3))
    d[:, 0] = 0.1                                    # a uniform 0.1 mm shear in x
    contact = np.abs(ref[:, 0]) <= 1.0              # the middle three columns touch
    d[~contact] = 0.0
    frame = TactileFrame("gel", 0, 0.0, ref + d, d, np.ones(25, bool), contact=contact)
    f = sensor_features(frame)
    assert f.contact_count == 15
    assert np.allclose(f.s1_mm, [0.1, 0, 0])
    without = sensor_features(TactileFrame("gel", 0, 0.0, ref + d, d, np.ones(25, bool)))
    assert without.contact_count == 0                # no indentation, no contact
