"""The suites prove themselves: deliberately broken drivers fail with a message that says why."""
import numpy as np
import pytest

from tacframe import GripperState, TactileFrame
from tacframe.testing import GripperContract, Harness, TactileSensorContract


class _Sensor:
    """A minimal sensor whose defects are switched on by flags."""

    def __init__(self, metres=False, backwards=False, nan_valid=False):
        self.metres, self.backwards, self.nan_valid = metres, backwards, nan_valid
        self.k = 0

    def open(self): pass
    def close(self): pass
    def zero(self): pass

    def read(self):
        g = (np.arange(20) - 9.5) * (0.0012 if self.metres else 1.2)
        xx, yy = np.meshgrid(g, g)
        pos = np.stack([xx.ravel(), yy.ravel(), np.zeros(400)], axis=1)
        d = np.zeros((400, 3))
        if self.nan_valid:
            d[5] = np.nan
        t = -self.k if self.backwards else self.k
        return TactileFrame("s", self.k, float(t), pos + d, d, np.ones(400, bool))


def _suite(driver):
    class Suite(TactileSensorContract):
        def make(self):
            def advance():
                driver.k += 1
            return Harness(driver, advance)
    return Suite()


class _FreshForever(_Sensor):
    """Makes up a new frame on every read, even with nothing behind it."""

    def read(self):
        self.k += 1
        return super().read()


def test_a_sensor_that_invents_frames_when_silent_fails():
    d = _FreshForever()

    class Suite(TactileSensorContract):
        def make(self):
            return Harness(d, lambda: None, idle=lambda: None)
    with pytest.raises(AssertionError, match="appeared while the source was silent"):
        Suite().test_a_silent_source_gives_no_fresh_frames()


def test_a_good_sensor_passes():
    s = _suite(_Sensor())
    s.test_units_are_mm()
    s.test_timestamps_never_go_backwards()
    s.test_bad_readings_are_flagged_invalid()


@pytest.mark.parametrize("flag, method, message", [
    ("metres", "test_units_are_mm", "looks like metres"),
    ("backwards", "test_timestamps_never_go_backwards", "timestamps went backwards"),
    ("nan_valid", "test_bad_readings_are_flagged_invalid", "NaN or inf are marked valid"),
])
def test_broken_sensors_fail_with_a_reason(flag, method, message):
    s = _suite(_Sensor(**{flag: True}))
    with pytest.raises(AssertionError, match=message):
        getattr(s, method)()


class _ReleasingGripper:
    """Opens on close: exactly what a gripper must never do."""

    def __init__(self):
        self.force = 0.0

    def open(self): pass
    def set_force(self, f): self.force = f
    def release(self): self.force = 0.0
    def close(self): self.release()
    def state(self): return GripperState(30.0, self.force, 0.0)


def test_a_gripper_that_releases_on_close_fails():
    g = _ReleasingGripper()

    class Suite(GripperContract):
        def make(self):
            return Harness(g, lambda: None, held_force_n=lambda: g.force)
    Suite().test_force_tracks_the_command_in_newtons()
    with pytest.raises(AssertionError, match="released on close"):
        Suite().test_the_grip_is_kept_on_close()


class _MilliNewtonGripper(_ReleasingGripper):
    def state(self): return GripperState(30.0, self.force * 1000.0, 0.0)


def test_a_gripper_in_wrong_units_fails():
    g = _MilliNewtonGripper()

    class Suite(GripperContract):
        def make(self):
            return Harness(g, lambda: None)
    with pytest.raises(AssertionError, match="is it in N"):
        Suite().test_force_tracks_the_command_in_newtons()


def test_a_gripper_without_a_clamp_fails():
    g = _ReleasingGripper()

    class Suite(GripperContract):
        def make(self):
            return Harness(g, lambda: None, held_force_n=lambda: g.force, max_force_n=20.0)
    with pytest.raises(AssertionError, match="the range is 20.0 N"):
        Suite().test_force_beyond_the_range_is_clamped()


class _SlowToFault(_ReleasingGripper):
    """Reports an injected fault a few periods late, as a device on a bus may."""

    def __init__(self, late_by=0):
        super().__init__()
        self.late_by, self.countdown = late_by, None

    def inject(self):
        self.countdown = self.late_by

    def state(self):
        fault = None
        if self.countdown is not None:
            fault = "overcurrent" if self.countdown <= 0 else None
            self.countdown -= 1
        return GripperState(30.0, self.force, 0.0, fault)


@pytest.mark.parametrize("late_by, passes", [(3, True), (10 ** 6, False)])
def test_a_fault_reported_within_a_few_periods_passes_one_never_reported_fails(late_by, passes):
    g = _SlowToFault(late_by)

    class Suite(GripperContract):
        settle_advances = 1

        def make(self):
            return Harness(g, lambda: None, fault=g.inject)
    if passes:
        Suite().test_a_device_fault_is_reported_and_the_grip_kept()
    else:
        with pytest.raises(AssertionError, match="stayed empty for 50 periods"):
            Suite().test_a_device_fault_is_reported_and_the_grip_kept()
