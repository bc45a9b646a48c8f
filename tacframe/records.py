"""What the host hands its observers each cycle, and the timing it keeps of itself."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tacframe.interfaces import TactileFrame
from tacframe.method.controller import Command
from tacframe.safety import Applied


@dataclass
class CycleRecord:
    """What observers receive each cycle. Arrays are the host's: copy what you keep."""

    cycle: int
    t_s: float
    phase: int
    frames: list[TactileFrame]
    grip: Any
    arm: Any
    pose: Any
    command: Command | None          # None when the method did not run this cycle
    applied: Applied | None
    hold: bool                       # the method did not run: a safe hold or an early stop
    error_deg: float
    compute_us: float


@dataclass
class Timing:
    """Per-cycle durations (µs): the whole cycle, the controller, and the host's own part."""

    cycle_us: list[float] = field(default_factory=list)
    controller_us: list[float] = field(default_factory=list)
    host_us: list[float] = field(default_factory=list)

    def summary(self) -> dict:
        def pct(v, q):
            return round(float(np.percentile(v, q)), 2) if v else 0.0
        return {"cycle_us_p50": pct(self.cycle_us, 50), "cycle_us_p99": pct(self.cycle_us, 99),
                "controller_us_p50": pct(self.controller_us, 50),
                "host_us_p50": pct(self.host_us, 50), "host_us_p99": pct(self.host_us, 99)}
