"""Which way the planner closes on an object and lays it out (tacframe.sim.rolls), on plans made
by hand: the closing directions rolled about the long axis, the air's move along it where the
target lies out of reach, the other end, and contact's start steepened where the table's lever
lands."""
import math

import numpy as np
import pytest

from tacframe.errors import ObjectRefused
from tacframe.geometry import rot_y
from tacframe.sim.grasp import MAX_AXIS_TILT_DEG, GraspPlan, choose, contact_table_K
from tacframe.sim.rolls import (ROLL_SAME_PLACE_M, STEEPEST_CONTACT_TILT_DEG, out_of_reach_deg,
                                planned_layout, prefer_roll, rolls_deg, steeper_tilts_deg)

from tests.core.facemaps import OPENING_M, PAD_HALF_M, face_map


def test_the_target_lies_out_of_reach_where_the_turn_about_a_tilted_axis_leaves_the_window():
    """θ sin α = 5° at θ = 30°: α = asin(1/6) = 9.59°; a turn within the window reaches it about
    any axis."""
    assert out_of_reach_deg(30.0, 5.0) == pytest.approx(math.degrees(math.asin(1 / 6)))
    assert out_of_reach_deg(-30.0, 5.0) == out_of_reach_deg(30.0, 5.0)
    assert out_of_reach_deg(4.0, 5.0) == 90.0


@pytest.mark.parametrize("moved_tilt, taken", [(0.5, True), (9.0, True), (9.7, False)])
def test_in_the_air_a_section_out_of_reach_is_planned_again_along_the_long_axis(moved_tilt,
                                                                                 taken):
    """The picked section tilts 12°, beyond asin(5° / 30°): planned again moving along the long
    axis on its side of the centre of mass, the section found is taken only within reach."""
    calls = []

    class World:
        R_KO, p, scenario, grasp_plan = np.eye(3), {"grasp_rolls": 1}, "air", None
        turn_deg, success_tolerance_deg = 30.0, 5.0

        def initial_layout(self, tilt_deg=None):
            return np.zeros(3), np.eye(3), np.eye(3)

    def plan_in_world(world, *layout, along_side=None):
        calls.append(along_side)
        x, tilt = (-0.05, moved_tilt) if along_side else (-0.03, 12.0)
        world.grasp_plan = GraspPlan(np.array([x, 0.0, 0.0]), 0.03, 1.0, 0.005, 0.0, True,
                                     axis_tilt_deg=tilt)
        return world.grasp_plan.centre_K, 0.03
    world = World()
    grasp_K = planned_layout(world, plan_in_world)[3]
    assert calls[:2] == [None, -1.0]
    assert grasp_K[0] == (-0.05 if taken else -0.03)
    assert world.grasp_plan.axis_tilt_deg == (moved_tilt if taken else 12.0)
    world.scenario = "contact"                   # contact moves along the long axis anyway
    calls.clear()
    planned_layout(world, plan_in_world)
    assert calls == [None]


class _OneRollWorld:
    """A simulated world as planned_layout sees it: one closing direction, the object laid out
    as its canonical frame R_KO says, the target 30° away with a 5° window."""
    p, grasp_plan = {"grasp_rolls": 1, "contact_tilt_deg": 45.0}, None
    turn_deg, success_tolerance_deg = 30.0, 5.0

    def __init__(self, scenario: str):
        self.scenario, self.R_KO = scenario, np.eye(3)

    def initial_layout(self, tilt_deg=None):
        return np.zeros(3), np.eye(3), self.R_KO.copy()


@pytest.mark.parametrize("first_tilt, other_tilt, end", [
    (0.5, 0.0, 0.0),            # straight the first way: the other end is not planned
    (4.0, 0.5, 180.0),          # the other end straight
    (4.0, 2.5, 180.0),          # less tilted by more than MAX_AXIS_TILT_DEG
    (4.0, 3.5, 0.0),            # less tilted, but by less
    (None, 6.0, 180.0),         # refused the first way only
    (4.0, None, 0.0)])          # refused the other way
