"""Which way to close on an object: the closing directions rolled about its long axis, the one
taken of the sections :func:`tacframe.sim.grasp.choose` planned along each, which end of the
object is grasped, and the object's start laid out so, in contact steeper where the table's
lever needs it (docs/simulation.md, "The grasp")."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.errors import ObjectRefused
from tacframe.geometry import rot_x, rot_z
from tacframe.sim.grasp import MAX_AXIS_TILT_DEG, GraspPlan

# The closing direction. K's y, the narrowest direction across the long axis, is one way to
# close on the object; rolled about the long axis, the pads meet other faces, whose pivot axis
# may lie straight where K's does not, at the same place along the long axis and so with the same
# lever for gravity (:func:`prefer_roll`; docs/results.md, "The closing direction rolled about
# the long axis"). In the air, a roll's section counts as at the same place within this.
ROLL_SAME_PLACE_M = 0.005

# The start steepened, in contact. Where no section keeps the table's lever through the turn
# (GraspPlan.lands), the object is laid out with its long axis tilted steeper, by this step at
# a time up to the steepest: its far end then stays the lowest point for longer as the turn
# flattens it (docs/results.md, "The start steepened where the lever lands").
STEEPER_STEP_DEG = 5.0
STEEPEST_CONTACT_TILT_DEG = 80.0


def rolls_deg(count: int) -> list[float]:
    """The closing directions to plan along, as rolls about K's long axis (x), from its y:
    ``count`` of them 180° / ``count`` apart, K's own y first (a roll of 180° closes along the
    same line)."""
    return [180.0 * i / count for i in range(count)]


def _least_rolled(count: int) -> list[int]:
    """The indices of :func:`rolls_deg`'s ``count`` rolls, the least rolled first either way
    about the long axis (30° before 150°, then 60° and 120°, ...)."""
    return sorted(range(count), key=lambda i: (min(i, count - i), i))


def _straight(plan: GraspPlan | None) -> bool:
    """A plan whose pivot axis lies within MAX_AXIS_TILT_DEG of the closing axis, at the start
    and through the turn (GraspPlan.straight)."""
    return plan is not None and plan.straight


def _straight_at_start(plan: GraspPlan | None) -> bool:
    """A plan whose pivot axis lies within MAX_AXIS_TILT_DEG of the closing axis at the start."""
    return plan is not None and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG


def prefer_roll(plans: list, air: bool) -> int:
    """Which closing direction to grasp along: the index into ``plans`` (a GraspPlan per roll of
    :func:`rolls_deg`, or None where the object was refused along it). K's y (the first) if its
    pivot axis lies within MAX_AXIS_TILT_DEG of the closing axis; otherwise the least roll whose
    axis does, in the air only at the first's place along the long axis (within
    ROLL_SAME_PLACE_M), which sets gravity's lever: first through the turn to the target, then at
    the start (GraspPlan.straight); where the first was refused, the least roll that was not.
    Where none is straight: in contact the first; in the air the least tilted of the holdable
    sections at the first's place where it is less tilted than the first by more than
    MAX_AXIS_TILT_DEG, else the first (docs/results.md, "The closing direction rolled about the
    long axis")."""
    first, n = plans[0], len(plans)
    by_roll = _least_rolled(n)[1:]

    def same_place(i: int) -> bool:
        return (not air or first is None
                or abs(float(plans[i].centre_K[0] - first.centre_K[0])) <= ROLL_SAME_PLACE_M)

    for straight in (_straight, _straight_at_start):
        if straight(first):
            return 0
        for i in by_roll:
            if straight(plans[i]) and same_place(i):
                return i
    if first is None:
        return next((i for i in by_roll if plans[i] is not None), 0)
    if not air:
        return 0
    held = [i for i in by_roll
            if plans[i] is not None and plans[i].fits and plans[i].antipodal and same_place(i)]
    least = min(held, key=lambda i: plans[i].axis_tilt_deg, default=0)
    # less tilted by more than the tolerance a straight axis is judged by, or the first
    return least if plans[least].axis_tilt_deg < first.axis_tilt_deg - MAX_AXIS_TILT_DEG else 0


def out_of_reach_deg(turn_deg: float, tolerance_deg: float) -> float:
    """The pivot axis's tilt off the closing axis from which the target lies out of reach: an
    object turned θ about a line tilted by α ends about θ sin α off the target about the other
    axes (docs/results.md, "What a pivot's axis leaves"), outside a window of ``tolerance_deg``
    once α ≥ asin(tolerance / |θ|); 90 where the turn is within the window."""
    if abs(turn_deg) <= tolerance_deg:
        return 90.0
    return math.degrees(math.asin(tolerance_deg / abs(turn_deg)))


def tilt_deg(plan: GraspPlan) -> float:
    """A plan's pivot axis off the closing axis, at the start or, where it was measured, through
    the turn, whichever is more."""
    return max(plan.axis_tilt_deg, plan.turn_tilt_deg or 0.0)


@dataclass
class Layout:
    """One way to lay the object out and grasp it: the rolled canonical frame (world.R_KO), the
    start (hand position, R_GH, R_GO), how the section was planned (``along_side``, as
    :func:`tacframe.sim.grasp.choose` takes it), and the plan, or the refusal."""
    R_KO: np.ndarray
    layout: tuple
    along_side: float | None
    roll_deg: float
    end_deg: float
    plan: GraspPlan | None
    refusal: ObjectRefused | None
    start_tilt_deg: float | None = None    # the long axis's tilt where not the scenario's


def steeper_tilts_deg(from_deg: float) -> list[float]:
    """The steeper starts contact tries where the table's lever lands: from ``from_deg`` on,
    every STEEPER_STEP_DEG up to STEEPEST_CONTACT_TILT_DEG."""
    count = int(math.floor((STEEPEST_CONTACT_TILT_DEG - from_deg) / STEEPER_STEP_DEG + 1e-9))
    return [from_deg + STEEPER_STEP_DEG * k for k in range(1, count + 1)]


def _lay_out(world, plan_in_world, R_KO: np.ndarray, end_deg: float,
             start_tilt_deg: float | None = None) -> tuple[Layout, bool]:
    """The closing direction and section picked with the object laid out as ``R_KO`` (its long
    axis tilted ``start_tilt_deg``, where not the scenario's, world.initial_layout): planned
    along each roll of ``world.grasp_rolls`` (:func:`rolls_deg`) until K's own is straight, the
    one :func:`prefer_roll` picks, and in the air, where its section tilts so far that the target
    lies out of reach (:func:`out_of_reach_deg`), the section found moving along the long axis on
    the same side of the centre of mass if its tilt is within reach. Also whether the planner's
    state (``world.grasp_plan``, the levers a refusal reports) is the pick's."""
    rolls = rolls_deg(world.p["grasp_rolls"])
    plans, refusals, layouts, refused_plans = [], [], [], []
    for roll in rolls:
        world.R_KO = rot_x(math.radians(roll)).T @ R_KO
        hand_pos, R_GH, R_HO = world.initial_layout(start_tilt_deg)
        layouts.append((hand_pos, R_GH, R_GH @ R_HO))
        try:
            plan_in_world(world, *layouts[-1])
        except ObjectRefused as why:
            plans.append(None)
            refusals.append(why)
            refused_plans.append(world.grasp_plan)
        else:
            plans.append(world.grasp_plan)
            refusals.append(None)
            refused_plans.append(None)
        if _straight(plans[0]):
            break
    pick = prefer_roll(plans, world.scenario == "air")
    if all(p is None for p in plans):
        # Refused along every direction: say why along the least roll whose pads could hold
        # the object, if any, where the reason is its physics beyond the pinch.
        pick = next((i for i in _least_rolled(len(rolls))
                     if refused_plans[i].fits and refused_plans[i].antipodal), 0)
    R_KO_pick = rot_x(math.radians(rolls[pick])).T @ R_KO
    world.R_KO = R_KO_pick
    picked = plans[pick]
    chosen = Layout(R_KO_pick, layouts[pick], None, rolls[pick], end_deg, picked,
                    refusals[pick], start_tilt_deg)
    if (world.scenario == "air" and picked is not None and picked.fits and picked.antipodal
            and tilt_deg(picked) >= (reach := out_of_reach_deg(world.turn_deg,
                                                               world.success_tolerance_deg))):
        side = 1.0 if picked.centre_K[0] >= 0.0 else -1.0
        try:
            plan_in_world(world, *layouts[pick], along_side=side)
        except ObjectRefused:
            return chosen, False
        if tilt_deg(world.grasp_plan) < reach:
            chosen.along_side, chosen.plan = side, world.grasp_plan
            return chosen, True
        return chosen, False
    return chosen, pick == len(plans) - 1


def _keeps_lever(plan: GraspPlan | None) -> bool:
    """In contact, a section straight through the turn whose table's lever holds through it."""
    return plan is not None and plan.straight and not plan.lands


def plans_other_end(scenario: str, first: GraspPlan | None) -> bool:
    """Whether the object is also planned laid out end for end (:func:`planned_layout`), from
    the first way's plan (None where it was refused): in the air where that is not straight
    (GraspPlan.straight); in contact where its section lands (GraspPlan.lands: straight, but
    the table's lever falls short as the object turns)."""
    if scenario == "contact":
        return first is not None and first.lands
    return not (first is not None and first.straight)


def prefer_other_end(first: Layout, other: Layout, scenario: str) -> bool:
    """Whether the object is grasped laid out end for end (:func:`planned_layout`). In contact:
    where the other way's section is straight and keeps the table's lever through the turn. In
    the air: where the first way is refused and the other is not; else where the other's section
    is straight, or its pivot axis tilts less by more than MAX_AXIS_TILT_DEG."""
    if other.plan is None:
        return False
    if scenario == "contact":
        return _keeps_lever(other.plan)
    if first.plan is None:
        return True
    return other.plan.straight or tilt_deg(other.plan) < tilt_deg(first.plan) - MAX_AXIS_TILT_DEG


def _steeper_layout(world, plan_in_world, R_KO: np.ndarray) -> Layout | None:
    """In contact, the object laid out at the least of :func:`steeper_tilts_deg` at which a
    section keeps the table's lever through the turn, either way round (the first way first),
    or None where none does."""
    for tilt in steeper_tilts_deg(world.p["contact_tilt_deg"]):
        for end_deg, R in ((0.0, R_KO), (180.0, rot_z(math.pi) @ R_KO)):
            layout, _ = _lay_out(world, plan_in_world, R, end_deg, tilt)
            if _keeps_lever(layout.plan):
                return layout
    return None


def planned_layout(world, plan_in_world) -> tuple:
    """A file object's start in a simulated ``world`` (tacframe.sim.base.SimWorld): (hand
    position, R_GH, R_GO, grasp centre in K, the section's width), planned by the engine's
    ``plan_in_world`` (which refuses what a pivot cannot turn and leaves its plan in
    ``world.grasp_plan``) along each closing direction of ``world.grasp_rolls``
    (:func:`rolls_deg`) until K's own is straight, and laid out along the one
    :func:`prefer_roll` picks: ``world.R_KO`` rolls with it. In the air, where the section
    picked tilts so far that the target lies out of reach (:func:`out_of_reach_deg`), the pick
    is planned again moving along the long axis on the same side of the centre of mass, and
    the section found is taken if its tilt is within reach (docs/results.md, "The air's section
    moved where the target is out of reach"). In the air, where the section taken is not
    straight, the object is also planned laid out end for end (K turned 180° about its z, so
    that the grasp lies at the same distance from the centre of mass on the other side of it,
    and gravity turns the object the same way in the hand), and that way is taken where
    :func:`prefer_other_end` prefers it (docs/results.md, "The other end, in the air"); in
    contact, where the section taken lands (GraspPlan.lands), the object is planned so as well
    and that way taken where its section is straight and keeps the table's lever through the turn
    (docs/results.md, "The table's lever through the turn"); where neither way keeps it, the
    object is laid out steeper (:func:`steeper_tilts_deg`), at the least tilt at which a section
    either way round keeps it (docs/results.md, "The start steepened where the lever lands"),
    and where none does, as before."""
    R_KO = world.R_KO
    first, current = _lay_out(world, plan_in_world, R_KO, 0.0)
    chosen = first
    if plans_other_end(world.scenario, first.plan):
        other, current = _lay_out(world, plan_in_world, rot_z(math.pi) @ R_KO, 180.0)
        if prefer_other_end(first, other, world.scenario):
            chosen = other
        else:
            current = False
    if world.scenario == "contact" and chosen.plan is not None and chosen.plan.lands:
        chosen = _steeper_layout(world, plan_in_world, R_KO) or chosen
        current = False
    world.R_KO = chosen.R_KO
    if not current:
        # The planner's state is a later roll's, the other end's, a steeper start's or the move
        # along the long axis: plan the pick again, which refuses again if it was refused.
        grasp_K, width = (plan_in_world(world, *chosen.layout) if chosen.along_side is None
                          else plan_in_world(world, *chosen.layout, along_side=chosen.along_side))
    elif chosen.refusal is not None:
        raise chosen.refusal
    else:
        grasp_K, width = world.grasp_plan.centre_K, world.grasp_plan.width_m
    world.grasp_plan.roll_deg = chosen.roll_deg
    world.grasp_plan.end_deg = chosen.end_deg
    world.grasp_plan.start_tilt_deg = chosen.start_tilt_deg
    return (*chosen.layout, grasp_K, width)
