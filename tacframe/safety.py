"""The host's safety limits, applied to every command before it reaches a driver, and the
tactile watchdog that turns a stale or invalid sensor into a safe hold."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.errors import DriverError


@dataclass(frozen=True)
class Applied:
    """A command after the clamps, and which clamps engaged."""

    grip_force_n: float
    translate_m: np.ndarray
    rotate_rpy_rad: np.ndarray
    speed_m_s: float
    clamped: tuple[str, ...]


class SafetyLimits:
    def __init__(self, safety: dict, period_s: float):
        self.force_min_n, self.force_max_n = (float(x) for x in safety["grip_force_n"])
        self.max_speed_m_s = float(safety["max_speed_m_s"])
        self.max_rot_rad = math.radians(safety["max_rotation_deg_per_cycle"])
        self.ws_min = np.asarray(safety["workspace_m"]["min"], dtype=float)
        self.ws_max = np.asarray(safety["workspace_m"]["max"], dtype=float)
        self._ws_min, self._ws_max = self.ws_min.tolist(), self.ws_max.tolist()
        self.period_s = float(period_s)
        self.max_step_m = self.max_speed_m_s * self.period_s

    def clamp_force(self, force_n: float) -> float:
        if not math.isfinite(force_n):
            return self.force_min_n
        return min(self.force_max_n, max(self.force_min_n, force_n))

    def apply(self, force_n: float, translate_m: np.ndarray, rotate_rpy_rad: np.ndarray,
              position_m: np.ndarray) -> Applied:
        """Grip-force range, speed limit, per-axis rotation limit and the workspace box.

        Scalar Python on the 3-vectors: on the hot path this is several times cheaper than
        numpy's per-call overhead for arrays of three.
        """
        clamped = []
        f = self.clamp_force(force_n)
        if f != force_n:
            clamped.append("force")
        t = [x if math.isfinite(x) else 0.0 for x in translate_m.tolist()]
        step = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
        if step > self.max_step_m:
            k = self.max_step_m / step
            t = [x * k for x in t]
            clamped.append("speed")
        pos = position_m.tolist()
        lo, hi = self._ws_min, self._ws_max
        inside = [min(hi[i], max(lo[i], pos[i] + t[i])) for i in range(3)]
        if any(inside[i] != pos[i] + t[i] for i in range(3)):
            t = [inside[i] - pos[i] for i in range(3)]
            clamped.append("workspace")
        lim = self.max_rot_rad
        r = [x if math.isfinite(x) else 0.0 for x in rotate_rpy_rad.tolist()]
        if any(abs(x) > lim for x in r):
            r = [min(lim, max(-lim, x)) for x in r]
            clamped.append("rotation")
        speed = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / self.period_s
        return Applied(f, np.array(t), np.array(r), speed, tuple(clamped))


class Watchdog:
    """The tactile sensors' watchdog: a sensor is stale when it has given no new frame for
    ``stale_s``, invalid when its frame has no valid marker. While one is, the host holds
    safely (the arm stopped, the grip kept); a hold longer than ``timeout_s`` aborts."""

    def __init__(self, sensors: int, t_s: float, stale_s: float, timeout_s: float):
        self.last_index: list = [None] * sensors
        self._fresh_t = [t_s] * sensors
        self.stale_s, self.timeout_s = stale_s, timeout_s
        self.since_s: float | None = None

    def check(self, t_s: float, frames) -> str | None:
        """What is wrong with this cycle's frames (the last sensor's problem), or None."""
        bad = None
        for k, f in enumerate(frames):
            if f is not None and f.frame_index != self.last_index[k]:
                self.last_index[k], self._fresh_t[k] = f.frame_index, t_s
            if f is None or t_s - self._fresh_t[k] > self.stale_s:
                bad = f"tactile sensor {k} stale"
            elif not f.valid.any():
                bad = f"tactile sensor {k} invalid"
        return bad

    def hold(self, t_s: float, bad: str) -> bool:
        """A cycle with ``bad``: True when the hold starts now; raises once it has lasted longer
        than ``timeout_s``."""
        if self.since_s is None:
            self.since_s = t_s
            return True
        if t_s - self.since_s > self.timeout_s:
            raise DriverError(f"safe hold for more than {self.timeout_s} s: {bad}")
        return False

    def release(self) -> bool:
        """A cycle with good frames: True when a hold ends now."""
        held, self.since_s = self.since_s is not None, None
        return held

    @property
    def holding(self) -> bool:
        return self.since_s is not None
