"""The engine-free grasp planner (tacframe.sim.grasp) on face maps drawn by hand: where it
pinches and where it moves the section (its feasibility check: test_feasibility.py; the
closing direction and the layout: test_rolls.py)."""
import math

import numpy as np
import pytest

from tacframe.sim.base import turn_about_closing_deg
from tacframe.sim.feasibility import refusal
from tacframe.sim.facemap import (BEARING_DEPTH_M, MAP_PITCH_M, face_normals_K,
                                   pinch_angle_deg, turn_tilt_deg)
from tacframe.geometry import rot_y
from tacframe.sim.grasp import (MAX_AXIS_TILT_DEG, SECTION_SHIFT_M, choose, lever_holds,
                                rests_on_table, table_lever_m, table_point_K, table_turn_K)
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M

from tests.core.facemaps import OPENING_M, PAD_HALF_M, TABLE_K, choose_on, face_map, ridges


def test_face_normals_follow_the_slope():
    """y = 0.01 + x tan 30° seen from +y faces 30° from +y, tilted toward -x."""
    xs, zs, y_plus, y_minus, _ = face_map(lambda X, Z: 0.01 + X * math.tan(math.radians(30)),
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
    plan = choose_on(face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=0.5,
                   x_request_m=-0.03)
    assert plan.fits and plan.antipodal and plan.pinch_deg == pytest.approx(0.0, abs=1e-6)
    assert plan.centre_K[0] == pytest.approx(-0.03, abs=MAP_PITCH_M)
    assert plan.width_m == pytest.approx(0.03)


def test_a_pad_rim_on_a_steep_face_moves_the_grasp_to_where_the_faces_are_parallel():
    """A wedge whose +y face rises 30° for x < 0 and is flat for x > 0: at x = 0 the pad's rim
    meets the 30° slope (outside atan 0.5 = 26.6°); the nearest section where the pad's outermost
    point is on the flat lies about a pad's half-width along +x (within a cell of the map: the
    slope at the kink is the mean of its two sides)."""
    m = face_map(lambda X, Z: 0.01 + np.maximum(-X, 0.0) * math.tan(math.radians(30)),
                 lambda X, Z: -0.01 + 0 * X)
    plan = choose_on(m, friction=0.5)
    assert plan.antipodal and plan.pinch_deg <= math.degrees(math.atan(0.5))
    assert plan.centre_K[0] >= PAD_HALF_M - MAP_PITCH_M - 1e-9
    # With μ = 1 the cone's half-angle is 45°: the requested section holds. There the +y pad
    # bears on the slope's top, at its rim, about 10 mm along x from where the -y pad bears on
    # the flat, and the pivot axis tilts 20°: in the air the section stands (it sets gravity's
    # lever), in contact the grasp moves toward the flat, until the slope under the pad rises
    # less than BEARING_DEPTH_M above it and the flat bears too (within a cell of the map).
    plan = choose_on(m, friction=1.0)
    assert plan.antipodal and plan.centre_K[0] == pytest.approx(0.0, abs=1e-9)
    assert plan.axis_tilt_deg > 10.0
    plan = choose_on(m, friction=1.0, table_K=TABLE_K)
    assert plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    rise_m = (PAD_HALF_M - MAP_PITCH_M - plan.centre_K[0]) * math.tan(math.radians(30))
    assert plan.centre_K[0] > 0.0 and rise_m <= BEARING_DEPTH_M


def test_in_contact_the_object_rests_on_the_table_as_it_is_let_go():
    """The table point lies far along -x: a section on the +x side of the centre of mass leaves
    gravity's torque about the grasp to the table, one between them (asked for at -30 mm) lets
    gravity lift the object off it, the same way as the table's push turns it. In contact the
    planner takes the nearest section that rests (the centre of mass itself, where gravity has no
    lever); the air keeps the place asked for. Where only sections off the table pass the check,
    the nearest of them is taken."""
    assert rests_on_table(np.eye(3), TABLE_K, np.array([0.03, 0.0, 0.0]))
    assert rests_on_table(np.eye(3), TABLE_K, np.zeros(3))
    assert not rests_on_table(np.eye(3), TABLE_K, np.array([-0.03, 0.0, 0.0]))
    box = face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X)
    plan = choose_on(box, friction=0.5, x_request_m=-0.03, table_K=TABLE_K)
    assert plan.centre_K[0] == pytest.approx(0.0, abs=1e-9)
    assert choose_on(box, friction=0.5, x_request_m=-0.03).centre_K[0] == pytest.approx(-0.03)
    off = choose(*box, -0.03, np.eye(3), PAD_HALF_M, OPENING_M, 0.5, TABLE_K,
                 lambda c: c.centre_K[0] < -0.01)
    assert off.centre_K[0] == pytest.approx(-0.03) and off.fits and off.antipodal


