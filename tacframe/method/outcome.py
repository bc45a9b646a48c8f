"""Outcomes (METHOD.md "Outcomes"): success, SL (slipped), ST (stopped).

The pose source decides only when to stop and how the episode is scored; nothing here reaches the
controller. The orientation error is the whole rotation between the object's orientation in the
hand and the target one, R_HO* = R(a_H, target) R_HO(0): the object must turn about the pivot
axis and not otherwise.

ST is either no progress (the error improved by less than ``stall_min_progress_deg`` over
``stall_window_s``) or the phase's ``budget_s`` running out. An insert phase is scored on depth
instead: success once the object has moved ``insert_depth_mm`` along ``insert_direction``
(from the pose source's position), ST below 1 mm of progress per stall window.

A sample its source marks unreliable (``PoseSample.reliable``: the fiducials' ambiguous pose,
docs/camera.md) is no measurement: it scores nothing and moves no rate, and only the stall
window and the budget go on running; a hold check that sees no reliable sample is not held.

SL ends the phase at once; when the object had also not rotated by ``stall_min_progress_deg``
by then, both modes are reported (the paper's "ST&SL"). A drop (the grasp monitor finds a pad or
the gripper without load: grasp_monitor.py) is SL too, with a reason that says dropped.

**Held** (:class:`HoldCheck`, beside the paper's score): after a success the grip returns to
holding and the arm stands still; the phase is held when, for ``hold_check_s``, every pose sample
is within ``success_tolerance_deg`` of the target (an insert phase: stays inserted) and the turn
rate between consecutive samples stays below ``hold_max_rate_deg_s``. The rate across the stop
itself (the last sample of the method and the first of the hold) is not counted: it is the
method's last motion, and the hold is what follows it.

**The early stop** (:class:`EarlyStop`, ``task.stop_lead_s``, a deviation from the paper): the
host stops the method one lead before the object, at its measured turn rate, would reach the
success window, and lets it go on if the object comes to rest outside it. The pose still only
decides when the method stops; the controller never sees it.

**Going on after the success** (``task.stop_within_deg``, a deviation from the paper): the
success is scored on the first sample inside the window, as the paper scores it, and everything
up to that sample is the paper's episode; the method then goes on, the early stop aiming at the
new bound, until the object is within ``stop_within_deg`` of the target about the pivot axis
(or past it), or for at most ``stop_within_s``; the hold check follows from there. An object
that slips or is dropped while the method goes on keeps its success, the paper's score, and is
not held (``went_on`` in the phase's record says how going on ended).
"""
from __future__ import annotations

import math

import numpy as np

from tacframe.errors import DriverError
from tacframe.geometry import angle_deg, matrix_from_rotvec, norm, rotvec_from_matrix
from tacframe.interfaces import PoseSample


