"""Whether a two-finger pivot can turn an object from the grasp :mod:`tacframe.sim.grasp` chose,
stated with the physics, before the episode; and why a grasp the host found short fell short.

- too wide: no section fits the opening;
- too thin: every section that fits the opening is thinner than the pads can squeeze;
- no antipodal pinch: every section that fits is pinched on faces outside the friction cone;
- too heavy: the weight exceeds what two pads hold by friction at the grip's maximum, 2 μ F_max;
- air only, a lever too short: at the grip's minimum the pads' torsional friction exceeds the
  torque gravity can put on the grasp, so nothing turns the object;
- air only, too heavy for its lever: at the grip's maximum the pads' torsional friction is below
  gravity's torque, so the object turns as soon as it is let go and nothing can stop it at a
  target. The torsional friction is :func:`torsion_nm`. In MuJoCo it is checked again on the
  contacts the closed pads made (:func:`check_touched`).
- every friction limit above counts only the friction a pinch off the faces' normals leaves
  (:func:`friction_left`): the squeeze pushes the object along such faces, and holding that
  push takes its share of the friction cone.
- contact only, a lever too short: the table pushes up at a horizontal distance d from the grasp.
  The object pivots if that push's torque f d reaches the pads' torsional limit, 2 F (μ r + s),
  before the push itself reaches their translational limit, 2 μ F: so only if d > r + s / μ,
  whatever the grip. Closer in, the push slides the object through the grasp instead.
"""
from __future__ import annotations

import math

import numpy as np

from tacframe.errors import ObjectRefused
from tacframe.sim.grasp import (MIN_COVERAGE, THINNEST_SECTION_M, GraspPlan, table_lever_m,
                                table_point_K)
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M, PAD_TRAVEL_END_M


def torsion_nm(force_n: float, friction: float, radius_m: float, spin_m: float) -> float:
    """The torque two pads resist about the pivot axis by friction, 2 F (μ r + s) (N·m): each
    pad's contacts at a mean distance r from their centroid, which they turn about, and s the
    torsion of the gel's patch around each point, as a length."""
    return 2.0 * force_n * (friction * radius_m + spin_m)


def friction_left(friction: float, pinch_deg: float) -> float:
    """The share of the pads' friction that a pinch ``pinch_deg`` off the faces' normals leaves
    for the object's own loads, its weight and gravity's torque (0 to 1). Each pad squeezes with
    F along the closing axis: it presses the face with F cos φ and pushes along it with
    F sin φ, which friction must hold out of the cone's μ F cos φ. What is left, taking the
    loads as across that push, is sqrt((μ F cos φ)² - (F sin φ)²), as much as a squeeze of k F
    would hold on an antipodal pinch: k = sqrt(μ² cos² φ - sin² φ) / μ, 1 at φ = 0 and 0 at
    the cone's edge, tan φ = μ (Nguyen's antipodal condition is k > 0)."""
    phi = math.radians(pinch_deg)
    left = (friction * math.cos(phi)) ** 2 - math.sin(phi) ** 2
    return math.sqrt(left) / friction if left > 0.0 else 0.0


def _left_text(k: float, pinch_deg: float) -> str:
    """How a limit's figure counts the friction a pinch leaves (:func:`friction_left`)."""
    if k >= 0.995:
        return ""
    return (f", of which the pinch {pinch_deg:.0f}° off the faces' normals leaves {k:.0%} for "
            f"the object's own loads")