def test_the_grasp_moves_to_where_the_pivot_axis_lies_along_the_closing_axis():
    """The -y ridge runs diagonally (z = 0.3 x): asked for x = 30 mm, the pads would bear 9 mm
    apart in z across a 20 mm section, and the object would turn about a line tilted 15° or more
    off the closing axis. In contact the planner moves along the long axis to where the ridges
    cross; in the air it keeps the section asked for, which sets gravity's lever."""
    m = ridges(lambda X: 0.3 * X)
    plan = choose_on(m, friction=1.0, x_request_m=0.03, table_K=TABLE_K)
    assert plan.fits and plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    assert abs(plan.centre_K[0]) < 0.005 and plan.moved_m > 0.025
    air = choose_on(m, friction=1.0, x_request_m=0.03)
    assert air.centre_K[0] == pytest.approx(0.03, abs=1e-9) and air.axis_tilt_deg > 10.0
    # Where the ridges lie opposite along the whole object, the grasp stays where asked.
    straight = choose_on(ridges(lambda X: 0.0 * X), friction=1.0, x_request_m=0.03,
                       table_K=TABLE_K)
    assert straight.centre_K[0] == pytest.approx(0.03, abs=1e-9)
    assert straight.axis_tilt_deg == pytest.approx(0.0, abs=1e-6)


def test_the_air_moves_along_the_long_axis_only_when_asked_and_on_the_side_asked_for():
    """The ridges cross at x = 10 mm: asked for x = 40 mm the air keeps its place, tilted; asked to
    move along +x it takes the crossing, as contact does; along -x, where every section tilts,
    the least tilted on that side."""
    m = ridges(lambda X: 0.3 * (X - 0.01))
    keep = choose_on(m, friction=1.0, x_request_m=0.04)
    assert keep.centre_K[0] == pytest.approx(0.04, abs=1e-9) and keep.axis_tilt_deg > 10.0

    def along(side):
        return choose(*m, 0.04, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, along_side=side)
    plus = along(1.0)
    assert abs(plus.centre_K[0] - 0.01) <= 0.005          # the nearest straight one to 40 mm
    assert plus.axis_tilt_deg <= MAX_AXIS_TILT_DEG and plus.moved_m > 0.025
    minus = along(-1.0)
    assert minus.centre_K[0] < 0.0 and minus.axis_tilt_deg > MAX_AXIS_TILT_DEG
    assert minus.axis_tilt_deg < keep.axis_tilt_deg


def test_the_grasp_moves_across_the_long_axis_off_a_boss():
    """Both faces carry a ridge along z = 0, but the -y face also a boss 3 mm prouder at
    z = 15 mm, all along the object. Centred on the material, the -y pad bears on the boss near
    its rim and the object would turn about a line tilted some 20° off the closing axis; moving
    along the long axis cannot help. In contact and in the air alike the planner moves the
    centre across the long axis (within SECTION_SHIFT_M) until the pad clears the boss, and keeps
    the place asked for along it."""
    def minus(X, Z):
        return np.minimum(-0.01 + 20.0 * Z ** 2, -0.013 + 20.0 * (Z - 0.015) ** 2)
    m = face_map(lambda X, Z: 0.01 - 20.0 * Z ** 2, minus)
    for table_K in (TABLE_K, None):
        plan = choose_on(m, friction=1.0, x_request_m=0.03, table_K=table_K)
        assert plan.fits and plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
        assert plan.centre_K[0] == pytest.approx(0.03, abs=1e-9)
        assert -SECTION_SHIFT_M - 1e-9 <= plan.centre_K[2] < -0.001
    middle = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, None,
                    lambda c: abs(c.centre_K[2]) < 1e-9)        # only the middle passes
    assert middle.centre_K[2] == pytest.approx(0.0, abs=1e-9) and middle.axis_tilt_deg > 10.0


def _boss_beside_the_pad(z_boss_m):
    """Ridges along z = 0 on both faces, and on the -y face a boss 3 mm prouder than its ridge
    at x = 45 mm, z = ``z_boss_m``: beside the pad's square on a section at x = 30 mm, which
    covers x = 18-42 mm, 15 mm from its centre."""
    def minus(X, Z):
        return np.minimum(-0.01 + 20.0 * Z ** 2,
                          -0.013 + 500.0 * ((X - 0.045) ** 2 + (Z - z_boss_m) ** 2))
    return face_map(lambda X, Z: 0.01 - 20.0 * Z ** 2, minus)


