"""The method's parameters, as ``task.*`` keys, with units and the reason for each default.

One parameter set serves every object and every ablation group; nothing here is per object.
"""
from __future__ import annotations

from tacframe.params import Param

ABLATIONS = ("CG", "NTO", "NCB", "NC", "NOA")
SCENARIOS = ("contact", "air", "insert")


def _unit_vector(v):
    if sum(x * x for x in v) < 1e-12:
        raise ValueError("must not be the zero vector")


TASK_PARAMS: tuple[Param, ...] = (
    Param("scenario", str, doc="contact, air or insert: told to the controller, never detected",
          choices=SCENARIOS),
    Param("ablation", str, "CG", "experiment group: CG (all), NTO, NCB, NC or NOA",
          choices=ABLATIONS),
    Param("target_deg", float, doc="in-hand rotation to reach, about the pivot axis", unit="deg",
          min=-180.0, max=180.0),
    Param("pivot_axis_hand", list, [0.0, 1.0, 0.0],
          "pivot axis a_H in the hand frame: the line through the two finger contacts",
          shape=(3,), check=_unit_vector),
    Param("grip_force_n", float, 10.0, "grip force at the start of the phase", "N", min=0.0),
    # Actions (METHOD.md "Actions")
    Param("speed_mm_s", float, 10.0, "v0: the preset gripper speed of the translations", "mm/s",
          min=0.0),
    Param("force_step_n", float, 0.05, "ΔF: the grip-force step per cycle", "N", min=0.0),
    # Near the breakaway force F_b an object held in the air settles where cos θ = F / F_b, so
    # a fixed ΔF turns a light one (F_b 0.4-1 N) through the whole 10° success window in one
    # step; a step of 1 % of F moves the held angle by (ΔF / F) / tan θ = 1.6° at a 20° target
    # for any object, and still brings 10 N down to 0.6 N in 280 cycles (9.4 s), inside the
    # 10 s stall window. 1 % was the one value run (docs/findings.md, "The robustness sweep").
    Param("air_force_step_fraction", float, 0.01, "air, task-oriented action: lower the grip by "
          "this fraction of itself per cycle instead of ΔF (a deviation from the paper; 0: the "
          "paper's fixed ΔF)", min=0.0, max=0.5),
    # d_lim has to sit above the mean shear a held object's own load makes (the mouse at 6 N:
    # 0.066 mm on its ~60-marker patch with the gel's elastic coupling, 0.110 mm on ~40 markers
    # before it) and below the mean shear at gross slip of the widest patch (a box face over all
    # 400 markers at 10 N: μ F / (k_t N) = 0.22 mm, measured 0.21). 0.15 was their geometric mean
    # before the coupling; with it the mean is 0.12, and 0.12 and 0.15 gave the same benches
    # (with the paper's ΔF; docs/findings.md), so 0.15 stays. Both ends measured in
    # tests/plugins/pybullet/test_rig.py.
    Param("slip_threshold_mm", float, 0.15, "d_lim: the slip threshold on |S1|", "mm", min=0.0),
    # A fixed d_lim conflates load with slip: a held object's own weight shears a small contact
    # patch by m g / (2 k_t N) whatever the grip, so on a point contact |S1| can sit above d_lim
    # while nothing slips, pinning the grip (the air task-oriented action never lowers it). Scaled
    # by the indentation, d_lim = u |S1·n| compares the tangential to the normal load per marker
    # (k_t = k_n in the gel's model): the patch's friction utilisation F_t / F_n against u. u = 0.3
    # sits above a held object's own load (the mouse at 6 N: 0.05 in PyBullet, 0.07 in MuJoCo)
    # and far below a face sliding through the grip (0.90; gross slip is μ = 1); both measured in
    # the same tests as the fixed d_lim's ends. Against the paper's fixed d_lim on the built-in
    # sweep and the development objects: docs/results.md.
    Param("slip_threshold_ratio", (float, type(None)), 0.3, "d_lim as this fraction of the mean "
          "indentation |S1·n|, the patch's friction utilisation F_t / F_n (a deviation from the "
          "paper; null: the paper's fixed slip_threshold_mm)", min=0.0),
    # An object held in the air creeps while the grip falls (S2 rises to several λ0) and then
    # breaks away: kinetic friction is below static, and the swing that follows crosses the 10°
    # success window in one or two cycles. Holding the grip while S2 exceeds a multiple of λ0,
    # and raising it, keeps the turn in the creep.
    Param("air_rotation_brake_ratio", (float, type(None)), None, "air: while S2 exceeds this "
          "multiple of λ0, the task-oriented action does not lower the grip and the "
          "constraint-based action raises it by its step (a deviation from the paper; null: off)",
          min=0.0),
    Param("coordinating_deadband_mm", float, 0.15,
          "v2 acts only while |S1| exceeds this (default: the paper's fixed d_lim): the conflict "
          "it resolves exists only once the constraint-based action is needed, and below it "
          "e_tan is noise", "mm",
          min=0.0),
    Param("n_task_initial", list, [0.0, 0.0, -1.0],
          "initial task direction n_task, world frame (contact)", shape=(3,), check=_unit_vector),
    Param("insert_direction", list, [0.0, 0.0, -1.0],
          "insert: the world direction the gripper pushes the object along", shape=(3,),
          check=_unit_vector),
    Param("insert_depth_mm", float, 10.0, "insert: success once the object has gone this far "
          "along insert_direction", "mm", min=0.0),
    Param("n_coor_initial_deg", list, [0.0, 0.0, 0.0],
          "initial coordinating rotation n_coor = [θ1, θ2, θ3] per cycle (air)", "deg",
          shape=(3,)),
    # Loss and optimisation (METHOD.md "Online optimisation")
    Param("lambda0_mm", float, 0.05, "λ0: the S2 the loss rewards most", "mm", min=0.0),
    Param("fd_eps_task", float, 0.3, "ε for n_task's components (unitless)", min=1e-6),
    Param("fd_eps_coor_deg", float, 0.5, "ε for n_coor's components", "deg/cycle", min=1e-6),
    Param("learning_rate_task", float, 20.0, "α for n_task", "1/mm²", min=0.0),
    Param("fd_max_step_task", float, 0.3, "the longest step one update may take n_task (a trust "
          "region, ε by default: the central difference describes L only within about ε)",
          min=1e-6),
    # tacframe's deviation from the paper (docs/findings.md): a push along the pivot axis cannot
    # turn the object about it, and the loss does not see the off-axis tilt it causes.
    Param("n_task_in_pivot_plane", bool, True, "contact: after each update remove n_task's "
          "component along the pivot axis (in the world, R_GH a_H) before renormalising; false "
          "optimises all three components, as the paper does"),
    # tacframe's deviation from the paper (docs/results.md, "The push across the table's lever,
    # and the grasp that gives it"): straight down, the table's friction wedges an object
    # resting on a point below its grasp, the loss is lowest where the push lifts the object off
    # the table, and v2 can lift it off along a shear that persists when nothing turns.
    Param("table_lever_from_plan", bool, True, "contact, first phase: where the world planned "
          "the grasp from the object's geometry (a URDF or mesh object in simulation), n_task "
          "starts perpendicular to the line from the grasp centre to the point the object rests "
          "on, pointing down, and neither n_task's updates nor the coordinating action's v2 may "
          "move the grasp away from that point; false, or no planned grasp (the built-in "
          "objects, a real rig): n_task_initial, the paper's update and the paper's v2"),
    # The air's α: L is small on an object held in the air (|L| about 1e-3 mm² in PyBullet, S2 a
    # few hundredths of a mm), so α = 0.05 moves n_coor by hundredths of a degree a cycle per
    # update. A larger α (0.5, or 5 within a 0.1°/cycle trust region) recovers more of a wrong
    # initial n_coor in PyBullet, but the loss also falls as the hand turns with the object, and
    # in MuJoCo the hand then left the glue bottle and stick stalled (docs/results.md, "The
    # initial q drawn").
    Param("learning_rate_coor", float, 0.05, "α for n_coor", "deg/(cycle·mm²)", min=0.0),
    Param("fd_max_step_coor_deg", (float, type(None)), None, "the longest step one update may "
          "take n_coor, as fd_max_step_task does n_task (a trust region, a deviation from the "
          "paper; null: no bound)", "deg/cycle", min=1e-6),
    # tacframe's deviation from the paper (docs/results.md, "The initial q drawn"): a hand turned
    # about any other axis tilts the object off the pivot axis, which the pivot cannot take out.
    Param("n_coor_about_pivot_axis", bool, True, "air: the coordinating rotation turns the hand "
          "about the pivot axis only (in the world, R_GH a_H), at one rate the online "
          "optimisation adjusts with two probes per gradient, starting from n_coor_initial_deg's "
          "part about that axis; false turns it about the world's three axes, as the paper does"),
    # tacframe's deviation from the paper (docs/results.md, "The hand that turned with the
    # object"): the target is the object's orientation in the hand, and a hand turning in the
    # target's sense takes back the in-hand turn it makes; the loss falls as it does so, since
    # the pads then shear less.
    Param("n_coor_never_with_turn", bool, True, "air, with n_coor_about_pivot_axis: the "
          "coordinating rotation's rate about the pivot axis never turns the hand in the "
          "target's sense (the optimisation's updates are clipped at zero there; the probes "
          "still perturb it both ways); false lets the optimisation take it either way"),
    Param("probe_interval_cycles", int, 15, "nominal cycles between two gradient estimates",
          min=1),
    Param("probe_cycles", int, 2, "cycles each probe lasts", min=1),
    # Features
    Param("contact_threshold_mm", float, 0.02, "indentation above which a marker is in contact",
          "mm", min=0.0),
    Param("max_displacement_mm", float, 5.0, "a larger displacement is an invalid reading", "mm",
          min=0.0),
    # Outcomes (METHOD.md "Outcomes")
    Param("success_tolerance_deg", float, 5.0, "success below this orientation error", "deg",
          min=0.0),
    Param("slip_limit_mm", float, 20.0, "SL above this accumulated macroscopic slip", "mm",
          min=0.0),
    Param("stall_window_s", float, 10.0, "ST when the error improves less than "
          "stall_min_progress_deg over this window", "s", min=0.0),
    Param("stall_min_progress_deg", float, 1.0, "progress that counts within the window", "deg",
          min=0.0),
    Param("budget_s", float, 60.0, "ST when the phase lasts longer than this", "s", min=0.0),
    # Held success (tacframe/method/outcome.py, HoldCheck): after a success the grip returns to
    # holding and the object must stay at the target, at rest.
    Param("hold_check_s", float, 0.5, "after a success, how long the object must stay within "
          "success_tolerance_deg of the target, turning slower than hold_max_rate_deg_s, for the "
          "phase to count as held", "s", min=0.0),
    Param("hold_max_rate_deg_s", float, 5.0, "the turn rate below which the held object counts "
          "as at rest", "deg/s", min=0.0),
    # An object that breaks away in the air swings: at 300°/s it turns 10° a 30 Hz cycle, the
    # success window's whole width, and after the stop it keeps turning while the grip rises (the
    # force drive's lag) and its friction takes the swing out: the glue stick 20-25 ms, the glue
    # bottle, its liquid running on, up to 65 ms (docs/results.md). The stop on the first sample
    # inside the window leaves such a swing to coast past the target. Stopping one lead early
    # does not: a stop short of the window is resumed, one past the target cannot be undone, so
    # the lead is the longest coast, two cycles. Chosen among 0.02-0.1 s on the built-in sweep.
    Param("stop_lead_s", (float, type(None)), 0.067, "stop the method early, at the pose sample "
          "where the object, turning toward the target at its measured rate for this long after "
          "the sample was taken, would reach the success window or pass the target: the grip "
          "goes to the hold force and the arm stops; the phase is scored as always, and the "
          "method goes on once the object is at rest outside the window (a deviation from the "
          "paper; null: stop only on a sample inside the window)", "s", min=0.0),
    # The first sample inside the window is often at its edge: an object turned slowly, by the
    # table's push or a creep, enters it a hundredth of a degree inside, and the grip's rise at the
    # stop springs it back out. Going on toward the target keeps the paper's score (everything up
    # to that sample is as before) and holds the object where it has a margin.
    Param("stop_within_deg", (float, type(None)), 2.5, "after the first pose sample inside the "
          "success window, where the success is scored as the paper scores it, the method goes "
          "on until the object is within this of the target about the pivot axis, or past it, "
          "then stops and holds (the early stop aims there too); a deviation from the paper; "
          "null: stop on that first sample", "deg", min=0.0),
    Param("stop_within_s", float, 3.0, "the longest the method goes on after a success toward "
          "stop_within_deg; then it holds the object where it is", "s", min=0.0),
    # Once an object turns, kinetic friction is below static, and the grip that held it still
    # before it broke away no longer stops it: the hold squeezes as hard as the safety range
    # allows. Chosen on the development objects (docs/results.md, "The built-in objects: held
    # success").
    Param("hold_force_n", (float, type(None)), None, "the grip after a stop, early or on "
          "success, and during the hold check (default null: the safety range's maximum, "
          "safety.grip_force_n[1]; a number: that force, within the range)", "N", min=0.0),
)

#: Keys only a phase in ``task.phases`` may carry.
PHASE_PARAMS: tuple[Param, ...] = (
    Param("name", str, "", "a label for the phase, in events and recordings"),
)
