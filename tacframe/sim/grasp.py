"""Where to pinch an object, from a map of its faces: the engine-free half of the grasp planner.
An engine supplies the map (:mod:`tacframe.sim.facemap`), and :func:`choose` picks the centre;
whether a two-finger pivot can turn the object from it at all is
:mod:`tacframe.sim.feasibility`'s.

A candidate centre is good when, within the pads' area around it, the map has material on both
sides over at least ``MIN_COVERAGE`` of the pad, the section (the outermost face point under
each pad) fits the opening and is no thinner than ``THINNEST_SECTION_M``, and the pinch is
antipodal: some line from a point where one pad touches to a point where the other does lies
within the friction cone (half-angle atan μ) about both faces' normals there
(:func:`tacframe.sim.facemap.pinch_angle_deg`). A pad that meets a face sloping more steeply
than that, at its rim, pushes the object sideways harder than friction holds it, and the grip
squeezes it out. The requested centre lies on the long axis at the requested offset from the
composite centre of mass, at the middle of the material there; if it is not good, the nearest
good one along the long axis is taken (and how far it moved is reported). Of the good ones the
feasibility check passes, the nearest whose pivot axis
(:func:`tacframe.sim.facemap.axis_tilt_deg`) lies within MAX_AXIS_TILT_DEG of the closing axis,
at the start and through the turn to the target (:func:`tacframe.sim.facemap.turn_tilt_deg`),
is taken, the centre moving across the long axis by up to SECTION_SHIFT_M and, in contact,
along it; in the air, where the place along the long axis sets gravity's lever, only across it,
from the nearest holdable section, which it keeps otherwise (unless the target lies out of
reach there: ``along_side``, :mod:`tacframe.sim.rolls`).
In contact a section must also leave the object resting on the table (:func:`rests_on_table`),
and a straight one is taken where the table's lever holds as the object turns
(:func:`lever_holds`): a rounded or keeled underside rests on other points as it turns.

"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.geometry import rot_y
from tacframe.sim.facemap import (MAP_PITCH_M, TURN_STEP_DEG, axis_tilt_deg, face_normals_K, mean,
                                  pad_reach, pinch_angle_deg, turn_tilt_deg)
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M, PAD_TRAVEL_END_M

MIN_COVERAGE = 0.25        # the share of the pad's area with material on both sides
# The engines' pads and objects are rigid: a pad touches the face points within the depth a grip
# presses it in (under 0.2 mm at 10 N, tests/plugins/pybullet/test_rig.py) of the outermost one.
RIGID_CONTACT_M = 0.0002
CLEARANCE_M = 0.002        # the opening must exceed the section by this
# The thinnest section the pads can squeeze: each pad's drive stops PAD_TRAVEL_END_M short of
# the centre, and a pad sinks up to 0.5 mm into what it squeezes (MuJoCo's soft contact at
# 10 N), so a thinner section leaves the drives at their travel ends, pressing on nothing.
THINNEST_SECTION_M = 2.0 * (PAD_TRAVEL_END_M + 0.0005)
# The pivot axis (tacframe.sim.facemap.axis_tilt_deg): a section is preferred whose line lies
# within MAX_AXIS_TILT_DEG of the closing axis at the start and through the turn to the target
# (docs/simulation.md). To find one, the centre may move across the long axis (along K's z) by up
# to a pad's half-width from the middle of the material.
MAX_AXIS_TILT_DEG = 1.0
SECTION_SHIFT_M = 0.012


@dataclass
class GraspPlan:
    centre_K: np.ndarray        # the grasp centre in K, from the composite centre of mass (m)
    width_m: float              # the section across the pads
    coverage: float             # the share of the pad's area with material on both sides
    patch_radius_m: float       # the contacts' mean distance from their centroid, per pad
    moved_m: float              # how far along the long axis from the requested centre
    fits: bool                  # a section fits the opening with material under both pads
    pinch_deg: float = 0.0      # the pinch's angle to the faces' normals (pinch_angle_deg)
    antipodal: bool = True      # pinch_deg within the friction cone
    too_thin: bool = False      # sections fit the opening, but none is THINNEST_SECTION_M thick
    axis_tilt_deg: float = 0.0  # the pivot axis off the closing axis (axis_tilt_deg())
    rim_m: float = 0.0          # the centroid of a pad's touches from its edge, the nearer pad
    roll_deg: float = 0.0       # the closing direction's roll about the long axis (rolls.py)
    end_deg: float = 0.0        # 180: the object laid out end for end (rolls.py)
    # The pivot axis's largest tilt off the closing axis through the turn to the target
    # (turn_tilt_deg()); None where the section is not straight at the start, so never measured.
    turn_tilt_deg: float | None = None
    # Contact: straight, but the table's lever falls short as the object turns (lever_holds).
    lands: bool = False
    # Contact: the long axis's tilt at the start where laid out steeper than contact_tilt_deg
    # because the lever lands at it (rolls.py); None: the scenario's tilt.
    start_tilt_deg: float | None = None

    @property
    def straight(self) -> bool:
        """The pivot axis within MAX_AXIS_TILT_DEG of the closing axis at the start and, where it
        was measured, through the turn."""
        return (self.axis_tilt_deg <= MAX_AXIS_TILT_DEG
                and (self.turn_tilt_deg is None or self.turn_tilt_deg <= MAX_AXIS_TILT_DEG))

    def summary(self) -> dict:
        """The plan for a run's record, in mm and degrees; ``centre_mm`` in K, from the
        composite centre of mass."""
        return {"centre_mm": [round(float(v) * 1000.0, 2) for v in self.centre_K],
                "width_mm": round(self.width_m * 1000.0, 2), "coverage": round(self.coverage, 3),
                "patch_radius_mm": round(self.patch_radius_m * 1000.0, 2),
                "moved_mm": round(float(self.moved_m) * 1000.0, 2),
                "pinch_deg": round(self.pinch_deg, 2),
                "axis_tilt_deg": round(self.axis_tilt_deg, 2),
                "rim_mm": round(self.rim_m * 1000.0, 2), "roll_deg": round(self.roll_deg, 1),
                "end_deg": round(self.end_deg, 1), "lands": self.lands,
                "start_tilt_deg": self.start_tilt_deg,
                "turn_tilt_deg": (None if self.turn_tilt_deg is None
                                  else round(self.turn_tilt_deg, 2))}


def _centres(xs, zs, hit, x_request_m: float, shift_m: float):
    """The candidate grasp centres, nearest first: by the distance along the long axis from
    ``x_request_m``, then by the distance across it, up to ``shift_m``, from the middle of the
    material in that column. Each as (column of ``xs``, that middle's z, the shift across; m),
    the middle itself first."""
    steps = int(round(shift_m / MAP_PITCH_M))
    across = sorted(range(-steps, steps + 1), key=lambda k: (abs(k), k))
    for i in sorted(np.flatnonzero(hit.any(axis=1)), key=lambda i: (abs(xs[i] - x_request_m),
                                                                     xs[i])):
        middle = float(np.mean(zs[hit[i]][[0, -1]]))
        for k in across:
            yield i, middle, k * MAP_PITCH_M


def choose(xs, zs, y_plus, y_minus, hit, x_request_m: float, R_HK: np.ndarray,
           pad_half_m: float, max_opening_m: float, friction: float,
           table_K: np.ndarray | None = None, accept=None, turn_deg: float = 0.0,
           along_side: float | None = None, table_turn: list | None = None) -> GraspPlan:
    """The grasp centre near ``x_request_m`` along the long axis that the pads can hold,
    from the face map (``y_plus``, ``y_minus``: the faces seen from +y and -y, NaN where
    ``hit`` is False, on the grid ``xs`` x ``zs`` of K's x-z plane). ``R_HK``: K's orientation
    in the hand, so that the pad's square (the hand's x-z) is tested as the pad lies on it;
    ``friction``: μ between pad and object, whose cone the pinch must lie in. ``table_K`` (in
    contact): the point the object rests on (:func:`table_point_K`); the section must also put
    it where the table's push turns the object toward the target, farther than r + s / μ
    (:func:`table_lever_m`), or the nearest antipodal section is returned for the check to
    refuse. Of the holdable sections that ``accept`` passes (the feasibility check,
    :func:`tacframe.sim.feasibility.feasible`; None passes all), the nearest whose pivot axis lies
    within MAX_AXIS_TILT_DEG of the closing axis is taken, the centre moving across the long axis
    (K's z) by up to SECTION_SHIFT_M from the middle of the material (:func:`_centres`) and, in
    contact, along it; in the air, where the place along the long axis sets gravity's lever (the
    turn's drive), only across it, from the middle of the nearest holdable place. If none lies
    within it, contact takes the least tilted and the air that middle; if ``accept`` passes none,
    the nearest holdable is returned, for the check to refuse (docs/results.md, "The section chosen
    for its pivot axis"). ``turn_deg``: the turn to the target about the hand's y; a section
    straight at the start is taken only if its axis stays so through that turn
    (:func:`turn_tilt_deg`), else the one whose axis tilts least through it. In contact a section
    that does not leave the object resting on the table (:func:`rests_on_table`) is taken only
    where no other passes. ``along_side`` (the air, :func:`tacframe.sim.rolls.planned_layout`):
    the centre moves along the long axis as in contact, on that side of the centre of mass only
    (the sign of K's x), so that gravity turns the object the same way. ``table_turn`` (in
    contact, :func:`table_turn_K`): where the table pushes as the object turns to the target; a
    straight section is taken only where its lever stays beyond r + s / μ there
    (:func:`lever_holds`), else the nearest straight one, marked ``lands``, where none does."""
    along = table_K is not None or along_side is not None
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    normals_plus, normals_minus = face_normals_K(y_plus, 1.0), face_normals_K(y_minus, -1.0)
    cone_deg = math.degrees(math.atan(friction))
    best_width = math.inf
    if not hit.any():
        return GraspPlan(np.array([x_request_m, 0.0, 0.0]), math.inf, 0.0, 0.0, 0.0, False)
    fallback = None
    short = None                                  # antipodal, but the table's lever too short
    tilted = None                                 # holdable, the least tilted pivot axis
    turning = None                  # straight at the start, the least tilted through the turn
    landing = None                  # contact: straight, but the table's lever fails as it turns
    unsupported = None              # contact: gravity turns it off the table (rests_on_table)
    holdable = None                               # the nearest holdable, for the check
    squeezed = None
    thin = None                                   # the thickest section too thin to squeeze
    column = None                                 # the holdable section's, along the long axis
    reach_x, reach_z = pad_reach(R_HK, pad_half_m)
    for i, middle, shift in _centres(xs, zs, hit, x_request_m, SECTION_SHIFT_M):
        if along_side is not None and np.sign(xs[i]) != along_side:
            continue                      # the air moving along: on the side asked for only
        if not along and holdable is not None and i != column:
            break                         # the air keeps the nearest holdable place's lever,
        if not along and shift and holdable is None:
            continue                      # and moves across only there
        zc = middle + shift
        # Only the cells around the centre can lie under the pad: every array below is the
        # map's window there, whose cells keep their order, so that each sum comes out the same.
        win = (slice(np.searchsorted(xs, xs[i] - reach_x),
                     np.searchsorted(xs, xs[i] + reach_x, "right")),
               slice(np.searchsorted(zs, zc - reach_z), np.searchsorted(zs, zc + reach_z, "right")))
        Xw, Zw, yp, ym = X[win], Z[win], y_plus[win], y_minus[win]
        dx, dz = Xw - xs[i], Zw - zc
        u = R_HK[0, 0] * dx + R_HK[0, 2] * dz              # in the pad's axes (hand x, z)
        v = R_HK[2, 0] * dx + R_HK[2, 2] * dz
        under = (np.abs(u) <= pad_half_m) & (np.abs(v) <= pad_half_m)
        touching = under & hit[win]
        if not shift:
            mapped = under.sum()          # the map's cells under the pad on the material's middle
        # The share of the mapped area under the pad; a pad moved across is measured against
        # at least the middle's, so that moving off the map's edge does not raise its share.
        coverage = touching.sum() / max(under.sum(), mapped, 1)
        if not touching.any():
            continue
        # Cells touching have material, so both faces: no NaN among them.
        top, bottom = float(np.maximum.reduce(yp[touching])), float(np.minimum.reduce(ym[touching]))
        width = top - bottom
        best_width = min(best_width, width)
        on_plus = touching & (yp >= top - RIGID_CONTACT_M)
        on_minus = touching & (ym <= bottom + RIGID_CONTACT_M)
        # The torsional lever: each pad turns the object about its contacts' centroid.
        r_plus, r_minus = (mean(np.hypot(Xw[on] - mean(Xw[on]), Zw[on] - mean(Zw[on])))
                           for on in (on_plus, on_minus))
        radius = (r_plus + r_minus) / 2.0
        lever_needed_m = radius + PAD_SPIN_M / PAD_FRICTION      # in contact, r + s / μ
        candidate = GraspPlan(np.array([xs[i], (top + bottom) / 2.0, zc]), width, float(coverage),
                              radius, abs(xs[i] - x_request_m), True,
                              rim_m=min(pad_half_m - max(abs(mean(u[on])), abs(mean(v[on])))
                                        for on in (on_plus, on_minus)))
        opens = width + CLEARANCE_M <= max_opening_m and coverage >= MIN_COVERAGE
        if opens and width < THINNEST_SECTION_M:
            if thin is None or width > thin.width_m:
                thin = candidate
        elif opens:
            tilt = None
            if tilted is not None or turning is not None:
                # then only a straighter section can still be chosen
                tilt = axis_tilt_deg(Xw, Zw, yp, ym, touching, top, bottom)
                if (tilt > MAX_AXIS_TILT_DEG if turning is not None
                        else tilt >= tilted.axis_tilt_deg):
                    continue
            candidate.pinch_deg = pinch_angle_deg(
                np.stack([Xw[on_plus], yp[on_plus], Zw[on_plus]], axis=1),
                normals_plus[win][on_plus],
                np.stack([Xw[on_minus], ym[on_minus], Zw[on_minus]], axis=1),
                normals_minus[win][on_minus])
            if candidate.pinch_deg <= cone_deg:
                candidate.axis_tilt_deg = (tilt if tilt is not None else
                                           axis_tilt_deg(Xw, Zw, yp, ym, touching, top, bottom))
                if table_K is None or (table_lever_m(R_HK, table_K, candidate.centre_K)
                                       > lever_needed_m):
                    if holdable is None:
                        holdable, column = candidate, i
                    if accept is not None and not accept(candidate):
                        continue
                    if table_K is not None and not rests_on_table(R_HK, table_K,
                                                                  candidate.centre_K):
                        if unsupported is None:
                            unsupported = candidate
                        continue
                    if candidate.axis_tilt_deg <= MAX_AXIS_TILT_DEG:
                        candidate.turn_tilt_deg = turn_tilt_deg(
                            xs, zs, y_plus, y_minus, hit, float(xs[i]), zc, R_HK, pad_half_m,
                            turn_deg)
                        if candidate.turn_tilt_deg <= MAX_AXIS_TILT_DEG:
                            if table_turn is None or lever_holds(table_turn, candidate.centre_K,
                                                                 lever_needed_m):
                                return candidate
                            if landing is None:
                                landing = candidate
                                landing.lands = True
                            continue
                        if turning is None or candidate.turn_tilt_deg < turning.turn_tilt_deg:
                            turning = candidate
                        continue
                    if along and (tilted is None
                                  or candidate.axis_tilt_deg < tilted.axis_tilt_deg):
                        tilted = candidate
                    continue
                if short is None:
                    short = candidate
                continue
            candidate.antipodal = False
            if squeezed is None or candidate.pinch_deg < squeezed.pinch_deg:
                squeezed = candidate
        if fallback is None:
            fallback = candidate
    if landing is not None:
        return landing                           # straight, landing on a nearer point
    if turning is not None:
        return turning                           # straight at the start, tilting as it turns
    if tilted is not None:
        return tilted                            # holdable, but its pivot axis tilts
    if unsupported is not None:
        return unsupported                       # holdable, but not resting on the table
    if holdable is not None:
        return holdable                          # the air's middle, or one the check refuses
    if short is not None:
        return short                             # antipodal, the check refuses its lever
    if squeezed is not None:
        return squeezed                          # fits, but no section is antipodal
    if thin is not None:
        thin.fits, thin.too_thin = False, True
        return thin
    fallback.fits, fallback.width_m = False, best_width
    return fallback


def table_point_K(points_K: np.ndarray, R_GK: np.ndarray) -> np.ndarray:
    """The object's lowest collision point in K, posed by R_GK: where a table beneath it pushes."""
    return points_K[np.argmin(points_K @ (R_GK.T @ [0.0, 0.0, 1.0]))]


def rests_on_table(R_HK: np.ndarray, table_K: np.ndarray, centre_K: np.ndarray) -> bool:
    """In contact, whether the table carries gravity's torque about the grasp: the composite
    centre of mass (K's origin) and the point the object rests on lie on the same side of the
    grasp centre along the hand's x, so that the table's push up and gravity's pull down turn the
    object opposite ways about the pivot axis, and it rests on the table as it is let go. On
    opposite sides both turn it the same way: gravity lifts it off the table, and only the pads'
    torsion holds it."""
    com_lever = -float((R_HK @ -centre_K)[0])     # along the hand's -x, as table_lever_m
    return com_lever * table_lever_m(R_HK, table_K, centre_K) >= 0.0


def table_turn_K(points_K: np.ndarray, R_GH: np.ndarray, R_HK: np.ndarray,
                 turn_deg: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Where a table beneath the object pushes as the object turns in the hand about the hand's y
    to ``turn_deg`` (the target), every TURN_STEP_DEG after the start: (K's orientation in the
    hand then, R_y(θ) R_HK, and its lowest collision point in K, :func:`table_point_K`). A
    convex underside rolls on the table, so that the point it rests on moves toward the grasp,
    or another part of the object comes down onto it."""
    steps = max(1, int(math.ceil(abs(turn_deg) / TURN_STEP_DEG)))
    out = []
    for k in range(1, steps + 1):
        R = rot_y(math.radians(turn_deg * k / steps)) @ R_HK
        out.append((R, table_point_K(points_K, R_GH @ R)))
    return out


def contact_table_K(points_K: np.ndarray, R_GH: np.ndarray, R_GK: np.ndarray,
                    turn_deg: float) -> tuple[np.ndarray, list]:
    """What :func:`choose` needs of the table in contact, for an object posed by R_GK in a hand
    posed by R_GH: the point it rests on (:func:`table_point_K`) and where the table pushes as
    it turns to ``turn_deg`` (:func:`table_turn_K`)."""
    return table_point_K(points_K, R_GK), table_turn_K(points_K, R_GH, R_GH.T @ R_GK, turn_deg)


def lever_holds(table_turn: list, centre_K: np.ndarray, needed_m: float) -> bool:
    """Whether the table's lever about a grasp centre stays beyond ``needed_m`` (r + s / μ)
    at every point of :func:`table_turn_K`, on the side that turns the object toward the target
    (:func:`table_lever_m`)."""
    return all(table_lever_m(R, low, centre_K) > needed_m for R, low in table_turn)


def table_lever_m(R_HK: np.ndarray, table_K: np.ndarray, centre_K: np.ndarray) -> float:
    """How far along the hand's -x the table point lies from the grasp centre (m). The layout
    rests an object's far end there (the built-in objects' long end), where the push against
    the table turns it toward a positive target; negative, the table pushes on the side that
    turns it away."""
    return -float((R_HK @ (table_K - centre_K))[0])