def test_the_pivot_axis_is_planned_through_the_turn_to_the_target():
    """At the start the pads bear on the ridges, opposite each other: the axis is straight. As
    the object turns 30° about the closing axis (the hand's y), its faces turn under the pads,
    and the pad's square sweeps over the boss on the side the turn brings in (z = -3 mm for a
    positive turn, +3 mm for a negative one): the -y pad then bears on the boss, 11-15 mm from
    the +y pad's ridge across a 20 mm section."""
    below = _boss_beside_the_pad(-0.003)
    assert turn_tilt_deg(*below, 0.03, 0.0, np.eye(3), PAD_HALF_M, 0.0) == pytest.approx(0.0)
    assert turn_tilt_deg(*below, 0.03, 0.0, np.eye(3), PAD_HALF_M, -30.0) == pytest.approx(0.0)
    assert turn_tilt_deg(*below, 0.03, 0.0, np.eye(3), PAD_HALF_M, 30.0) > 25.0
    above = _boss_beside_the_pad(0.003)
    assert turn_tilt_deg(*above, 0.03, 0.0, np.eye(3), PAD_HALF_M, 30.0) == pytest.approx(0.0)
    assert turn_tilt_deg(*above, 0.03, 0.0, np.eye(3), PAD_HALF_M, -30.0) > 25.0


@pytest.mark.parametrize("table_K", [TABLE_K, None], ids=["contact", "air"])
def test_a_section_straight_at_the_start_moves_where_the_turn_keeps_it_straight(table_K):
    """The section asked for keeps its place without a turn; planned for a turn of 30° it moves
    across the long axis (within SECTION_SHIFT_M, at the same place along it), to where the turn
    does not bring the boss under the pad."""
    m = _boss_beside_the_pad(-0.003)
    still = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, table_K, None, 0.0)
    assert still.centre_K[2] == pytest.approx(0.0, abs=1e-9)
    assert still.turn_tilt_deg == pytest.approx(0.0) and still.straight
    turning = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, table_K, None, 30.0)
    assert turning.centre_K[0] == pytest.approx(0.03, abs=1e-9)
    assert 0.0 < abs(turning.centre_K[2]) <= SECTION_SHIFT_M + 1e-9
    assert turning.axis_tilt_deg <= MAX_AXIS_TILT_DEG and turning.straight
    assert turning.turn_tilt_deg <= MAX_AXIS_TILT_DEG


def test_where_no_section_stays_straight_the_one_tilting_least_through_the_turn_is_taken():
    """Only the middle passes (``accept``): it is straight at the start and tilts through the
    turn, and is still taken, before any section tilted at the start."""
    m = _boss_beside_the_pad(-0.003)
    plan = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, None,
                  lambda c: abs(c.centre_K[2]) < 1e-9, 30.0)
    assert plan.centre_K[2] == pytest.approx(0.0, abs=1e-9)
    assert plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG < plan.turn_tilt_deg and not plan.straight


def test_with_no_section_on_the_axis_the_least_tilted_is_attempted():
    """The ridges 8 mm apart in z all along: every section tilts the axis, by about the same;
    the planner returns a holdable section, and the check passes it (nothing is refused for
    a tilt)."""
    plan = choose_on(ridges(lambda X: 0.008 + 0.0 * X), friction=1.0, x_request_m=0.03,
                   table_K=TABLE_K)
    assert plan.fits and plan.antipodal and plan.axis_tilt_deg > MAX_AXIS_TILT_DEG
    assert refusal(plan, mass_kg=0.1, friction=1.0, force_range_n=(0.5, 20.0), lever_m=0.03,
                   table_lever_m=0.2, spin_m=0.0015, scenario="contact",
                   max_opening_m=OPENING_M) is None


def test_faces_steeper_than_the_friction_cone_everywhere_are_refused_with_the_physics():
    m = face_map(lambda X, Z: 0.02 + X * math.tan(math.radians(35)), lambda X, Z: -0.01 + 0 * X,
             length_m=0.06)
    plan = choose_on(m, friction=0.5)
    assert plan.fits and not plan.antipodal and plan.pinch_deg > 30.0
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("no antipodal pinch") and "atan 0.50 = 27°" in why and "squeeze" in why


def test_too_wide_comes_before_the_pinch():
    plan = choose_on(face_map(lambda X, Z: 0.06 + 0 * X, lambda X, Z: -0.06 + 0 * X), friction=0.5)
    assert not plan.fits
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("too wide")