def test_in_the_air_the_object_is_also_planned_end_for_end(first_tilt, other_tilt, end):
    """Where the first way's section is not straight, the air plans the object laid out end for
    end (K turned 180° about its z: its x and y reversed) and takes it where it is straight or
    less tilted by more than MAX_AXIS_TILT_DEG, or the first way was refused; the planner's state
    is then the way taken (planned again where it is not the last planned). Contact keeps the
    first way."""
    calls = []

    def plan_in_world(world, *layout, along_side=None):
        flipped = world.R_KO[0, 0] < 0.0
        calls.append(flipped)
        tilt = other_tilt if flipped else first_tilt
        world.grasp_plan = GraspPlan(np.array([-0.03, 0.0, 0.0]), 0.03, 1.0, 0.005, 0.0, True,
                                     axis_tilt_deg=tilt or 0.0)
        if tilt is None:
            raise ObjectRefused("refused", key="world.object")
        return world.grasp_plan.centre_K, 0.03
    world = _OneRollWorld("air")
    start = planned_layout(world, plan_in_world)
    assert world.grasp_plan.end_deg == end
    assert (world.R_KO[0, 0] < 0.0) == (end == 180.0)
    assert (start[2][0, 0] < 0.0) == (end == 180.0)              # R_GO laid out that way
    assert calls[-1] == (end == 180.0)                           # the state is the way taken
    if first_tilt == 0.5:
        assert calls == [False]
    world.scenario, world.R_KO = "contact", np.eye(3)
    calls.clear()
    if first_tilt is not None:
        planned_layout(world, plan_in_world)
        assert True not in calls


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


@pytest.mark.parametrize("air", [True, False])
def test_a_roll_straight_through_the_turn_comes_before_one_straight_at_the_start(air):
    turning = _planned(-0.03, 0.5)
    turning.turn_tilt_deg = 4.0
    through = _planned(-0.03, 0.8)
    through.turn_tilt_deg = 0.9
    assert prefer_roll([turning, through], air) == 1
    assert prefer_roll([turning, _planned(-0.03, 3.0)], air) == 0
    also = _planned(-0.03, 0.2)
    also.turn_tilt_deg = 2.0
    assert prefer_roll([_planned(-0.03, 6.0), also, turning], air) == 1


def test_where_no_axis_is_straight_the_air_takes_the_least_tilted_roll_at_its_place():
    """Success falls with the pivot axis's tilt; contact keeps the narrowest direction, whose
    section its planner already chose as the least tilted along the long axis."""
    tilted = _planned(-0.03, 8.0)
    less, least = _planned(-0.03, 4.0), _planned(-0.03, 2.0)
    assert prefer_roll([tilted, less, least, None], air=True) == 2
    assert prefer_roll([tilted, less, least, None], air=False) == 0
    # less tilted by no more than the tolerance a straight axis is judged by: the first
    assert prefer_roll([tilted, _planned(-0.03, 8.0 - MAX_AXIS_TILT_DEG)], air=True) == 0
    far = _planned(-0.03 + 2 * ROLL_SAME_PLACE_M, 2.0)
    assert prefer_roll([tilted, far, less], air=True) == 2
    squeezed = _planned(-0.03, 1.5)
    squeezed.antipodal = False
    assert prefer_roll([tilted, squeezed], air=True) == 0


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


def test_an_object_refused_along_every_direction_is_refused_for_the_physics_of_one_it_fits():
    """Refused along every roll: the reason given is the least roll's whose pads could hold the
    object (its fit and pinch within the cone), for the physics beyond the pinch, not the
    narrowest direction's "no antipodal pinch"."""

    class World:
        R_KO, p, scenario, grasp_plan = np.eye(3), {"grasp_rolls": 6}, "air", None

        def initial_layout(self, tilt_deg=None):
            return np.zeros(3), np.eye(3), np.eye(3)

    def plan_in_world(world, *layout):
        roll = round(math.degrees(math.atan2(world.R_KO[1, 2], world.R_KO[1, 1])))
        world.grasp_plan = GraspPlan(np.zeros(3), 0.03, 1.0, 0.002, 0.0, roll in (60.0, 120.0))
        raise ObjectRefused(f"refused at {roll:g}°", key="world.object")
    with pytest.raises(ObjectRefused, match="refused at 60°"):
        planned_layout(World(), plan_in_world)


@pytest.mark.parametrize("other, end", [
    ("holds", 180.0),           # straight, its lever kept through the turn: taken
    ("lands", 0.0),             # its lever fails as well: the first way
    ("tilted", 0.0),            # its lever holds, but its pivot axis tilts: the first way
    (None, 0.0)])               # refused the other way
