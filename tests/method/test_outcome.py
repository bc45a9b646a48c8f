"""The outcome tracker's turn rate: a success reached at rest, or while swinging through."""
import math

import numpy as np
import pytest

from tacframe.geometry import matrix_from_rotvec
from tacframe.interfaces import PoseSample
from tacframe.method.outcome import OutcomeTracker

PHASE = {"scenario": "air", "pivot_axis_hand": [0, 1, 0], "target_deg": 30.0,
         "success_tolerance_deg": 5.0, "slip_limit_mm": 20.0, "stall_window_s": 10.0,
         "stall_min_progress_deg": 1.0, "budget_s": 60.0}


def turned(deg):
    return matrix_from_rotvec(np.array([0.0, math.radians(deg), 0.0]))


def test_the_rate_is_the_turn_between_the_last_two_measurements():
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    assert tr.update(0.0, PoseSample(turned(0.0), 0.0)) is None and tr.rate_deg_s == 0.0
    assert tr.update(1 / 30, PoseSample(turned(2.0), 1 / 30)) is None
    assert tr.rate_deg_s == pytest.approx(60.0)
    # The same measurement read again (a source slower than the host) does not zero it.
    tr.update(2 / 30, PoseSample(turned(2.0), 1 / 30))
    assert tr.rate_deg_s == pytest.approx(60.0)
    # A swing through the target: success, at 400°/s.
    assert tr.update(3 / 30, PoseSample(turned(28.0), 2 / 30)) == "success"
    assert tr.rate_deg_s == pytest.approx(26.0 * 30)


HOLD = dict(PHASE, hold_check_s=0.5, hold_max_rate_deg_s=5.0)


def _hold(angles_deg):
    """A success at 27°, then pose samples at 30 Hz at the given angles; the HoldCheck's verdict."""
    from tacframe.method.outcome import HoldCheck
    tr = OutcomeTracker(HOLD, np.eye(3), 0.0)
    assert tr.update(0.0, PoseSample(turned(27.0), 0.0)) == "success"
    check = HoldCheck(tr, 0.0, 0.0)
    for k, a in enumerate(angles_deg, 1):
        verdict = check.update(k / 30, PoseSample(turned(a), k / 30))
        if verdict is not None:
            return verdict, check
    return None, check


def test_a_success_that_stays_at_rest_is_held():
    # The first interval, across the stop, turns 1° (30°/s): the grip catching the object.
    held, check = _hold([28.0] + [28.05] * 15)
    assert held is True and check.max_error_deg < 5.0 and check.max_rate_deg_s < 5.0


def test_a_success_that_swings_out_of_the_window_is_not_held():
    held, check = _hold([31.0, 35.5, 36.0])
    assert held is False and "left the target" in check.reason


def test_a_success_still_turning_is_not_held():
    held, check = _hold([28.0, 28.3, 28.6, 28.9])            # 9°/s after the stop
    assert held is False and "still turning" in check.reason


def test_the_check_waits_its_whole_window():
    held, check = _hold([28.0] * 10)                         # 0.33 s: not decided yet
    assert held is None and check.held is None


def _due(tr, lead=0.02, t_s=None):
    from tacframe.method.outcome import EarlyStop
    return EarlyStop(dict(HOLD, stop_lead_s=lead)).due(
        tr, tr.last_sample_s if t_s is None else t_s)


def _approach(angles_deg):
    """A tracker fed pose samples at 30 Hz at the given angles (target 30°)."""
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    for k, a in enumerate(angles_deg):
        tr.update(k / 30, PoseSample(turned(a), k / 30))
    return tr


def test_the_approach_is_the_shrinking_of_the_rotation_still_to_go():
    tr = _approach([0.0, 3.0, 9.0])
    assert tr.remaining_deg == pytest.approx(21.0) and tr.approach_deg_s == pytest.approx(180.0)
    # A target the other way: the same turn, away from it.
    away = OutcomeTracker(dict(PHASE, target_deg=-30.0), np.eye(3), 0.0)
    for k, a in enumerate([0.0, 3.0]):
        away.update(k / 30, PoseSample(turned(a), k / 30))
    assert away.remaining_deg == pytest.approx(33.0) and away.approach_deg_s < 0.0
    assert not _due(away)


def test_an_early_stop_falls_on_the_sample_from_which_the_lead_reaches_the_window():
    # 300°/s: 10° a cycle, 6° in the lead. At 14° to go the rest point is 8° out (outside the
    # window); at 8° to go it is 2° out.
    assert not _due(_approach([6.0, 16.0]))      # 14° to go
    assert _due(_approach([12.0, 22.0]))         # 8° to go
    # 450°/s, 15° a cycle: from 11° to go the lead carries it 2° past the target (the next
    # sample would be 4° past): stop.
    assert _due(_approach([4.0, 19.0]))
    # At 8°/s the rest point is the sample's own: no early stop before the window.
    assert not _due(_approach([23.0, 23.5, 23.77]))
    # Turning away: never.
    assert not _due(_approach([20.0, 19.0]))