def test_a_sheet_is_pinched_where_it_is_thick_enough_or_refused_as_too_thin():
    """A 1 mm sheet: the pads' drives stop 0.5 mm short of the centre each, so the grip would
    press on nothing. Where a 3 mm rib runs across it, the nearest section whose pads reach the
    rib is taken."""
    sheet = face_map(lambda X, Z: 0.0005 + 0 * X, lambda X, Z: -0.0005 + 0 * X)
    plan = choose_on(sheet, friction=0.5)
    assert not plan.fits and plan.too_thin and plan.width_m == pytest.approx(0.001)
    why = refusal(plan, mass_kg=0.1, friction=0.5, force_range_n=(0.5, 20.0), lever_m=0.03,
                  table_lever_m=0.03, spin_m=0.0015, scenario="air", max_opening_m=OPENING_M)
    assert why.startswith("too thin") and "1.0 mm" in why and "press on nothing" in why
    rib = face_map(lambda X, Z: np.where(X > 0.03, 0.0015, 0.0005),
               lambda X, Z: np.where(X > 0.03, -0.0015, -0.0005))
    plan = choose_on(rib, friction=0.5)
    assert plan.fits and not plan.too_thin and plan.width_m == pytest.approx(0.003)
    assert 0.03 - PAD_HALF_M < plan.centre_K[0] <= 0.03 - PAD_HALF_M + MAP_PITCH_M + 1e-9


def test_in_contact_the_section_puts_the_table_where_its_push_turns_the_object_the_right_way():
    """A 120 mm box resting on its -x end (K = H here): asked for a section 5 mm from that end
    point, inside r + s / μ, the planner moves along +x until the point lies beyond it on the
    hand's -x side; resting on its +x end, where a push turns it away from the target, no
    section of the box puts the point on the -x side, and the nearest antipodal one is returned
    for the check to refuse (``table_lever_m`` negative)."""
    box = face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X)
    end = np.array([-0.06, 0.0, -0.02])
    plan = choose_on(box, friction=1.0, x_request_m=-0.055, table_K=end)
    lever = table_lever_m(np.eye(3), end, plan.centre_K)
    assert plan.antipodal and lever > plan.patch_radius_m + PAD_SPIN_M / PAD_FRICTION
    assert plan.centre_K[0] - (-0.055) <= lever + MAP_PITCH_M
    assert choose_on(box, friction=1.0, x_request_m=-0.055).centre_K[0] == pytest.approx(-0.055,
                                                                                     abs=MAP_PITCH_M)
    far = np.array([0.06, 0.0, -0.02])
    plan = choose_on(box, friction=1.0, x_request_m=0.0, table_K=far)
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



def _keeled_box():
    """A 120 x 30 x 40 mm box's corners and a keel 30 mm below its middle, laid out as contact
    lays an object out: the long axis tilted 45°, its -x end on the table."""
    corners = [[x, y, z] for x in (-0.06, 0.06) for y in (-0.015, 0.015) for z in (-0.02, 0.02)]
    return np.array(corners + [[0.0, 0.0, -0.05]]), rot_y(math.radians(-45.0))


def test_as_the_object_turns_the_table_pushes_where_its_underside_comes_down():
    """Turned 30° toward the target, the keeled box flattens from 45° to 15°: its -x end rests on
    the table until the keel comes down, by 20° of the turn, 21 mm past a grasp at the middle
    on the hand's +x side (the wrong side); the bare box keeps its end down, and that end's lever
    grows as it flattens."""
    points, R_HK = _keeled_box()
    turn = table_turn_K(points, np.eye(3), R_HK, 30.0)
    assert len(turn) == 12                                      # every 2.5° after the start
    middle = np.zeros(3)
    levers = [table_lever_m(R, low, middle) for R, low in turn]
    assert table_lever_m(R_HK, table_point_K(points, R_HK), middle) == pytest.approx(0.0283,
                                                                                     abs=1e-4)
    assert min(levers[:7]) > 0.03 and levers[7] == pytest.approx(-0.0211, abs=1e-4)
    assert max(levers[7:]) < -0.01
    assert turn[-1][1] == pytest.approx([0.0, 0.0, -0.05])      # the keel
    assert not lever_holds(turn, middle, 0.006)
    assert lever_holds(turn, np.array([0.03, 0.0, 0.0]), 0.006)  # 30 mm along +x: 6.1 mm past
    bare = table_turn_K(points[:-1], np.eye(3), R_HK, 30.0)
    assert lever_holds(bare, middle, 0.006)
    assert [table_lever_m(R, low, middle) for R, low in bare] == sorted(
        table_lever_m(R, low, middle) for R, low in bare)


