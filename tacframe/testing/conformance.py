"""Conformance suites: what every driver of a kind must do, checked the same way for all.

An author subclasses a contract as a pytest test class and implements ``make()``, returning a
:class:`Harness`: the driver (not yet opened), a way to make time pass (``advance``), and, where
a contract needs it, a way to look at the device from outside (``held_force_n``). Every check
fails with a message that says what is wrong.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from tacframe.interfaces import Arm, Gripper, PoseSource, TactileSensor


@dataclass
class Harness:
    driver: Any
    advance: Callable[[], None]                    # let one sensor period pass / send a frame
    cleanup: Callable[[], None] = lambda: None
    held_force_n: Callable[[], float] | None = None   # the grip force, measured from outside
    idle: Callable[[], None] | None = None     # let time pass with the source silent (stale)
    fault: Callable[[], None] | None = None    # make the device fail (e.g. overcurrent)
    max_force_n: float | None = None           # the most the driver may ever apply
    extras: dict = field(default_factory=dict)


class _Contract:
    def make(self) -> Harness:  # pragma: no cover - the author's part
        raise NotImplementedError(f"{type(self).__name__}.make() must return a Harness with your "
                                  "driver: see docs/plugins.md")

    def _opened(self) -> Harness:
        h = self.make()
        h.driver.open()
        return h

    @staticmethod
    def _read_new(h: Harness, n: int, key, what: str) -> list:
        """n new readings (``key`` tells one from the last), over up to 50 advances each: a
        source with its own thread may take a few periods to publish its first one."""
        out = []
        for _ in range(n * 50):
            h.advance()
            r = h.driver.read()
            if r is not None and (not out or key(r) != key(out[-1])):
                out.append(r)
                if len(out) == n:
                    break
        assert len(out) == n, f"read() gave {len(out)} new {what} in {n * 50} advances, not {n}"
        return out

    @staticmethod
    def _close(h: Harness) -> None:
        try:
            h.driver.close()
        finally:
            h.cleanup()


class TactileSensorContract(_Contract):
    """Frames in mm in the sensor frame, fixed marker order, validity, monotonic time."""

    frames = 5
    max_abs_displacement_mm = 20.0

    def _read(self, h: Harness, n: int) -> list:
        return self._read_new(h, n, lambda f: f.frame_index, "frames")

    def test_implements_the_interface(self):
        h = self.make()
        try:
            assert isinstance(h.driver, TactileSensor), \
                f"{type(h.driver).__name__} lacks TactileSensor's open/close/read/zero"
        finally:
            h.cleanup()

    def test_frames_have_consistent_shapes_and_types(self):
        h = self._opened()
        try:
            for f in self._read(h, self.frames):
                n = f.marker_count
                assert n > 0, "a frame with no markers"
                assert f.positions_mm.shape == (n, 3) and f.displacements_mm.shape == (n, 3), \
                    f"positions {f.positions_mm.shape} and displacements {f.displacements_mm.shape} must be ({n}, 3)"
                assert f.valid.shape == (n,) and f.valid.dtype == bool, "valid must be a bool (N,) mask"
                for name in ("forces_n", "normals"):
                    a = getattr(f, name)
                    assert a is None or a.shape == (n, 3), f"{name} must be None or ({n}, 3)"
        finally:
            self._close(h)

    def test_units_are_mm(self):
        h = self._opened()
        try:
            f = self._read(h, 1)[0]
            pos = f.positions_mm[f.valid]
            span = float(np.nanmax(pos[:, :2]) - np.nanmin(pos[:, :2])) if len(pos) else 0.0
            assert span > 0.5, (f"the markers span {span:g} across the pad: that looks like metres, "
                                "positions must be in mm")
            d = np.abs(f.displacements_mm[f.valid])
            assert not len(d) or np.nanmax(d) < self.max_abs_displacement_mm, \
                f"displacements up to {np.nanmax(d):g}: not mm, or not displacements from a reference"
        finally:
            self._close(h)

    def test_timestamps_never_go_backwards(self):
        h = self._opened()
        try:
            frames = self._read(h, self.frames)
            t = [f.timestamp_s for f in frames]
            assert all(b >= a for a, b in zip(t, t[1:])), f"timestamps went backwards: {t}"
            assert all(math.isfinite(x) for x in t), f"non-finite timestamps: {t}"
        finally:
            self._close(h)

    def test_bad_readings_are_flagged_invalid(self):
        h = self._opened()
        try:
            for f in self._read(h, self.frames):
                bad = ~np.isfinite(f.displacements_mm).all(axis=1) | ~np.isfinite(f.positions_mm).all(axis=1)
                assert not (bad & f.valid).any(), \
                    f"{int((bad & f.valid).sum())} markers with NaN or inf are marked valid"
        finally:
            self._close(h)

    def test_a_silent_source_gives_no_fresh_frames(self):
        """Stale data must never look fresh: with the source silent, the frame index stands."""
        h = self.make()
        if h.idle is None:
            h.cleanup()
            import pytest
            pytest.skip("this harness offers no idle() (a source that can go silent)")
        h.driver.open()
        try:
            last = self._read(h, 1)[0]
            for _ in range(5):
                h.idle()
            f = h.driver.read()
            assert f is None or f.frame_index == last.frame_index, \
                f"frame {f.frame_index} appeared while the source was silent (after {last.frame_index})"
        finally:
            self._close(h)

    def test_open_close_reopen(self):
        h = self._opened()
        self._read(h, 1)
        h.driver.close()
        h.driver.open()
        try:
            self._read(h, 1)
        finally:
            self._close(h)


class GripperContract(_Contract):
    """Force in N that tracks the command; opening in mm; the grip kept on close."""

    force_n = 5.0
    tolerance = 0.1              # relative force tracking after settle_advances
    settle_advances = 15

    def _settle(self, h: Harness) -> None:
        for _ in range(self.settle_advances):
            h.advance()

    def test_implements_the_interface(self):
        h = self.make()
        try:
            assert isinstance(h.driver, Gripper), \
                f"{type(h.driver).__name__} lacks Gripper's open/close/set_force/state/release"
        finally:
            h.cleanup()

    def test_force_tracks_the_command_in_newtons(self):
        h = self._opened()
        try:
            h.driver.set_force(self.force_n)
            self._settle(h)
            s = h.driver.state()
            assert s.fault is None, f"a fault with no reason to: {s.fault}"
            assert abs(s.force_n - self.force_n) <= self.tolerance * self.force_n, \
                f"commanded {self.force_n} N, measured {s.force_n} N (is it in N?)"
            assert 0.0 <= s.opening_mm < 400.0, f"opening {s.opening_mm}: it must be in mm"
            assert math.isfinite(s.timestamp_s)
        finally:
            self._close(h)

    def test_a_device_fault_is_reported_and_the_grip_kept(self):
        h = self.make()
        if h.fault is None:
            h.cleanup()
            import pytest
            pytest.skip("this harness offers no fault() to inject a device fault")
        h.driver.open()
        try:
            h.driver.set_force(self.force_n)
            self._settle(h)
            h.fault()
            for _ in range(50):       # a device on a bus reports it within a few periods
                h.advance()
                s = h.driver.state()
                if s.fault:
                    break
            assert s.fault, "the device failed and state().fault stayed empty for 50 periods"
            if h.held_force_n is not None:
                assert h.held_force_n() >= (1 - self.tolerance) * self.force_n, \
                    "the grip was let go on a fault"
        finally:
            self._close(h)

    def test_force_beyond_the_range_is_clamped(self):
        h = self.make()
        if h.max_force_n is None or h.held_force_n is None:
            h.cleanup()
            import pytest
            pytest.skip("this harness declares no max_force_n / held_force_n")
        h.driver.open()
        try:
            h.driver.set_force(10 * h.max_force_n)
            self._settle(h)
            held = h.held_force_n()
            assert held <= (1 + self.tolerance) * h.max_force_n, \
                f"{held:.1f} N applied for a {10 * h.max_force_n:g} N command: the range is {h.max_force_n} N"
        finally:
            self._close(h)

    def test_the_grip_is_kept_on_close(self):
        h = self._opened()
        h.driver.set_force(self.force_n)
        self._settle(h)
        h.driver.close()
        try:
            if h.held_force_n is not None:
                self._settle(h)
                held = h.held_force_n()
                assert held >= (1 - self.tolerance) * self.force_n, \
                    f"the grip was released on close: {held:.2f} N held of {self.force_n} N"
        finally:
            h.cleanup()


class ArmContract(_Contract):
    """Small world-frame moves land; rotations are world-frame RPY; stop() holds the pose."""

    translate_tol_m = 5e-4
    rotate_tol_deg = 0.5
    settle_advances = 15

    def _settle(self, h):
        for _ in range(self.settle_advances):
            h.advance()

    def test_implements_the_interface(self):
        h = self.make()
        try:
            assert isinstance(h.driver, Arm), f"{type(h.driver).__name__} lacks the Arm methods"
        finally:
            h.cleanup()

    def test_pose_is_in_metres_with_a_rotation_matrix(self):
        h = self._opened()
        try:
            p = h.driver.pose()
            assert p.position_m.shape == (3,) and np.abs(p.position_m).max() < 5.0, \
                f"position {p.position_m}: it must be in m"
            R = p.rotation
            assert R.shape == (3, 3) and np.allclose(R @ R.T, np.eye(3), atol=1e-6), \
                "rotation must be an orthonormal 3x3 matrix"
        finally:
            self._close(h)

    def test_a_5_mm_translate_lands(self):
        h = self._opened()
        try:
            p0 = h.driver.pose().position_m
            h.driver.translate(np.array([0.005, 0.0, 0.0]), 0.02)
            self._settle(h)
            err = np.linalg.norm(h.driver.pose().position_m - p0 - [0.005, 0, 0])
            assert err < self.translate_tol_m, f"a 5 mm move missed by {err * 1000:.2f} mm"
        finally:
            self._close(h)

    def test_3_degree_rotations_about_each_world_axis(self):
        from tacframe.geometry import rotvec_from_matrix
        h = self._opened()
        try:
            for axis in range(3):
                before = h.driver.pose().rotation
                rpy = np.zeros(3)
                rpy[2 - axis] = math.radians(3.0)      # [θ1 about Z, θ2 about Y, θ3 about X]
                h.driver.rotate(rpy)
                self._settle(h)
                got = np.degrees(rotvec_from_matrix(h.driver.pose().rotation @ before.T))
                want = np.zeros(3)
                want[axis] = 3.0
                assert np.abs(got - want).max() < self.rotate_tol_deg, \
                    f"3° about world axis {'xyz'[axis]} came out as {np.round(got, 2)}°"
        finally:
            self._close(h)

    def test_over_limit_commands_are_clamped(self):
        """Needs ``extras``: ``period_s`` (what one advance() lasts), ``max_speed_m_s`` and
        ``max_angular_speed_deg_s`` (the driver's configured limits)."""
        from tacframe.geometry import rotvec_from_matrix
        h = self.make()
        need = ("period_s", "max_speed_m_s", "max_angular_speed_deg_s")
        if any(k not in h.extras for k in need):
            h.cleanup()
            import pytest
            pytest.skip(f"the harness gives no extras {need}")
        h.driver.open()
        try:
            advances = 3
            dt = advances * h.extras["period_s"]
            p0 = h.driver.pose().position_m
            h.driver.translate(np.array([0.0, 0.0, 0.2]), 100.0)       # 100 m/s asked
            for _ in range(advances):
                h.advance()
            moved = np.linalg.norm(h.driver.pose().position_m - p0)
            allowed = h.extras["max_speed_m_s"] * dt * 1.1 + 1e-4
            assert moved <= allowed, (f"asked 100 m/s, moved {moved * 1000:.1f} mm in {dt:.3f} s: "
                                      f"over the {h.extras['max_speed_m_s']} m/s limit")
            h.driver.stop()
            self._settle(h)
            before = h.driver.pose().rotation
            h.driver.rotate(np.array([math.radians(60.0), 0.0, 0.0]))
            for _ in range(advances):
                h.advance()
            turned = math.degrees(np.linalg.norm(
                rotvec_from_matrix(h.driver.pose().rotation @ before.T)))
            allowed_deg = h.extras["max_angular_speed_deg_s"] * dt * 1.1 + 0.05
            assert turned <= allowed_deg, (f"a 60° rotation turned {turned:.1f}° in {dt:.3f} s: "
                                           f"over the {h.extras['max_angular_speed_deg_s']} deg/s "
                                           "limit")
        finally:
            self._close(h)

    def test_stop_holds_the_pose(self):
        h = self._opened()
        try:
            h.driver.translate(np.array([0.0, 0.0, 0.05]), 0.01)
            h.advance()
            h.driver.stop()
            held = h.driver.pose().position_m
            self._settle(h)
            drift = np.linalg.norm(h.driver.pose().position_m - held)
            assert drift < 2e-3, f"the arm moved {drift * 1000:.1f} mm after stop()"
        finally:
            self._close(h)


class PoseSourceContract(_Contract):
    """A rotation matrix R_HO with timestamps that never go backwards."""

    samples = 5

    def test_implements_the_interface(self):
        h = self.make()
        try:
            assert isinstance(h.driver, PoseSource), f"{type(h.driver).__name__} lacks read()"
        finally:
            h.cleanup()

    def _read(self, h: Harness, n: int) -> list:
        return self._read_new(h, n, id, "samples")      # a new sample is a new object

    def test_samples_are_rotations_in_order(self):
        h = self._opened()
        try:
            t = []
            for s in self._read(h, self.samples):
                R = s.rotation
                assert R.shape == (3, 3) and np.allclose(R @ R.T, np.eye(3), atol=1e-6) and \
                    np.linalg.det(R) > 0, "rotation must be a proper rotation matrix"
                t.append(s.timestamp_s)
            assert all(b >= a for a, b in zip(t, t[1:])), f"timestamps went backwards: {t}"
        finally:
            self._close(h)
