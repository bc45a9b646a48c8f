"""The host's safety limits, applied to every command before it reaches a driver."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.geometry import norm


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
        self.period_s = float(period_s)
        self.max_step_m = self.max_speed_m_s * self.period_s

    def clamp_force(self, force_n: float) -> float:
        if not math.isfinite(force_n):
            return self.force_min_n
        return min(self.force_max_n, max(self.force_min_n, force_n))

    def apply(self, force_n: float, translate_m: np.ndarray, rotate_rpy_rad: np.ndarray,
              position_m: np.ndarray) -> Applied:
        """Grip-force range, speed limit, per-axis rotation limit and the workspace box."""
        clamped = []
        f = self.clamp_force(force_n)
        if f != force_n:
            clamped.append("force")
        t = np.where(np.isfinite(translate_m), translate_m, 0.0)
        step = norm(t)
        if step > self.max_step_m:
            t = t * (self.max_step_m / step)
            clamped.append("speed")
        target = position_m + t
        inside = np.clip(target, self.ws_min, self.ws_max)
        if not np.array_equal(inside, target):
            t = inside - position_m
            clamped.append("workspace")
        r = np.where(np.isfinite(rotate_rpy_rad), rotate_rpy_rad, 0.0)
        if np.any(np.abs(r) > self.max_rot_rad):
            r = np.clip(r, -self.max_rot_rad, self.max_rot_rad)
            clamped.append("rotation")
        speed = norm(t) / self.period_s
        return Applied(f, t, r, speed, tuple(clamped))