def test_in_contact_the_section_keeps_the_tables_lever_through_the_turn():
    """On the keeled box (a box's face map, straight everywhere), asked for the middle, contact
    moves along +x to the nearest section whose lever stays beyond r + s / μ as the keel comes
    down; where no section keeps it, the nearest straight one is taken all the same, marked
    ``lands``. Without the turn's table points the middle is taken, as before."""
    points, R_HK = _keeled_box()
    box = face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X)
    start = table_point_K(points, R_HK)
    turn = table_turn_K(points, np.eye(3), R_HK, 30.0)

    def planned(table_turn):
        return choose(*box, 0.0, R_HK, PAD_HALF_M, OPENING_M, 1.0, start, None, 30.0, None,
                      table_turn)
    plan = planned(turn)
    needed = plan.patch_radius_m + PAD_SPIN_M / PAD_FRICTION
    assert lever_holds(turn, plan.centre_K, needed) and not plan.lands and plan.straight
    assert 0.02 < plan.centre_K[0] < 0.04
    assert not lever_holds(turn, plan.centre_K - [2 * MAP_PITCH_M, 0.0, 0.0], needed)
    assert planned(None).centre_K[0] == pytest.approx(0.0, abs=MAP_PITCH_M)
    wrong_side = [(R, np.array([0.3, 0.0, 0.0])) for R, _ in turn]
    landing = planned(wrong_side)
    assert landing.lands and landing.straight
    assert landing.centre_K[0] == pytest.approx(0.0, abs=MAP_PITCH_M)

def test_a_section_taken_for_its_axis_is_one_the_check_passes():
    """In contact, ``accept`` (the feasibility check, ``feasible``) vets each holdable section:
    the nearest it passes is taken, and where it passes none, the nearest holdable one is
    returned for the check to refuse, as without it."""
    m = ridges(lambda X: 0.0 * X)
    plan = choose_on(m, friction=1.0, x_request_m=0.03, table_K=TABLE_K)
    assert plan.centre_K[0] == pytest.approx(0.03, abs=1e-9)
    passed = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, TABLE_K,
                    lambda c: c.centre_K[0] <= 0.01 + 1e-9)
    assert passed.centre_K[0] == pytest.approx(0.01, abs=1e-9)
    assert passed.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    none = choose(*m, 0.03, np.eye(3), PAD_HALF_M, OPENING_M, 1.0, TABLE_K, lambda c: False)
    assert none.centre_K[0] == pytest.approx(0.03, abs=1e-9)


def test_the_plan_says_how_far_inside_its_rim_each_pad_touches():
    """A flat box is touched over the whole pad, centred; a cylinder across the pads (its axis
    along K's x, radius 15 mm, centre 5 mm above the pad's centre) where it stands out most, 5 mm
    off the centre: 12 - 5 = 7 mm inside the rim."""
    flat = choose_on(face_map(lambda X, Z: 0.015 + 0 * X, lambda X, Z: -0.015 + 0 * X), friction=0.5)
    assert flat.rim_m == pytest.approx(PAD_HALF_M, abs=1e-9)
    assert flat.summary()["rim_mm"] == pytest.approx(12.0)

    def bulge(sign):
        return lambda X, Z: sign * np.sqrt(np.clip(0.015 ** 2 - (Z - 0.005) ** 2, 0.0, None))
    round_ = choose(*face_map(bulge(1.0), bulge(-1.0), height_m=0.06), 0.0, np.eye(3), PAD_HALF_M,
                    OPENING_M, 1.0)
    assert round_.centre_K[2] == pytest.approx(0.0, abs=1e-9)
    assert round_.rim_m == pytest.approx(PAD_HALF_M - 0.005, abs=MAP_PITCH_M / 2)


def test_the_turn_planned_for_is_the_first_phases_about_the_closing_axis():
    assert turn_about_closing_deg({"target_deg": 30.0}) == 30.0
    assert turn_about_closing_deg({"target_deg": 30.0, "pivot_axis_hand": [0, -1, 0]}) == -30.0
    assert turn_about_closing_deg({"target_deg": -20, "pivot_axis_hand": [0, 2, 0]}) == -20.0
    # a pivot axis that is not the closing axis, or no target: nothing to plan the turn for
    assert turn_about_closing_deg({"target_deg": 30.0, "pivot_axis_hand": [1, 0, 0]}) == 0.0
    assert turn_about_closing_deg({}) == 0.0
