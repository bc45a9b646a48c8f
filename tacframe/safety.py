"""The host's safety limits, applied to every command before it reaches a driver."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np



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