def test_the_early_stop_counts_the_error_off_the_pivot_axis():
    """4.8° to go about the pivot and 2° of tilt off it: the error is 5.2°, still outside the
    window, and an object barely turning there is not stopped over and over."""
    tilt = matrix_from_rotvec(np.radians([2.0, 0.0, 0.0]))
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    assert tr.update(0.0, PoseSample(tilt @ turned(25.19), 0.0)) is None
    assert tr.update(1 / 30, PoseSample(tilt @ turned(25.2), 1 / 30)) is None
    assert tr.error_deg > 5.0 and tr.remaining_deg < 5.0
    assert not _due(tr, 0.067)


def test_the_early_stop_waits_for_the_object_to_come_to_rest_then_resumes():
    from tacframe.method.outcome import EarlyStop
    early = EarlyStop(dict(HOLD, stop_lead_s=0.067))
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    angles = [12.0, 22.0, 23.5, 23.6, 23.6, 23.6]      # caught at 8° to go, at rest 6.4° out
    steps = []
    for k, a in enumerate(angles):
        assert tr.update(k / 30, PoseSample(turned(a), k / 30)) is None
        steps.append(early.update(k / 30, tr))
    # Stopped at the second sample; waiting while it slows; resumed at the first sample after
    # the lead (0.067 s, just over two periods) turning slower than 5°/s.
    assert steps == [None, "stop", None, None, "resume", None]
    assert not early.waiting
    off = EarlyStop(dict(HOLD, stop_lead_s=None))
    assert off.update(1.0, _approach([12.0, 22.0])) is None


def test_an_unreliable_sample_scores_nothing():
    """An ambiguous pose (the fiducials' planar flip) that happens to lie inside the window is
    not a success, moves no rate, and the stall window runs on."""
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    assert tr.update(0.0, PoseSample(turned(10.0), 0.0)) is None
    assert tr.update(1 / 30, PoseSample(turned(29.0), 1 / 30, reliable=False)) is None
    assert tr.unreliable_samples == 1 and tr.error_deg == pytest.approx(20.0)
    assert tr.rate_deg_s == 0.0 and tr.approach_deg_s == 0.0
    assert tr.update(2 / 30, PoseSample(turned(11.0), 2 / 30)) is None
    assert tr.rate_deg_s == pytest.approx(15.0)              # 1° over the two periods
    assert tr.update(10.1, PoseSample(turned(29.0), 10.1, reliable=False)) == "stopped"


def test_a_hold_check_without_a_reliable_sample_is_not_held():
    from tacframe.method.outcome import HoldCheck
    tr = OutcomeTracker(HOLD, np.eye(3), 0.0)
    assert tr.update(0.0, PoseSample(turned(27.0), 0.0)) == "success"
    check = HoldCheck(tr, 0.0, 0.0)
    assert check.update(0.0, PoseSample(turned(27.0), 0.0)) is None       # the stop sample
    verdict = None
    for k in range(1, 17):
        verdict = check.update(k / 30, PoseSample(turned(60.0), k / 30, reliable=False))
    assert verdict is False and "no reliable pose sample" in check.reason


def test_the_early_stop_counts_the_lead_from_the_measurement():
    """A pose that arrives 50 ms after it was taken: the object has turned on meanwhile."""
    tr = _approach([6.0, 16.0])            # 14° to go at 300°/s, measured at 1/30 s
    assert not _due(tr)                    # 6° in the lead: 8° out
    assert _due(tr, t_s=1 / 30 + 0.05)     # 21° in lead and latency: past the target


def test_a_stall_says_when_its_error_lies_off_the_pivot_axis():
    """Turned to the target about the pivot axis but tilted 10° about x: the stall's reason says
    that the error is off the axis; a stall short of the target about the axis does not."""
    tilt = matrix_from_rotvec(np.radians([10.0, 0.0, 0.0]))
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    for k in range(12):
        outcome = tr.update(float(k), PoseSample(tilt @ turned(30.0), float(k)))
    assert outcome == "stopped" and tr.reason.startswith("less than 1.0° of progress in 10.0 s")
    assert "about the pivot axis (0.0° to go) but 10.0° off it" in tr.reason
    # Its record says it ended outside the window whatever turns it about the pivot axis.
    assert tr.record("0:air", 12.0, tilt @ turned(30.0), None)["off_axis_miss"] is True
    short = OutcomeTracker(PHASE, np.eye(3), 0.0)
    for k in range(12):
        outcome = short.update(float(k), PoseSample(turned(15.0), float(k)))
    assert outcome == "stopped" and "pivot" not in short.reason
    assert short.record("0:air", 12.0, turned(15.0), None)["off_axis_miss"] is False


def test_a_stall_past_the_target_says_so():
    """Turned 52° of a 30° target and at rest: the stall says it is 22° past, which the method
    does not turn back; a budget that runs out there says the same."""
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    for k in range(12):
        outcome = tr.update(float(k), PoseSample(turned(52.0), float(k)))
    assert outcome == "stopped"
    assert "turned 22.0° past the target about the pivot axis (52.0° of 30.0°)" in tr.reason
    assert "off it" not in tr.reason
    budget = OutcomeTracker(dict(PHASE, budget_s=2.0, stall_window_s=10.0), np.eye(3), 0.0)
    for k in range(4):
        outcome = budget.update(float(k), PoseSample(turned(20.0 + 16 * k), float(k)))
    assert outcome == "stopped" and budget.reason.startswith("budget of 2.0 s exhausted: turned")