def refusal(plan_: GraspPlan, *, mass_kg: float, friction: float, force_range_n, lever_m: float,
            table_lever_m: float, spin_m: float, scenario: str,
            max_opening_m: float) -> str | None:
    """Why a two-finger pivot cannot turn this object, with the numbers, or None.

    ``friction``: μ between pad and object (Bullet multiplies the two bodies' coefficients);
    ``lever_m``: the horizontal distance from the pivot axis to the centre of mass at the start;
    ``table_lever_m``: the horizontal distance from the pivot axis to the object's lowest point
    (where the table pushes, in contact) along the hand's -x (:func:`table_lever_m`), negative
    on the side where the push turns the object away from the target;
    ``spin_m``: the torsional friction length each contact point adds (the pads' spinning
    friction as Bullet combines it)."""
    f_min, f_max = float(force_range_n[0]), float(force_range_n[1])
    if plan_.too_thin:
        return (f"too thin: every section with material on both pads over {MIN_COVERAGE:.0%} "
                f"of their area is under {THINNEST_SECTION_M * 1000:.0f} mm across (the "
                f"thickest is {plan_.width_m * 1000:.1f} mm); each pad's drive stops "
                f"{PAD_TRAVEL_END_M * 1000:.1f} mm short of the centre and sinks up to 0.5 mm "
                f"into what it squeezes, so the grip would press on nothing")
    if not plan_.fits:
        return (f"too wide: no section has material on both pads over {MIN_COVERAGE:.0%} of "
                f"their area within the {max_opening_m * 1000:.0f} mm opening (the narrowest "
                f"is {plan_.width_m * 1000:.0f} mm)")
    if not plan_.antipodal:
        return (f"no antipodal pinch: at every section that fits, the pads meet faces whose "
                f"normals lie at least {plan_.pinch_deg:.0f}° from any line between the "
                f"contacts, outside the friction cone, atan μ = atan {friction:.2f} = "
                f"{math.degrees(math.atan(friction)):.0f}°, so the grip would squeeze it out")
    weight = mass_kg * 9.81
    k = friction_left(friction, plan_.pinch_deg)
    left = _left_text(k, plan_.pinch_deg)
    capacity = 2.0 * friction * f_max * k
    if weight > capacity:
        return (f"too heavy: its weight, {weight:.2f} N, exceeds what two pads hold by friction "
                f"at the grip's maximum, 2 μ F_max = 2 × {friction:.2f} × {f_max:g} N{left}: "
                f"{capacity:.2f} N")
    if scenario == "air":
        torque = weight * lever_m
        heavy = too_heavy_for_lever(weight, lever_m, f_max * k, friction, plan_.patch_radius_m,
                                    spin_m, left)
        if heavy:
            return heavy
        torsion = torsion_nm(f_min * k, friction, plan_.patch_radius_m, spin_m)
        if torque <= torsion:
            return (f"a lever too short: gravity's torque about the grasp, m g d = {weight:.2f} N "
                    f"× {lever_m * 1000:.1f} mm = {torque * 1000:.1f} N·mm, does not exceed the "
                    f"pads' torsional friction at the grip's minimum, 2 F_min (μ r + s){left}: "
                    f"{torsion * 1000:.1f} N·mm, so gravity cannot break it away")
    if scenario == "contact":
        needed = plan_.patch_radius_m + spin_m / friction
        if table_lever_m <= 0.0:
            return (f"the table pushes on the wrong side: {-table_lever_m * 1000:.1f} mm from "
                    f"the grasp on the hand's +x side, where the push against the table turns "
                    f"the object away from the target, and no section the pads can hold puts it "
                    f"beyond r + s / μ on the other")
        if table_lever_m <= needed:
            return (f"a lever too short: the table pushes {table_lever_m * 1000:.1f} mm from the "
                    f"grasp, within r + s / μ = {needed * 1000:.1f} mm, where the push slides the "
                    f"object through the pads before its torque can turn it")
    return None


def too_heavy_for_lever(weight_n: float, lever_m: float, force_max_n: float, friction: float,
                        radius_m: float, spin_m: float, as_touched: str = "") -> str | None:
    """Air: why gravity's torque m g d exceeds the pads' torsional friction at the grip's
    maximum (the object turns as soon as it is let go, and no grip stops it at a target), or
    None. ``force_max_n``: the maximum times the share of the friction the pinch leaves
    (:func:`friction_left`); ``as_touched`` says where r comes from, when not from the map, and
    what the pinch leaves."""
    torque = weight_n * lever_m
    grip_max = torsion_nm(force_max_n, friction, radius_m, spin_m)
    if torque <= grip_max:
        return None
    return (f"too heavy for its lever: gravity's torque about the grasp, m g d = {weight_n:.2f} "
            f"N × {lever_m * 1000:.1f} mm = {torque * 1000:.1f} N·mm, exceeds the pads' "
            f"torsional friction at the grip's maximum, 2 F_max (μ r + s){as_touched}: "
            f"{grip_max * 1000:.1f} N·mm, so it turns as soon as it is let go and no "
            f"grip can stop it at a target")


