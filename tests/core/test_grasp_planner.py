"""The engine-free grasp planner (tacframe.sim.grasp and tacframe.sim.feasibility) on face maps
drawn by hand: where it pinches, and when it refuses, with the physics."""
import math

import numpy as np
import pytest

from tacframe.cli import grasp_text
from tacframe.errors import ObjectRefused
from tacframe.sim.feasibility import (check_touched, explain, margins, refusal,
                                      touched_radius_m)
from tacframe.sim.grasp import (BEARING_DEPTH_M, MAP_PITCH_M, MAX_AXIS_TILT_DEG,
                                 ROLL_SAME_PLACE_M, SECTION_SHIFT_M, GraspPlan, choose,
                                 face_normals_K, pinch_angle_deg, prefer_roll, rolls_deg,
                                 table_lever_m)
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M

PAD_HALF_M = 0.012
OPENING_M = 0.11


def _map(y_plus_fn, y_minus_fn, length_m=0.12, height_m=0.04):
    """A face map over an object ``length_m`` long and ``height_m`` high in K's x-z plane."""
    xs = np.arange(-length_m / 2, length_m / 2 + 1e-9, MAP_PITCH_M)
    zs = np.arange(-height_m / 2, height_m / 2 + 1e-9, MAP_PITCH_M)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    y_plus, y_minus = y_plus_fn(X, Z), y_minus_fn(X, Z)
    return xs, zs, y_plus, y_minus, np.ones(X.shape, bool)


def _choose(m, friction, x_request_m=0.0, table_K=None):
    return choose(*m, x_request_m, np.eye(3), PAD_HALF_M, OPENING_M, friction, table_K)


def test_face_normals_follow_the_slope():
    """y = 0.01 + x tan 30° seen from +y faces 30° from +y, tilted toward -x."""
    xs, zs, y_plus, y_minus, _ = _map(lambda X, Z: 0.01 + X * math.tan(math.radians(30)),
                                      lambda X, Z: -0.01 + 0 * X)
    n = face_normals_K(y_plus, 1.0)
    assert n[5, 5] == pytest.approx([-0.5, math.sqrt(3) / 2, 0.0], abs=1e-9)
    assert face_normals_K(y_minus, -1.0)[5, 5] == pytest.approx([0.0, -1.0, 0.0])
    edge = y_plus.copy()
    edge[:3] = np.nan                            # the material's edge: a one-sided slope
    assert face_normals_K(edge, 1.0)[3, 5] == pytest.approx(n[5, 5], abs=1e-9)


def test_parallel_faces_are_antipodal_and_offset_points_are_not():
    up, down = np.array([[0.0, 1.0, 0.0]]), np.array([[0.0, -1.0, 0.0]])
    assert pinch_angle_deg(np.array([[0.0, 0.01, 0.0]]), up,
                           np.array([[0.0, -0.01, 0.0]]), down) == pytest.approx(0.0, abs=1e-6)
    # One contact 20 mm along x from the other, across a 20 mm section: 45° off both normals.
    assert pinch_angle_deg(np.array([[0.02, 0.01, 0.0]]), up,
                           np.array([[0.0, -0.01, 0.0]]), down) == pytest.approx(45.0)
    # A tilted face whose normal points along the line between the contacts: antipodal again.
    tilted = np.array([[math.sin(math.radians(45)), math.cos(math.radians(45)), 0.0]])
    assert pinch_angle_deg(np.array([[0.02, 0.01, 0.0]]), tilted,
                           np.array([[0.0, -0.01, 0.0]]), -tilted) == pytest.approx(0.0, abs=1e-6)


def test_a_box_is_pinched_where_asked():
    plan = _choose(_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=0.5,
                   x_request_m=-0.03)
    assert plan.fits and plan.antipodal and plan.pinch_deg == pytest.approx(0.0, abs=1e-6)
    assert plan.centre_K[0] == pytest.approx(-0.03, abs=MAP_PITCH_M)
    assert plan.width_m == pytest.approx(0.03)