class OutcomeTracker:
    def __init__(self, phase: dict, R_HO_start: np.ndarray, t_start_s: float,
                 slip_start_mm: float = 0.0, position_start_m: np.ndarray | None = None):
        self.p = phase
        self.inserting = phase["scenario"] == "insert"
        if self.inserting:
            if position_start_m is None:
                raise DriverError("an insert phase needs a pose source that measures the "
                                  "object's position (PoseSample.position_m)")
            d = np.asarray(phase["insert_direction"], dtype=float)
            self.insert_dir = d / norm(d)
            self.position_start = np.asarray(position_start_m, dtype=float)
        self.inserted_mm = 0.0
        self._ref_inserted = 0.0
        axis = np.asarray(phase["pivot_axis_hand"], dtype=float)
        self.axis = axis / norm(axis)
        self.target = matrix_from_rotvec(self.axis * math.radians(phase["target_deg"])) @ R_HO_start
        self.R_start = R_HO_start
        self.t_start = t_start_s
        self.slip_start = slip_start_mm
        self.error_deg = self._error(R_HO_start)
        self.initial_error_deg = self.error_deg
        self._ref_error, self._t_ref = self.error_deg, t_start_s
        self.max_slip_mm = 0.0
        # The in-hand turn rate between the last two measurements (deg/s): whether a success
        # was reached at rest or while the object swung through the target.
        self.rate_deg_s = 0.0
        self._last = (-math.inf, R_HO_start)
        # The rotation still to go about the pivot axis, in the target's sense, and how fast it
        # shrinks between the last two measurements (deg, deg/s): what an early stop predicts from.
        self._sense = 1.0 if phase["target_deg"] >= 0 else -1.0
        self.remaining_deg = abs(phase["target_deg"])
        self.off_axis_deg = 0.0             # the rest of the error, about the other axes
        self.approach_deg_s = 0.0
        # Going on after the success (``stop_within_deg``; None: the phase ends on the first
        # sample inside the window): when and why the success was scored, and how going on ended.
        self.aim_deg = phase.get("stop_within_deg")
        self.aim_s = phase.get("stop_within_s")
        self.scored: tuple[float, str] | None = None
        self.went_on: dict | None = None
        self._t_now = t_start_s
        self.outcome: str | None = None
        self.reason = ""
        self.failure_modes: list[str] = []
        self.unreliable_samples = 0         # samples the source marked unreliable: not scored

    @property
    def last_sample_s(self) -> float:
        """The timestamp of the last measurement scored (-inf before the first)."""
        return self._last[0]

    def _error(self, R_HO: np.ndarray) -> float:
        """The angle of R_HO R_HO*^T: acos((trace - 1) / 2), the trace of a product of two
        rotations being the sum of their elementwise product."""
        c = (float(np.einsum("ij,ij->", R_HO, self.target)) - 1.0) / 2.0
        return math.degrees(math.acos(min(1.0, max(-1.0, c))))

    def rotation_deg(self, R_HO: np.ndarray) -> float:
        """The signed in-hand rotation about the pivot axis since the phase started."""
        return math.degrees(float(np.dot(rotvec_from_matrix(R_HO @ self.R_start.T), self.axis)))

    def update(self, t_s: float, sample: PoseSample) -> str | None:
        """Score one pose sample; returns the outcome once the phase has ended, else None."""
        if self.outcome is not None:
            return self.outcome
        self._t_now = t_s
        if not sample.reliable:  # an ambiguous pose (docs/camera.md): no measurement of the object
            self.unreliable_samples += 1
            return self._out_of_time(t_s)
        p = self.p
        self.error_deg = self._error(sample.rotation)
        t_last, R_last = self._last
        if sample.timestamp_s > t_last:     # a new measurement, not the last one again
            dt = sample.timestamp_s - t_last
            self.rate_deg_s = angle_deg(R_last, sample.rotation) / dt
            self._last = (sample.timestamp_s, sample.rotation)
            w = rotvec_from_matrix(self.target @ sample.rotation.T)   # still to go, hand frame
            along = float(np.dot(w, self.axis))
            remaining = self._sense * math.degrees(along)
            self.off_axis_deg = math.degrees(norm(w - along * self.axis))
            self.approach_deg_s = (self.remaining_deg - remaining) / dt
            self.remaining_deg = remaining
        if sample.slip_mm is not None:
            self.max_slip_mm = max(self.max_slip_mm, sample.slip_mm - self.slip_start)
        if self.inserting:
            if sample.position_m is not None:
                self.inserted_mm = 1000.0 * float(
                    (np.asarray(sample.position_m) - self.position_start) @ self.insert_dir)
            if self.inserted_mm >= p["insert_depth_mm"]:
                return self._end("success", f"inserted {self.inserted_mm:.1f} mm >= "
                                 f"{p['insert_depth_mm']} mm", [])
        elif self.error_deg < (tol := p["success_tolerance_deg"]):
            if self.scored is None:
                self.scored = (t_s, f"error {_below(self.error_deg, tol)}° < {tol}°")
            if self.aim_deg is None:
                return self._end("success", self.scored[1], [])
            if self.remaining_deg <= self.aim_deg:
                return self._end("success", f"within {self.aim_deg}° of the target about the "
                                 f"pivot axis ({self.remaining_deg:+.2f}° to go)", [])
        if self.max_slip_mm > p["slip_limit_mm"]:
            modes = ["SL"]
            if (self.inserted_mm < 1.0 if self.inserting else
                    self.initial_error_deg - self.error_deg < p["stall_min_progress_deg"]):
                modes = ["ST", "SL"]
            return self._end("slipped", f"dropped: it slid {self.max_slip_mm:.1f} mm out of "
                             f"the grasp (> {p['slip_limit_mm']} mm)", modes)
        if self.inserting:      # progress is depth: 1 mm per stall window
            if self.inserted_mm > self._ref_inserted + 1.0:
                self._ref_inserted, self._t_ref = self.inserted_mm, t_s
        elif self.error_deg < self._ref_error - p["stall_min_progress_deg"]:
            self._ref_error, self._t_ref = self.error_deg, t_s
        return self._out_of_time(t_s)

    def _out_of_time(self, t_s: float) -> str | None:
        """ST once the stall window has passed without progress, or the budget is spent; after a
        success, the end of going on toward the target once ``stop_within_s`` has passed."""
        p = self.p
        if self.scored is not None and t_s - self.scored[0] >= self.aim_s:
            return self._end("success", f"{self.remaining_deg:.2f}° short of the target about "
                             f"the pivot axis after {self.aim_s} s", [])
        if t_s - self._t_ref > p["stall_window_s"]:
            if self.inserting:
                return self._end("stopped", f"less than 1 mm of insertion in "
                                 f"{p['stall_window_s']} s (at {self.inserted_mm:.1f} mm)", ["ST"])
            return self._end("stopped", f"less than {p['stall_min_progress_deg']}° of progress "
                             f"in {p['stall_window_s']} s{self._stall_note()}", ["ST"])
        if t_s - self.t_start > p["budget_s"]:
            return self._end("stopped", f"budget of {p['budget_s']} s exhausted"
                             f"{self._stall_note()}", ["ST"])
        return None

    def _stall_note(self) -> str:
        """Where a stalled object stands, where the error alone does not say it: turned to the
        target about the pivot axis but off it about the other axes, which a pivot cannot turn;
        or turned past the target, which the method, turning one way, does not undo."""
        if self.inserting:
            return ""
        tol = self.p["success_tolerance_deg"]
        off = (f"{self.off_axis_deg:.1f}° off it about the other axes, which a pivot does not "
               f"turn")
        if self.remaining_deg <= -tol:
            turned = abs(self.p["target_deg"]) - self.remaining_deg
            return (f": turned {-self.remaining_deg:.1f}° past the target about the pivot axis "
                    f"({turned:.1f}° of {abs(self.p['target_deg']):.1f}°), which the method "
                    f"does not turn back" + (f", and {off}" if self.off_axis_deg >= tol else ""))
        if abs(self.remaining_deg) >= tol:
            return ""
        return (f": turned to the target about the pivot axis ({self.remaining_deg:.1f}° to go) "
                f"but {off}")

    def dropped(self, why: str) -> str:
        """End the phase as slipped: the object has left the pads (``why``: what showed it)."""
        modes = ["SL"]
        if not self.inserting and (self.initial_error_deg - self.error_deg
                                   < self.p["stall_min_progress_deg"]):
            modes = ["ST", "SL"]
        return self._end("slipped", f"dropped: {why}", modes)

    def sensors_lost(self, why: str, held: str) -> str:
        """End the phase as stopped: the tactile sensors show the object gone (``why``) while
        the world knows the pads still hold it (``held``), so the method has nothing to act on
        and the object is not dropped."""
        return self._end("stopped", f"the tactile sensors lost the contact: {why}; {held}",
                         ["ST"])

    @property
    def holds_after(self) -> bool:
        """Whether the object is still in the hand for the hold check: not when it slipped or
        was dropped while the method went on after the success."""
        return self.went_on is None or self.went_on["kept"]

    def record(self, name: str, end_s: float, R_HO: np.ndarray, hold: HoldCheck | None) -> dict:
        """The phase's entry in the episode's record, ended at ``end_s`` with the object at
        ``R_HO`` (the last sample's), after ``hold`` (None: no hold check ran)."""
        went_on = self.went_on
        return {
            "name": name, "outcome": self.outcome, "reason": self.reason,
            "final_error_deg": self.error_deg, "end_s": end_s,
            "rotation_deg": round(self.rotation_deg(R_HO), 4),
            "final_off_axis_deg": round(self.off_axis_deg, 4),
            # Outside the window whatever turns it about the pivot axis (the stalls a pivot's
            # axis leaves off the target; the object bench counts them).
            "off_axis_miss": (not self.inserting
                              and self.off_axis_deg >= self.p["success_tolerance_deg"]),
            "final_rate_deg_s": round(self.rate_deg_s, 2),
            "held": bool(hold and hold.held),
            **({"held_reason": hold.reason, "hold_max_error_deg": round(hold.max_error_deg, 3),
                "hold_max_rate_deg_s": round(hold.max_rate_deg_s, 2)} if hold else {}),
            **({"went_on": {k: went_on[k] for k in ("s", "reason")}} if went_on else {}),
            **({"held_reason": f"going on toward the target after the success: "
                               f"{went_on['reason']}"} if not self.holds_after else {}),
            **({"inserted_mm": round(self.inserted_mm, 3)} if self.inserting else {})}

    def _end(self, outcome: str, reason: str, modes: list[str]) -> str:
        """End the phase. After a success the method went on (``stop_within_deg``), the outcome
        is the success, scored as the paper scores it, and ``went_on`` says how going on ended:
        ``kept`` unless the object slipped or was dropped, which no hold then follows."""
        if self.scored is not None:
            if self._t_now > self.scored[0]:
                self.went_on = {"s": round(self._t_now - self.scored[0], 6),
                                "reason": reason if outcome == "success" else
                                f"{outcome}: {reason}", "kept": outcome != "slipped"}
            outcome, reason, modes = "success", self.scored[1], []
        self.outcome, self.reason, self.failure_modes = outcome, reason, modes
        return outcome