def margins(plan_: GraspPlan, *, mass_kg: float, friction: float, spin_m: float,
            levers_m: dict, force_range_n, scenario: str) -> dict:
    """The quantities the check weighs, for a run's record (N, N·mm, mm), so that an object the
    check passes says how far inside each limit it lies: its weight against what two pads hold
    by friction at the grip's maximum, 2 μ F_max; the friction cone's half-angle, atan μ, which
    the pinch must lie within, and the share of the friction the pinch leaves
    (:func:`friction_left`), which every friction figure here counts; in the air, gravity's
    torque about the grasp, m g d, against the pads' torsional friction 2 F (μ r + s) at the
    grip's minimum (it must exceed that, or nothing turns it) and maximum (it must stay below,
    or nothing stops it), and the grip at which the two match, below which the object turns; in
    contact, the table's lever against r + s / μ."""
    k = friction_left(friction, plan_.pinch_deg)
    f_min, f_max = k * float(force_range_n[0]), k * float(force_range_n[1])
    weight = mass_kg * 9.81
    out = {"weight_n": round(weight, 3), "friction_hold_n": round(2.0 * friction * f_max, 3),
           "friction_cone_deg": round(math.degrees(math.atan(friction)), 2),
           "friction_left": round(k, 3)}
    if scenario == "air":
        torque = weight * levers_m["gravity"]
        out.update({
            "gravity_torque_nmm": round(torque * 1000.0, 2),
            # none where the pinch leaves no friction: no grip holds it
            "breakaway_grip_n": (round(torque / torsion_nm(k, friction, plan_.patch_radius_m,
                                                           spin_m), 2) if k > 0.0 else None),
            "torsion_at_min_nmm": round(torsion_nm(f_min, friction, plan_.patch_radius_m,
                                                   spin_m) * 1000.0, 2),
            "torsion_at_max_nmm": round(torsion_nm(f_max, friction, plan_.patch_radius_m,
                                                   spin_m) * 1000.0, 2)})
    elif scenario == "contact":
        out.update({"table_lever_mm": round(-levers_m["table_x"] * 1000.0, 2),
                    "table_lever_needed_mm": round((plan_.patch_radius_m + spin_m / friction)
                                                   * 1000.0, 2)})
    return out


def still_held(loads_n: tuple[float, float], floor_n: float) -> str | None:
    """Whether the engine's pads still hold the object, each loaded with at least ``floor_n``
    (``loads_n``: each pad's normal load in the engine), said with the loads; or None. Then what
    fell short is what a tactile sensor sees of the contact."""
    if min(loads_n) < floor_n:
        return None
    return (f"the pads hold it ({loads_n[0]:.1f} and {loads_n[1]:.1f} N in the engine): what "
            f"falls short is what a tactile sensor sees of the contact, as where it lies at "
            f"a pad's rim, off the markers")


def explain(plan_: GraspPlan, *, mass_kg: float, friction: float, spin_m: float,
            lever_m: float, force_n: float, scenario: str,
            loads_n: tuple[float, float]) -> str | None:
    """Why a grasp the host found short at ``force_n`` fell short, with the numbers, or None.
    ``loads_n``: each pad's normal load in the engine. Both pads still loaded: the object is
    held, and what fell short is what a sensor sees of it. Otherwise it was lost as soon as it
    was let go, though the feasibility check (which allows for the grip's maximum) passed it:
    its weight above what the pads hold by friction at that force; gravity's torque above their
    torsion (air); or a pinch within a quarter of the friction cone's half-angle of its edge."""
    held = still_held(loads_n, 0.25 * force_n)
    if held:
        return held
    weight = mass_kg * 9.81
    k = friction_left(friction, plan_.pinch_deg)
    left = _left_text(k, plan_.pinch_deg)
    if weight > 2.0 * friction * force_n * k:
        return (f"its weight, {weight:.2f} N, exceeds what two pads hold by friction at "
                f"{force_n:g} N, 2 μ F{left}: {2.0 * friction * force_n * k:.2f} N")
    torque = weight * lever_m
    torsion = torsion_nm(force_n * k, friction, plan_.patch_radius_m, spin_m)
    if scenario == "air" and torque > torsion:
        return (f"gravity's torque about the grasp, m g d = {weight:.2f} N × {lever_m * 1000:.1f} "
                f"mm = {torque * 1000:.1f} N·mm, exceeds the pads' torsional friction at "
                f"{force_n:g} N, 2 F (μ r + s){left}: {torsion * 1000:.1f} N·mm, so it turned as "
                f"soon as it was let go")
    cone_deg = math.degrees(math.atan(friction))
    if plan_.pinch_deg > 0.75 * cone_deg:
        return (f"the pads pinch it {plan_.pinch_deg:.0f}° off the faces' normals, near the edge "
                f"of the friction cone's {cone_deg:.0f}°, where little load beyond the squeeze "
                f"slides it out")
    return None