def test_a_pad_rim_on_a_steep_face_moves_the_grasp_to_where_the_faces_are_parallel():
    """A wedge whose +y face rises 30° for x > 0 and is flat for x < 0: at x = 0 the pad's rim
    meets the 30° slope (outside atan 0.5 = 26.6°); the nearest section where the pad's outermost
    point is on the flat lies about a pad's half-width along -x (within a cell of the map: the
    slope at the kink is the mean of its two sides)."""
    m = _map(lambda X, Z: 0.01 + np.maximum(X, 0.0) * math.tan(math.radians(30)),
             lambda X, Z: -0.01 + 0 * X)
    plan = _choose(m, friction=0.5)
    assert plan.antipodal and plan.pinch_deg <= math.degrees(math.atan(0.5))
    assert plan.centre_K[0] <= -PAD_HALF_M + MAP_PITCH_M + 1e-9
    # With μ = 1 the cone's half-angle is 45°: the requested section holds. There the +y pad
    # bears on the slope's top, at its rim, about 10 mm along x from where the -y pad bears on
    # the flat, and the pivot axis tilts 20°: in the air the section stands (it sets gravity's
    # lever), in contact the grasp moves toward the flat, until the slope under the pad rises
    # less than BEARING_DEPTH_M above it and the flat bears too (within a cell of the map).
    plan = _choose(m, friction=1.0)
    assert plan.antipodal and plan.centre_K[0] == pytest.approx(0.0, abs=1e-9)
    assert plan.axis_tilt_deg > 10.0
    plan = _choose(m, friction=1.0, table_K=TABLE_K)
    assert plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    rise_m = (plan.centre_K[0] + PAD_HALF_M - MAP_PITCH_M) * math.tan(math.radians(30))
    assert plan.centre_K[0] < 0.0 and rise_m <= BEARING_DEPTH_M


# In contact, a point the object rests on far along -x: every section's table lever is long.
TABLE_K = np.array([-0.2, 0.0, -0.05])


def _ridges(z_minus_fn):
    """Two rounded ridges, 20 mm apart: the +y face's along z = 0, the -y face's along
    z = ``z_minus_fn``(x); each falls 2 mm (BEARING_DEPTH_M) 10 mm either side of its crest."""
    return _map(lambda X, Z: 0.01 - 20.0 * Z ** 2,
                lambda X, Z: -0.01 + 20.0 * (Z - z_minus_fn(X)) ** 2)


def test_the_grasp_moves_to_where_the_pivot_axis_lies_along_the_closing_axis():
    """The -y ridge runs diagonally (z = 0.3 x): asked for x = 30 mm, the pads would bear 9 mm
    apart in z across a 20 mm section, and the object would turn about a line tilted 15° or more
    off the closing axis. In contact the planner moves along the long axis to where the ridges
    cross; in the air it keeps the section asked for, which sets gravity's lever."""
    m = _ridges(lambda X: 0.3 * X)
    plan = _choose(m, friction=1.0, x_request_m=0.03, table_K=TABLE_K)
    assert plan.fits and plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    assert abs(plan.centre_K[0]) < 0.005 and plan.moved_m > 0.025
    air = _choose(m, friction=1.0, x_request_m=0.03)
    assert air.centre_K[0] == pytest.approx(0.03, abs=1e-9) and air.axis_tilt_deg > 10.0
    # Where the ridges lie opposite along the whole object, the grasp stays where asked.
    straight = _choose(_ridges(lambda X: 0.0 * X), friction=1.0, x_request_m=0.03,
                       table_K=TABLE_K)
    assert straight.centre_K[0] == pytest.approx(0.03, abs=1e-9)
    assert straight.axis_tilt_deg == pytest.approx(0.0, abs=1e-6)


def test_the_grasp_moves_across_the_long_axis_off_a_boss():
    """Both faces carry a ridge along z = 0, but the -y face also a boss 3 mm prouder at
    z = 15 mm, all along the object. Centred on the material, the -y pad bears on the boss near
    its rim and the object would turn about a line tilted some 20° off the closing axis; moving
    along the long axis cannot help. In contact and in the air alike the planner moves the
    centre across the long axis (within SECTION_SHIFT_M) until the pad clears the boss, and keeps
    the place asked for along it."""
    def minus(X, Z):
        return np.minimum(-0.01 + 20.0 * Z ** 2, -0.013 + 20.0 * (Z - 0.015) ** 2)
    m = _map(lambda X, Z: 0.01 - 20.0 * Z ** 2, minus)
    for table_K in (TABLE_K, None):
        plan = _choose(m, friction=1.0, x_request_m=0.03, table_K=table_K)
        assert plan.fits and plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
        assert plan.centre_K[0] == pytest.approx(0.03, abs=1e-9)
        assert -SECTION_SHIFT_M - 1e-9 <= plan.centre_K[2] < -0.001
    middle = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, None,
                    lambda c: abs(c.centre_K[2]) < 1e-9)        # only the middle passes
    assert middle.centre_K[2] == pytest.approx(0.0, abs=1e-9) and middle.axis_tilt_deg > 10.0


