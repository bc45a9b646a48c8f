"""The grasp planner's feasibility check (tacframe.sim.feasibility) on face maps drawn by hand:
the limits a two-finger pivot has, said with the physics, and how far inside each an object lies."""
import math

import numpy as np
import pytest

from tacframe.cli import grasp_text
from tacframe.errors import ObjectRefused
from tacframe.sim.feasibility import check_touched, explain, margins, refusal, touched_radius_m
from tacframe.sim.facemap import MAP_PITCH_M
from tacframe.sim.grasp import GraspPlan
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M

from tests.core.facemaps import OPENING_M, choose_on, face_map, ridges


def test_in_the_air_the_torsion_bounds_gravitys_torque_from_both_sides():
    """2 F_min (μ r + s) < m g d <= 2 F_max (μ r + s), r the contacts' spread about their
    centroid: 0 for the single point where a pad's rim meets a slope."""
    plan = choose_on(face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=1.0)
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
    # 2 F (μ r + s) = 100 N·mm, of which the 10° pinch leaves sqrt(cos² - sin²) = 0.97
    assert why.startswith("gravity's torque") and "147.2 N·mm" in why and "96.9 N·mm" in why
    assert "the pinch 10° off the faces' normals leaves 97% for the object's own loads" \
        in why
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
                   "friction_left": 1.0, "gravity_torque_nmm": 147.15, "breakaway_grip_n": 18.39,
                   "torsion_at_min_nmm": 8.0, "torsion_at_max_nmm": 160.0}
    contact = margins(plan, scenario="contact", **kw)
    assert contact == {"weight_n": 2.943, "friction_hold_n": 20.0, "friction_cone_deg": 26.57,
                       "friction_left": 1.0, "table_lever_mm": 30.0, "table_lever_needed_mm": 8.0}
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
    assert grasp_text({**report, "margins": contact, "lands": True}).endswith(
        "8 mm needed, and within it once the object has turned on its underside (no straight "
        "section keeps the lever through the turn, either way round or laid out steeper)")
    assert "\n" not in grasp_text(plan.summary())         # a plan the check has not seen
    assert "about the long axis" not in grasp and "as it turns" not in grasp
    plan.turn_tilt_deg = 2.5
    assert ("its pivot axis 0° off the closing axis (at most 2.5° as it turns to the target); "
            "the object") in grasp_text({**plan.summary(), "object": report["object"]})
    plan.start_tilt_deg = 60.0
    assert ("to the target), its long axis tilted 60° at the start (steeper, for the "
            "table's lever); the object") in grasp_text({**plan.summary(),
                                                        "object": report["object"]})
    plan.turn_tilt_deg, plan.start_tilt_deg = None, None
    plan.roll_deg = 30.0
    assert ("its pivot axis 0° off the closing axis, closed across a direction 30° about the "
            "long axis from the narrowest; the object") in grasp_text(
                {**plan.summary(), "object": report["object"]})
    plan.end_deg = 180.0
    assert ("from the narrowest, the object laid out end for end; the object") in grasp_text(
        {**plan.summary(), "object": report["object"]})
    plan.end_deg = 0.0
    # A collision mesh of many points says that it slows the physics; a few hundred do not.
    dense = {**report["object"], "collision_points": 179402}
    assert "; its collision geometry holds 179402 points, which each physics step's contacts " \
           "test" in grasp_text({**plan.summary(), "object": dense})
    assert "collision geometry" not in grasp_text(
        {**plan.summary(), "object": {**dense, "collision_points": 250}})


def test_feasible_is_the_checks_verdict():
    """``feasible`` passes a section exactly when ``check`` would not refuse it."""
    from types import SimpleNamespace

    from tacframe.errors import ObjectRefused
    from tacframe.sim.feasibility import check, feasible
    plan = choose_on(ridges(lambda X: 0.0 * X), friction=1.0, x_request_m=-0.03)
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


def test_r_as_the_pads_touch_is_each_pads_points_spread_about_their_centroid():
    corners = np.array([[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [-0.005, 0.005]])
    point = np.array([[0.003, 0.001]])
    assert touched_radius_m([point, point]) == 0.0
    assert touched_radius_m([corners, point]) == pytest.approx(0.005 * math.sqrt(2) / 2)
    assert touched_radius_m([corners, np.zeros((0, 2))]) == pytest.approx(0.005 * math.sqrt(2) / 2)


def test_a_pinch_off_the_faces_normals_leaves_less_friction_for_the_objects_loads():
    """Squeezed with F, each pad pushes the object along faces φ off its normals with F sin φ,
    which its friction μ F cos φ must hold first: what is left for the weight and gravity's
    torque is F sqrt(μ² cos² φ - sin² φ), none at the cone's edge. The record counts it, and
    the check refuses from it what an antipodal pinch of the same object would pass."""
    from tacframe.sim.feasibility import friction_left
    assert friction_left(1.0, 0.0) == 1.0
    assert friction_left(1.0, 45.0) == pytest.approx(0.0, abs=1e-6)
    assert friction_left(1.0, 30.0) == pytest.approx(math.sqrt(0.5))
    assert friction_left(0.5, 30.0) == 0.0                      # outside the 26.6° cone
    flat, steep = (GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, True, pinch_deg=p)
                   for p in (0.0, 26.0))
    kw = dict(mass_kg=0.1, friction=0.5, spin_m=0.003, force_range_n=(1.0, 20.0))
    phi = math.radians(26.0)
    k = math.sqrt(0.25 * math.cos(phi) ** 2 - math.sin(phi) ** 2) / 0.5
    m = margins(steep, scenario="air", levers_m={"gravity": 0.04}, **kw)
    assert m["friction_left"] == pytest.approx(k, abs=1e-3)
    assert m["friction_hold_n"] == pytest.approx(20.0 * k, abs=1e-3)
    assert m["torsion_at_max_nmm"] == pytest.approx(160.0 * k, abs=0.01)
    from tacframe.cli import grasp_text
    limits = grasp_text({**steep.summary(), "margins": m}).splitlines()[1]
    assert f"pads hold at the grip's maximum (the pinch leaves {k:.0%} of their friction" in limits
    outside = GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, False, pinch_deg=30.0)
    m = margins(outside, scenario="air", levers_m={"gravity": 0.04}, **kw)
    assert m["breakaway_grip_n"] is None                        # no grip holds it
    assert grasp_text({**outside.summary(), "margins": m}).endswith("cannot match at any grip")
    args = dict(lever_m=0.04, table_lever_m=0.03, scenario="air", max_opening_m=0.11, **kw)
    assert refusal(flat, **args) is None                        # 39 N·mm of 160 at 20 N
    why = refusal(steep, **args)
    assert why.startswith("too heavy for its lever") and (
        f"2 F_max (μ r + s), of which the pinch 26° off the faces' normals leaves {k:.0%} for the "
        f"object's own loads: {160.0 * k:.1f} N·mm") in why, why


def test_an_object_the_closed_pads_touch_at_one_point_each_is_refused_if_it_would_spin():
    """The mug at 158 mm and 328 g, 40.2 mm of lever: 129 N·mm of gravity against 2 F_max s =
    120 N·mm on one point a pad, and 2 F_max (μ r + s) = 403 N·mm on a 10 mm square's corners."""
    class World:
        scenario, force_range_n, p = "air", (1.0, 20.0), {"object": "mug.urdf"}
        grasp_physics = {"mass_kg": 0.3276, "friction": PAD_FRICTION, "spin_m": PAD_SPIN_M}
        grasp_levers_m = {"gravity": 0.0402}
        grasp_plan = GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, True)    # antipodal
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
