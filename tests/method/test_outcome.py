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