def test_with_no_section_on_the_axis_the_least_tilted_is_attempted():
    """The ridges 8 mm apart in z all along: every section tilts the axis, by about the same;
    the planner returns a holdable section, and the check passes it (nothing is refused for
    a tilt)."""
    plan = _choose(_ridges(lambda X: 0.008 + 0.0 * X), friction=1.0, x_request_m=0.03,
                   table_K=TABLE_K)
    assert plan.fits and plan.antipodal and plan.axis_tilt_deg > MAX_AXIS_TILT_DEG
    assert refusal(plan, mass_kg=0.1, friction=1.0, force_range_n=(0.5, 20.0), lever_m=0.03,
                   table_lever_m=0.2, spin_m=0.0015, scenario="contact",
                   max_opening_m=OPENING_M) is None


def test_faces_steeper_than_the_friction_cone_everywhere_are_refused_with_the_physics():
    m = _map(lambda X, Z: 0.02 + X * math.tan(math.radians(35)), lambda X, Z: -0.01 + 0 * X,
             length_m=0.06)
    plan = _choose(m, friction=0.5)
    assert plan.fits and not plan.antipodal and plan.pinch_deg > 30.0
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("no antipodal pinch") and "atan 0.50 = 27°" in why and "squeeze" in why


def test_too_wide_comes_before_the_pinch():
    plan = _choose(_map(lambda X, Z: 0.06 + 0 * X, lambda X, Z: -0.06 + 0 * X), friction=0.5)
    assert not plan.fits
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("too wide")


def test_a_sheet_is_pinched_where_it_is_thick_enough_or_refused_as_too_thin():
    """A 1 mm sheet: the pads' drives stop 0.5 mm short of the centre each, so the grip would
    press on nothing. Where a 3 mm rib runs across it, the nearest section whose pads reach the
    rib is taken."""
    sheet = _map(lambda X, Z: 0.0005 + 0 * X, lambda X, Z: -0.0005 + 0 * X)
    plan = _choose(sheet, friction=0.5)
    assert not plan.fits and plan.too_thin and plan.width_m == pytest.approx(0.001)
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("too thin") and "1.0 mm" in why and "press on nothing" in why
    rib = _map(lambda X, Z: np.where(X > 0.03, 0.0015, 0.0005),
               lambda X, Z: np.where(X > 0.03, -0.0015, -0.0005))
    plan = _choose(rib, friction=0.5)
    assert plan.fits and not plan.too_thin and plan.width_m == pytest.approx(0.003)
    assert 0.03 - PAD_HALF_M < plan.centre_K[0] <= 0.03 - PAD_HALF_M + MAP_PITCH_M + 1e-9


def test_in_the_air_the_torsion_bounds_gravitys_torque_from_both_sides():
    """2 F_min (μ r + s) < m g d <= 2 F_max (μ r + s), r the contacts' spread about their
    centroid: 0 for the single point where a pad's rim meets a slope."""
    plan = _choose(_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=1.0)
    assert plan.patch_radius_m == pytest.approx(0.0092, abs=0.0005)   # a 24 mm square's mean
    kw = dict(friction=1.0, force_range_n=(0.5, 20.0), table_lever_m=0.03, spin_m=0.003,
              scenario="air", max_opening_m=OPENING_M)
    torsion_max = 2 * 20.0 * (plan.patch_radius_m + 0.003)            # about 490 N·mm
    heavy = torsion_max / (9.81 * 0.05) * 1.05
    assert refusal(plan, mass_kg=heavy, lever_m=0.05, **kw).startswith("too heavy for its lever")
    assert refusal(plan, mass_kg=heavy / 1.1, lever_m=0.05, **kw) is None
    assert refusal(plan, mass_kg=0.01, lever_m=0.01, **kw).startswith("a lever too short")