def _below(value: float, limit: float) -> str:
    """``value`` (< ``limit``) to two decimals, cut rather than rounded where rounding would
    reach the limit: 4.997 is "4.99", not "5.00"."""
    text = f"{value:.2f}"
    return text if float(text) < limit else f"{math.floor(value * 100) / 100:.2f}"


def rest_point_deg(remaining_deg: float, approach_deg_s: float, lead_s: float) -> float:
    """The rotation still to go where an object turning toward its target at ``approach_deg_s``
    comes to rest if the grip is raised now and it keeps turning for ``lead_s``: r - ω t_lead
    (negative: past the target)."""
    return remaining_deg - approach_deg_s * lead_s


class EarlyStop:
    """The early stop (``task.stop_lead_s``; off when it is None): feed it the tracker after each
    pose sample. It says when the method should stop, one lead before the object would reach the
    success window (after the success, going on: ``stop_within_deg`` of the target), and when it
    should go on: once the object has had the lead to come to rest and turns slower than
    ``hold_max_rate_deg_s``, or ``hold_check_s`` has passed, short of where it aims (there the
    tracker has ended the phase)."""

    def __init__(self, phase: dict):
        self.lead_s = phase["stop_lead_s"]
        self.max_rate = phase["hold_max_rate_deg_s"]
        self.max_wait_s = phase["hold_check_s"]
        self.since_s: float | None = None
        self._past_said = False

    @property
    def waiting(self) -> bool:
        return self.since_s is not None

    def due(self, tr: OutcomeTracker, t_s: float) -> bool:
        """Whether the object, turning toward the target, would reach the success window within
        the lead, or pass the target (the error at :func:`rest_point_deg`, with the off-axis part
        as it is, below ``success_tolerance_deg``; or the rest point past the target); after the
        success, whether the rest point is within ``stop_within_deg`` of the target about the
        pivot axis. The lead counts from the last measurement: a pose source's latency adds to
        it."""
        if tr.inserting or tr.approach_deg_s <= 0.0 or tr.outcome is not None:
            return False
        lead_s = self.lead_s + max(0.0, t_s - tr.last_sample_s)
        rest = rest_point_deg(tr.remaining_deg, tr.approach_deg_s, lead_s)
        if tr.scored is not None:     # going on after the success: toward stop_within_deg
            return rest <= tr.aim_deg
        return rest < 0.0 or math.hypot(rest, tr.off_axis_deg) < tr.p["success_tolerance_deg"]

    def message(self, step: str, tr: OutcomeTracker) -> str | None:
        """The console's line for a "stop" or "resume" of :meth:`update`. An object past the
        target, which the method does not turn back, stops it and lets it go on each time it
        turns on and comes to rest again: one line says so, and the repeats say nothing."""
        if tr.remaining_deg < 0.0:
            if self._past_said:
                return None
            self._past_said = True
            return (f"early stop: {-tr.remaining_deg:.2f}° past the target about the pivot "
                    f"axis (error {tr.error_deg:.2f}°); from here the method stops whenever the "
                    f"object turns on and goes on once it rests, without a line each time")
        if step == "stop":
            return (f"early stop: {tr.error_deg:.2f}° from the target, closing at "
                    f"{tr.approach_deg_s:.0f}°/s")
        return f"resumed {tr.error_deg:.2f}° from the target"

    def update(self, t_s: float, tr: OutcomeTracker) -> str | None:
        """"stop" when the method should stop now, "resume" when it should go on, else None."""
        if self.lead_s is None or tr.outcome is not None:
            return None
        if self.since_s is None:
            if self.due(tr, t_s):
                self.since_s = t_s
                return "stop"
        elif t_s - self.since_s >= self.lead_s and (tr.rate_deg_s < self.max_rate
                                                    or t_s - self.since_s >= self.max_wait_s):
            self.since_s = None
            return "resume"
        return None