def test_the_early_stop_past_the_target_says_so_once():
    """An object past the target that turns on and rests, again and again: each stop and each
    resume is an event, but the console has one line for them."""
    from tacframe.method.outcome import EarlyStop
    early = EarlyStop(dict(HOLD, stop_lead_s=0.067))
    tr = OutcomeTracker(PHASE, np.eye(3), 0.0)
    angles = [12.0, 22.0, 36.0]              # caught at 8° to go closing at 300°/s: 6° past
    angles += [36.0] * 3 + [36.5, 37.0] + [37.0] * 3 + [37.5, 38.0] + [38.0] * 3
    lines, steps = [], []
    for k, a in enumerate(angles):
        tr.update(k / 30, PoseSample(turned(a), k / 30))
        step = early.update(k / 30, tr)
        if step:
            steps.append(step)
            lines.append(early.message(step, tr))
    assert steps.count("stop") >= 3 and steps.count("resume") >= 2, steps
    said = [line for line in lines if line]
    assert said[0].startswith("early stop: ") and "from the target, closing at" in said[0]
    assert len(said) == 2 and "past the target about the pivot axis" in said[1], lines


GOING_ON = dict(HOLD, stop_within_deg=2.5, stop_within_s=3.0)


def _going_on(angles_deg, phase=GOING_ON, slip_mm=None):
    """A tracker fed pose samples at 30 Hz at the given angles (target 30°); its last verdict."""
    tr = OutcomeTracker(phase, np.eye(3), 0.0)
    verdict = None
    for k, a in enumerate(angles_deg):
        slip = None if slip_mm is None else slip_mm[k]
        verdict = tr.update(k / 30, PoseSample(turned(a), k / 30, slip_mm=slip))
        if verdict is not None:
            return verdict, tr, k
    return verdict, tr, None


def test_the_paper_stops_on_the_first_sample_inside_the_window():
    verdict, tr, k = _going_on([20.0, 25.005, 26.0], dict(GOING_ON, stop_within_deg=None))
    assert (verdict, k) == ("success", 1) and tr.went_on is None
    assert tr.reason == "error 4.99° < 5.0°"


def test_after_the_success_the_method_goes_on_to_within_stop_within_of_the_target():
    verdict, tr, k = _going_on([20.0, 25.005, 26.0, 27.0, 27.6, 28.0])
    # Scored at the first sample inside the window, as the paper scores it; the phase ends
    # once 2.4° are left to go.
    assert (verdict, k) == ("success", 4)
    assert tr.reason == "error 4.99° < 5.0°" and tr.failure_modes == []
    assert tr.went_on["kept"] and tr.went_on["s"] == pytest.approx(3 / 30)
    assert "within 2.5° of the target" in tr.went_on["reason"]
    # Past the target ends it too: going on can only turn the object further away.
    verdict, tr, k = _going_on([20.0, 25.005, 33.0])
    assert (verdict, k) == ("success", 2) and "-3.00° to go" in tr.went_on["reason"]


def test_going_on_ends_after_stop_within_s_where_the_object_is():
    verdict, tr, k = _going_on([20.0, 25.5] + [26.0] * 100)
    assert verdict == "success" and k == 1 + 90            # 3 s after the success
    assert tr.went_on["kept"] and "4.00° short of the target" in tr.went_on["reason"]


def test_an_object_dropped_while_going_on_keeps_the_success_but_no_hold():
    verdict, tr, k = _going_on([20.0, 25.5, 26.0, 26.5], slip_mm=[0.0, 1.0, 5.0, 25.0])
    assert (verdict, k) == ("success", 3) and tr.reason == "error 4.50° < 5.0°"
    assert not tr.went_on["kept"] and tr.went_on["reason"].startswith("slipped: dropped")
    # A drop the grasp monitor finds, likewise.
    verdict, tr, k = _going_on([20.0, 25.5, 26.0])
    assert verdict is None
    assert tr.dropped("a pad lost its load") == "success"
    assert not tr.went_on["kept"] and "a pad lost its load" in tr.went_on["reason"]


def test_after_the_success_the_early_stop_aims_at_stop_within():
    from tacframe.method.outcome import EarlyStop
    early = EarlyStop(dict(GOING_ON, stop_lead_s=0.067))
    # 4.5° to go at 15°/s: the rest point, 3.5° from the target, is inside the window but
    # short of the aim.
    _, tr, _ = _going_on([25.0, 25.5])
    assert tr.scored is not None and tr.outcome is None
    assert not early.due(tr, tr.last_sample_s)
    # At 45°/s it is 1.5° from the target: stop.
    _, tr, _ = _going_on([24.0, 25.5])
    assert early.due(tr, tr.last_sample_s)