def test_a_lost_grasp_is_explained_by_the_physics_at_the_force_it_was_held_with():
    """The feasibility check allows for the grip's maximum; at the grasp force itself the weight,
    gravity's torque or a pinch near its cone's edge can still lose the object."""
    plan = GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, True, pinch_deg=10.0)
    kw = dict(friction=1.0, spin_m=0.003, force_n=10.0, scenario="air", loads_n=(0.0, 9.0))
    assert explain(plan, mass_kg=0.05, lever_m=0.02, **kw) is None       # 9.8 under 100 N·mm
    why = explain(plan, mass_kg=0.3, lever_m=0.05, **kw)                   # 147 N·mm over 100
    assert why.startswith("gravity's torque") and "147.2 N·mm" in why and "100.0 N·mm" in why
    assert explain(plan, mass_kg=0.3, lever_m=0.05, **{**kw, "scenario": "contact"}) is None
    assert explain(plan, mass_kg=3.0, lever_m=0.0, **kw).startswith("its weight, 29.43 N")
    plan.pinch_deg = 40.0
    assert "40° off the faces' normals" in explain(plan, mass_kg=0.05, lever_m=0.02, **kw)
    held = explain(plan, mass_kg=0.3, lever_m=0.05, **{**kw, "loads_n": (7.7, 9.2)})
    assert held.startswith("the pads hold it (7.7 and 9.2 N")        # the sensor's view, then


def test_the_record_says_how_far_inside_each_limit_of_the_check_an_object_lies():
    """300 g on a 2 mm patch, μ = 0.5 and s = 3 mm, a grip of 1-20 N: it weighs 2.94 N of the
    2 μ F_max = 20 N the pads hold; in the air gravity's 147.2 N·mm over a 50 mm lever lies
    between the pads' torsion 2 F (μ r + s) = 8 N·mm at 1 N and 160 at 20 N, which match it at
    18.4 N; in contact the table's 30 mm lever against r + s / μ = 8 mm."""
    plan = GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, True)
    kw = dict(mass_kg=0.3, friction=0.5, spin_m=0.003, force_range_n=(1.0, 20.0),
              levers_m={"gravity": 0.05, "table_x": -0.03})
    air = margins(plan, scenario="air", **kw)
    assert air == {"weight_n": 2.943, "friction_hold_n": 20.0, "friction_cone_deg": 26.57,
                   "gravity_torque_nmm": 147.15, "breakaway_grip_n": 18.39,
                   "torsion_at_min_nmm": 8.0, "torsion_at_max_nmm": 160.0}
    contact = margins(plan, scenario="contact", **kw)
    assert contact == {"weight_n": 2.943, "friction_hold_n": 20.0, "friction_cone_deg": 26.57,
                       "table_lever_mm": 30.0, "table_lever_needed_mm": 8.0}
    # Where the check refuses, the same numbers show the limit crossed: at a 55 mm lever
    # gravity's 161.9 N·mm exceeds the 160 N·mm the pads resist at the grip's maximum.
    long = margins(plan, scenario="air", **{**kw, "levers_m": {"gravity": 0.055}})
    assert long["gravity_torque_nmm"] > long["torsion_at_max_nmm"]
    kw.pop("levers_m")
    assert refusal(plan, lever_m=0.055, table_lever_m=0.03, scenario="air", max_opening_m=0.11,
                   **kw).startswith("too heavy for its lever")
    # `tacframe run` says it after the outcome: the grasp, then the limits.
    report = {**plan.summary(), "object": {"mass_kg": 0.3, "size_mm": [120.0, 30.0, 40.0]}}
    grasp, limits = grasp_text({**report, "margins": air}).splitlines()
    assert grasp.startswith("grasp: 30 mm across, pinched 0° off the faces' normals (the "
                            "friction cone 26.57°)")
    assert grasp.endswith("; the object 120 × 30 × 40 mm, 300 g")
    assert limits.startswith("limits: its weight 2.943 N of the 20 N the pads hold")
    assert ("gravity's torque about the grasp 147.15 N·mm, which the pads' torsion (8-160 N·mm "
            "over the grip's range) matches at 18.39 N: gripped less, it turns") in limits
    assert grasp_text({**report, "margins": contact}).endswith(
        "the table pushes 30 mm from the grasp, beyond r + s / μ = 8 mm needed")
    assert "\n" not in grasp_text(plan.summary())         # a plan the check has not seen
    assert "about the long axis" not in grasp
    plan.roll_deg = 30.0
    assert ("its pivot axis 0° off the closing axis, closed across a direction 30° about the "
            "long axis from the narrowest; the object") in grasp_text(
                {**plan.summary(), "object": report["object"]})