def _assess(world, plan_: GraspPlan, points_K: np.ndarray, R_GK: np.ndarray,
            R_GH: np.ndarray, mass_kg: float, object_friction: float):
    """The check's findings for one section: why a pivot cannot turn the object from it (or
    None), its levers and the physics an explanation needs (:func:`check`)."""
    r = R_GK @ plan_.centre_K
    lever = abs(float(np.cross(-r, [0.0, 0.0, -1.0]) @ R_GH[:, 1]))
    low = table_point_K(points_K, R_GK)
    to_low = R_GK @ (low - plan_.centre_K)
    table_lever = table_lever_m(R_GH.T @ R_GK, low, plan_.centre_K)
    levers = {"gravity": lever, "table_x": -table_lever, "table_depth": float(-to_low[2]),
              "table_offset": to_low.tolist()}
    friction = PAD_FRICTION * object_friction
    physics = {"mass_kg": mass_kg, "friction": friction,
               "spin_m": PAD_SPIN_M * friction / PAD_FRICTION}
    why = refusal(plan_, mass_kg=mass_kg, friction=friction,
                  force_range_n=world.force_range_n, lever_m=lever, table_lever_m=table_lever,
                  spin_m=physics["spin_m"], scenario=world.scenario,
                  max_opening_m=world.p["max_opening_mm"] / 1000.0)
    return why, levers, physics


def feasible(world, points_K: np.ndarray, R_GK: np.ndarray, R_GH: np.ndarray, mass_kg: float,
             object_friction: float):
    """Whether the check would pass a section: :func:`choose`'s ``accept``, so that a section
    taken for its pivot axis is never one the check refuses."""
    return lambda plan_: _assess(world, plan_, points_K, R_GK, R_GH, mass_kg,
                                 object_friction)[0] is None


def check(world, chosen: GraspPlan, points_K: np.ndarray, R_GK: np.ndarray, R_GH: np.ndarray,
          mass_kg: float, object_friction: float) -> None:
    """Refuse (ObjectRefused, naming world.object) an object a pivot cannot turn from this
    grasp: gravity's lever about the pivot axis (R_GH y) through the grasp centre, and the
    table's, the horizontal distance from the grasp centre to the object's lowest point. The
    levers are kept as ``world.grasp_levers_m`` (gravity; table_x and table_depth, the lowest
    point's offset along the hand's x and depth below the grasp centre; table_offset, that
    offset in the world), for diagnostics and the contact's first push (PlansGrasp), and the
    object as measured (``world.grasp_object``: its mass, its extents along K's axes, the long
    one first, and how many collision points the engine holds) for the run's record."""
    why, world.grasp_levers_m, world.grasp_physics = _assess(world, chosen, points_K, R_GK, R_GH,
                                                             mass_kg, object_friction)
    world.grasp_object = {"mass_kg": round(float(mass_kg), 4),
                          "size_mm": [round(float(v) * 1000.0, 1)
                                      for v in points_K.max(axis=0) - points_K.min(axis=0)],
                          "collision_points": int(len(points_K))}
    if why:
        raise ObjectRefused(f"{world.p['object']}: refused, {why}", key="world.object")


def touched_radius_m(touches_m) -> float:
    """r as the engine's pads touch: each pad's contact points' mean distance from their
    centroid, in the pad's face, averaged over the two pads (m); ``touches_m``: each pad's
    points as (K, 2), none when a pad touches nothing."""
    return float(np.mean([np.mean(np.linalg.norm(t - t.mean(axis=0), axis=1)) if len(t) else 0.0
                          for t in touches_m]))


def check_touched(world, touches_m) -> None:
    """Air: the "too heavy for its lever" check again once the pads have closed, the object
    still held, with r from the contacts the engine made (:func:`touched_radius_m`; each pad's
    points in its face, m), for an engine that finds its contacts afresh each step (MuJoCo):
    those points are what hold the object as it is let go. The map's r can overstate them: where
    the map finds a line across a pad, as on a curved face, MuJoCo's convex collision may touch at
    one point, and an object turning on one point a pad slides out of MuJoCo's soft contact
    (docs/results.md, "The named objects"). PyBullet keeps the map's r: its pads often touch at
    one point as well, but such an object turns in them only until gravity's lever about the
    grasp has shortened enough for them to hold it (development object 007: 65° in 0.5 s), and
    is turned from there. The other checks keep the map's r: they concern the object as it
    turns, when its contacts are no longer those of the close."""
    if world.scenario != "air":
        return
    r_m = touched_radius_m(touches_m)
    physics = world.grasp_physics
    pinch = world.grasp_plan.pinch_deg
    k = friction_left(physics["friction"], pinch)
    why = too_heavy_for_lever(physics["mass_kg"] * 9.81, world.grasp_levers_m["gravity"],
                              float(world.force_range_n[1]) * k, physics["friction"], r_m,
                              physics["spin_m"],
                              f" with r = {r_m * 1000:.1f} mm as the pads touch it once closed"
                              f"{_left_text(k, pinch)}")
    if why:
        raise ObjectRefused(f"{world.p['object']}: refused, {why}", key="world.object")