class HoldCheck:
    """Whether a success is held (module docstring): feed it the pose samples after the stop."""

    def __init__(self, tracker: OutcomeTracker, t_stop_s: float, t_sample_s: float):
        """``t_stop_s``: when the phase stopped; ``t_sample_s``: the stop sample's timestamp."""
        p = tracker.p
        self.tracker = tracker
        self.t_end_s = t_stop_s + p["hold_check_s"]
        self.max_rate = p["hold_max_rate_deg_s"]
        self.tol = p["success_tolerance_deg"]
        self._last: tuple[float, np.ndarray] | None = None   # the first sample after the stop
        self._stop_sample_t = t_sample_s
        self.max_error_deg = tracker.error_deg
        self.max_rate_deg_s = 0.0
        self.reliable_samples = 0
        self.held: bool | None = None if p["hold_check_s"] > 0 else True
        self.reason = ""

    def update(self, t_s: float, sample: PoseSample) -> bool | None:
        """True or False once decided, else None."""
        if self.held is not None:
            return self.held
        tr = self.tracker
        if not sample.reliable:
            if t_s >= self.t_end_s - 1e-9:
                return self._end_of_window()
            return None
        if sample.timestamp_s > self._stop_sample_t:
            self.reliable_samples += 1
        if tr.inserting:
            if sample.position_m is not None:
                tr.inserted_mm = 1000.0 * float(
                    (np.asarray(sample.position_m) - tr.position_start) @ tr.insert_dir)
            if tr.inserted_mm < tr.p["insert_depth_mm"]:
                return self._decide(False, f"backed out to {tr.inserted_mm:.1f} mm")
        else:
            err = tr._error(sample.rotation)
            self.max_error_deg = max(self.max_error_deg, err)
            if err >= self.tol:
                return self._decide(False, f"left the target: error {err:.2f}° >= {self.tol}°")
        if sample.timestamp_s > self._stop_sample_t:
            if self._last is not None and sample.timestamp_s > self._last[0]:
                rate = angle_deg(self._last[1], sample.rotation) / (sample.timestamp_s
                                                                   - self._last[0])
                self.max_rate_deg_s = max(self.max_rate_deg_s, rate)
                if rate >= self.max_rate:
                    return self._decide(False, f"still turning at {rate:.1f}°/s >= "
                                               f"{self.max_rate}°/s")
            if self._last is None or sample.timestamp_s > self._last[0]:
                self._last = (sample.timestamp_s, sample.rotation)
        if t_s >= self.t_end_s - 1e-9:
            return self._end_of_window()
        return None

    def _end_of_window(self) -> bool:
        if not self.reliable_samples:
            return self._decide(False, "no reliable pose sample during the hold check")
        return self._decide(True, f"within {self.tol}° and below {self.max_rate}°/s for "
                                  f"{self.tracker.p['hold_check_s']} s")

    def _decide(self, held: bool, reason: str) -> bool:
        self.held, self.reason = held, reason
        return held