def test_in_contact_the_section_puts_the_table_where_its_push_turns_the_object_the_right_way():
    """A 120 mm box resting on its -x end (K = H here): asked for a section 5 mm from that end
    point, inside r + s / μ, the planner moves along +x until the point lies beyond it on the
    hand's -x side; resting on its +x end, where a push turns it away from the target, no
    section of the box puts the point on the -x side, and the nearest antipodal one is returned
    for the check to refuse (``table_lever_m`` negative)."""
    box = _map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X)
    end = np.array([-0.06, 0.0, -0.02])
    plan = _choose(box, friction=1.0, x_request_m=-0.055, table_K=end)
    lever = table_lever_m(np.eye(3), end, plan.centre_K)
    assert plan.antipodal and lever > plan.patch_radius_m + PAD_SPIN_M / PAD_FRICTION
    assert plan.centre_K[0] - (-0.055) <= lever + MAP_PITCH_M
    assert _choose(box, friction=1.0, x_request_m=-0.055).centre_K[0] == pytest.approx(-0.055,
                                                                                     abs=MAP_PITCH_M)
    far = np.array([0.06, 0.0, -0.02])
    plan = _choose(box, friction=1.0, x_request_m=0.0, table_K=far)
    assert plan.antipodal and plan.centre_K[0] == pytest.approx(0.0, abs=MAP_PITCH_M)
    lever = table_lever_m(np.eye(3), far, plan.centre_K)
    why = refusal(plan, mass_kg=0.1, friction=1.0, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=lever, spin_m=PAD_SPIN_M, scenario="contact",
                  max_opening_m=OPENING_M)
    assert lever < 0 and why.startswith("the table pushes on the wrong side") and "away" in why
    why = refusal(plan, mass_kg=0.1, friction=1.0, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.001, spin_m=PAD_SPIN_M, scenario="contact",
                  max_opening_m=OPENING_M)
    assert why.startswith("a lever too short")


def test_a_section_taken_for_its_axis_is_one_the_check_passes():
    """In contact, ``accept`` (the feasibility check, ``feasible``) vets each holdable section:
    the nearest it passes is taken, and where it passes none, the nearest holdable one is
    returned for the check to refuse, as without it."""
    m = _ridges(lambda X: 0.0 * X)
    plan = _choose(m, friction=1.0, x_request_m=0.03, table_K=TABLE_K)
    assert plan.centre_K[0] == pytest.approx(0.03, abs=1e-9)
    passed = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, TABLE_K,
                    lambda c: c.centre_K[0] <= 0.01 + 1e-9)
    assert passed.centre_K[0] == pytest.approx(0.01, abs=1e-9)
    assert passed.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    none = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, TABLE_K, lambda c: False)
    assert none.centre_K[0] == pytest.approx(0.03, abs=1e-9)


def test_feasible_is_the_checks_verdict():
    """``feasible`` passes a section exactly when ``check`` would not refuse it."""
    from types import SimpleNamespace

    from tacframe.errors import ObjectRefused
    from tacframe.sim.feasibility import check, feasible
    plan = _choose(_ridges(lambda X: 0.0 * X), friction=1.0, x_request_m=-0.03)
    points_K = np.array([[0.06, 0.0, 0.0], [-0.06, 0.0, 0.0], [0.0, 0.0, -0.02]])
    for mass_kg, passes in ((0.05, True), (5.0, False)):           # 5 kg: too heavy
        world = SimpleNamespace(force_range_n=(0.5, 20.0), scenario="air",
                                p={"max_opening_mm": 110.0, "object": "blob.urdf"})
        ok = feasible(world, points_K, np.eye(3), np.eye(3), mass_kg, 1.0)(plan)
        assert ok is passes
        if passes:
            check(world, plan, points_K, np.eye(3), np.eye(3), mass_kg, 1.0)
        else:
            with pytest.raises(ObjectRefused, match="too heavy"):
                check(world, plan, points_K, np.eye(3), np.eye(3), mass_kg, 1.0)
        assert world.grasp_levers_m["gravity"] == pytest.approx(0.03, abs=MAP_PITCH_M)


def test_the_plan_says_how_far_inside_its_rim_each_pad_touches():
    """A flat box is touched over the whole pad, centred; a cylinder across the pads (its axis
    along K's x, radius 15 mm, centre 5 mm above the pad's centre) where it stands out most, 5 mm
    off the centre: 12 - 5 = 7 mm inside the rim."""
    flat = _choose(_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=0.5)
    assert flat.rim_m == pytest.approx(PAD_HALF_M, abs=1e-9)
    assert flat.summary()["rim_mm"] == pytest.approx(12.0)

    def bulge(sign):
        return lambda X, Z: sign * np.sqrt(np.clip(0.015 ** 2 - (Z - 0.005) ** 2, 0.0, None))
    round_ = choose(*_map(bulge(1.0), bulge(-1.0), height_m=0.06), 0.0, np.eye(3), PAD_HALF_M,
                    OPENING_M, 1.0)
    assert round_.centre_K[2] == pytest.approx(0.0, abs=1e-9)
    assert round_.rim_m == pytest.approx(PAD_HALF_M - 0.005, abs=MAP_PITCH_M / 2)