def test_in_contact_the_other_end_is_planned_where_the_tables_lever_fails_in_the_turn(other,
                                                                                     end):
    """Contact plans the object laid out end for end only where the first way's section lands
    (GraspPlan.lands: straight, but the table's lever falls short as the object turns), and
    takes it only where that way's section is straight and keeps the lever."""
    calls = []

    def plan_in_world(world, *layout, along_side=None):
        flipped = world.R_KO[0, 0] < 0.0
        calls.append(flipped)
        kind = other if flipped else first
        world.grasp_plan = GraspPlan(np.array([0.03, 0.0, 0.0]), 0.03, 1.0, 0.005, 0.0, True,
                                     axis_tilt_deg=4.0 if kind == "tilted" else 0.0,
                                     lands=kind == "lands")
        if kind is None:
            raise ObjectRefused("refused", key="world.object")
        return world.grasp_plan.centre_K, 0.03
    first = "lands"
    world = _OneRollWorld("contact")
    planned_layout(world, plan_in_world)
    assert world.grasp_plan.end_deg == end and calls[1]          # the other way planned
    assert calls[-1] == (end == 180.0)                          # the state is the way taken
    assert world.grasp_plan.lands == (end == 0.0)
    assert world.grasp_plan.start_tilt_deg is None     # no steeper start keeps it either
    first, calls[:] = "holds", []
    world.R_KO = np.eye(3)
    planned_layout(world, plan_in_world)
    assert calls == [False]                                     # the first way kept its lever


def test_contact_steepens_the_start_by_steps_up_to_the_steepest():
    assert steeper_tilts_deg(45.0) == [50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0]
    assert steeper_tilts_deg(62.0) == [67.0, 72.0, 77.0]
    assert steeper_tilts_deg(STEEPEST_CONTACT_TILT_DEG) == []


class _TiltedWorld(_OneRollWorld):
    """Contact's layout: the long axis tilted 45° (or ``tilt_deg``), its -x end down."""

    def initial_layout(self, tilt_deg=None):
        tilt = self.p["contact_tilt_deg"] if tilt_deg is None else tilt_deg
        return np.zeros(3), np.eye(3), rot_y(math.radians(-tilt)) @ self.R_KO


@pytest.mark.parametrize("keel", [True, False])
def test_where_no_section_keeps_the_lever_contact_lays_the_object_out_steeper(keel):
    """A 120 x 30 x 40 mm box held only within 10 mm of its middle, a keel reaching 30 mm below
    its underside there: laid out at 45°, the keel comes down by 20° of the 30° turn, on the grasp's wrong
    side, either way round (the box is symmetric end for end); from 60° the turn ends at 30° with
    the -x end still lowest. The least steeper tilt at which a section keeps the lever is taken;
    the planner's state is its plan. Without the keel, the 45° start is kept."""
    corners = [[x, y, z] for x in (-0.06, 0.06) for y in (-0.015, 0.015) for z in (-0.02, 0.02)]
    points_O = np.array(corners + ([[0.0, 0.0, -0.05]] if keel else []))
    xs, zs, y_plus, y_minus, hit = face_map(lambda X, Z: 0.015 + 0 * X,
                                            lambda X, Z: -0.015 + 0 * X)
    hit[np.abs(xs) > 0.01] = False
    tilts = []

    def plan_in_world(world, hand_pos, R_GH, R_GO, along_side=None):
        R_GK = R_GO @ world.R_KO.T
        tilts.append(round(math.degrees(math.atan2(R_GK[2, 0], R_GK[0, 0]))))
        table_K, turn = contact_table_K(points_O @ world.R_KO.T, R_GH, R_GK, world.turn_deg)
        world.grasp_plan = choose(xs, zs, y_plus, y_minus, hit, 0.0, R_GH.T @ R_GK, PAD_HALF_M,
                                  OPENING_M, 1.0, table_K, None, world.turn_deg, None, turn)
        return world.grasp_plan.centre_K, world.grasp_plan.width_m
    world = _TiltedWorld("contact")
    start = planned_layout(world, plan_in_world)
    if keel:
        assert tilts[:2] == [45, 45]                     # the first way, then end for end
        assert tilts[2:-1] == [50, 50, 55, 55, 60] and tilts[-1] == 60
        assert world.grasp_plan.start_tilt_deg == 60.0 and world.grasp_plan.end_deg == 0.0
        assert start[2] == pytest.approx(rot_y(math.radians(-60.0)))
        assert not world.grasp_plan.lands and world.grasp_plan.straight
    else:
        assert tilts == [45] and world.grasp_plan.start_tilt_deg is None
        assert start[2] == pytest.approx(rot_y(math.radians(-45.0)))