def test_r_as_the_pads_touch_is_each_pads_points_spread_about_their_centroid():
    corners = np.array([[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [-0.005, 0.005]])
    point = np.array([[0.003, 0.001]])
    assert touched_radius_m([point, point]) == 0.0
    assert touched_radius_m([corners, point]) == pytest.approx(0.005 * math.sqrt(2) / 2)
    assert touched_radius_m([corners, np.zeros((0, 2))]) == pytest.approx(0.005 * math.sqrt(2) / 2)


def test_an_object_the_closed_pads_touch_at_one_point_each_is_refused_if_it_would_spin():
    """The mug at 158 mm and 328 g, 40.2 mm of lever: 129 N·mm of gravity against 2 F_max s =
    120 N·mm on one point a pad, and 2 F_max (μ r + s) = 403 N·mm on a 10 mm square's corners."""
    class World:
        scenario, force_range_n, p = "air", (1.0, 20.0), {"object": "mug.urdf"}
        grasp_physics = {"mass_kg": 0.3276, "friction": PAD_FRICTION, "spin_m": PAD_SPIN_M}
        grasp_levers_m = {"gravity": 0.0402}
    point = np.array([[0.0, 0.0]])
    with pytest.raises(ObjectRefused) as e:
        check_touched(World(), [point, point])
    assert e.value.key == "world.object"
    assert "too heavy for its lever" in str(e.value) and "r = 0.0 mm as the pads touch" in str(e.value)
    square = np.array([[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [-0.005, 0.005]])
    check_touched(World(), [square, square])            # 403 N·mm holds it
    contact = World()
    contact.scenario = "contact"
    check_touched(contact, [point, point])              # contact: the map's r stands


def _planned(x_m, tilt_deg):
    return GraspPlan(np.array([x_m, 0.0, 0.0]), 0.03, 1.0, 0.005, 0.0, True,
                     axis_tilt_deg=tilt_deg)


def test_the_closing_directions_are_rolls_about_the_long_axis_the_narrowest_first():
    assert rolls_deg(1) == [0.0]
    assert rolls_deg(6) == [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]


@pytest.mark.parametrize("air", [True, False])
def test_the_narrowest_direction_is_kept_while_its_pivot_axis_is_straight(air):
    plans = [_planned(-0.03, MAX_AXIS_TILT_DEG), _planned(-0.03, 0.0)]
    assert prefer_roll(plans, air) == 0


def test_a_tilted_axis_takes_the_least_roll_whose_axis_is_straight():
    """Rolls of 30° and 150° are as far from the narrowest direction; the first listed wins."""
    tilted, straight = _planned(-0.03, 8.0), _planned(-0.03, 0.5)
    assert prefer_roll([tilted, _planned(-0.03, 3.0), straight, straight, None, straight],
                       air=True) == 5
    assert prefer_roll([tilted, straight, None, None, None, straight], air=True) == 1
    assert prefer_roll([tilted, _planned(-0.03, 2.0)], air=True) == 0      # none straight


def test_in_the_air_a_roll_must_keep_the_place_along_the_long_axis():
    """The place along the long axis sets gravity's lever; in contact the planner already moves
    along it, and so may a roll."""
    far = _planned(-0.03 + 2 * ROLL_SAME_PLACE_M, 0.0)
    near = _planned(-0.03 + 0.5 * ROLL_SAME_PLACE_M, 0.0)
    assert prefer_roll([_planned(-0.03, 6.0), far, near], air=True) == 2
    assert prefer_roll([_planned(-0.03, 6.0), far, None], air=True) == 0
    assert prefer_roll([_planned(-0.03, 6.0), far, None], air=False) == 1


def test_an_object_refused_across_its_narrowest_direction_is_grasped_across_another():
    assert prefer_roll([None, _planned(0.01, 4.0), _planned(-0.05, 0.2)], air=True) == 2
    assert prefer_roll([None, None, _planned(-0.05, 4.0)], air=True) == 2
    assert prefer_roll([None, None, None], air=True) == 0
