"""Online finite-difference optimisation of q: the probe schedule (METHOD.md "Online optimisation").

The schedule knows nothing of motion. Each cycle the controller hands it the loss it just measured
and asks for a :class:`Plan`: run the nominal q, run a probe q ± ε e_m, or return. One gradient
costs two probes per component of q (six for the paper's three, m = 1, 2, 3, each sign), each
``probe_cycles`` long; after each probe the
controller returns to the nominal trajectory and calls :meth:`FiniteDifferenceOptimiser.returned`.
A probe's loss is the mean of the losses observed after each of its cycles, so the tactile
response to the probe motion is what is measured.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from tacframe.method.loss import central_difference, gradient_step

NOMINAL, PROBE, RETURN = "nominal", "probe", "return"


@dataclass(frozen=True)
class Plan:
    kind: str                   # nominal, probe or return
    q: np.ndarray               # the q to act with this cycle (perturbed during a probe)
    component: int = -1         # m - 1 during a probe
    sign: int = 0
    first: bool = False         # the first cycle of a probe


@dataclass(frozen=True)
class Update:
    """One finished gradient estimate, for recording."""

    q_before: np.ndarray
    q_after: np.ndarray
    gradient: np.ndarray
    loss_plus: np.ndarray
    loss_minus: np.ndarray


class FiniteDifferenceOptimiser:
    def __init__(self, q0: np.ndarray, eps: float, learning_rate: float, interval_cycles: int,
                 probe_cycles: int, project: Callable[[np.ndarray], np.ndarray],
                 max_step: float = float("inf")):
        if eps <= 0 or probe_cycles < 1 or interval_cycles < 1:
            raise ValueError("eps > 0, probe_cycles >= 1 and interval_cycles >= 1 are required")
        self.q = project(np.asarray(q0, dtype=float))
        self.eps, self.learning_rate = float(eps), float(learning_rate)
        self.interval_cycles, self.probe_cycles = int(interval_cycles), int(probe_cycles)
        self.project = project
        self.max_step = float(max_step)
        self.state = NOMINAL
        self._countdown = self.interval_cycles
        self._probe = 0             # 0..2n-1: component = probe // 2, sign = + for even
        self._step = 0
        self._samples: list[float] = []
        self._returned = False
        self._plus = np.zeros(len(self.q))
        self._minus = np.zeros(len(self.q))
        self.updates = 0
        self.last_update: Update | None = None

    def tick(self, loss_now: float) -> Plan:
        """The loss measured at the start of this cycle -> what to do this cycle."""
        self.last_update = None
        if self.state == NOMINAL:
            self._countdown -= 1
            if self._countdown > 0:
                return Plan(NOMINAL, self.q)
            self._start_probe(0)
        elif self.state == PROBE:
            self._samples.append(loss_now)
            if self._step == self.probe_cycles:
                self._close_probe()
                self.state, self._returned = RETURN, False
                return Plan(RETURN, self.q)
        elif self.state == RETURN:
            if not self._returned:
                return Plan(RETURN, self.q)
            if self._probe < 2 * len(self.q) - 1:
                self._start_probe(self._probe + 1)
            else:
                self._finish()
                return Plan(NOMINAL, self.q)
        self._step += 1
        m, sign = divmod(self._probe, 2)
        sign = 1 if sign == 0 else -1
        e = np.zeros(len(self.q))
        e[m] = 1.0
        return Plan(PROBE, self.q + sign * self.eps * e, m, sign, self._step == 1)

    def returned(self) -> None:
        """The controller is back on the nominal trajectory."""
        self._returned = True

    def _start_probe(self, j: int) -> None:
        self.state, self._probe, self._step, self._samples = PROBE, j, 0, []

    def _close_probe(self) -> None:
        m, sign = divmod(self._probe, 2)
        value = float(np.mean(self._samples))
        (self._plus if sign == 0 else self._minus)[m] = value

    def _finish(self) -> None:
        grad = central_difference(self._plus, self._minus, self.eps)
        before = self.q
        self.q = self.project(gradient_step(self.q, grad, self.learning_rate, self.max_step))
        self.last_update = Update(before, self.q, grad, self._plus.copy(), self._minus.copy())
        self.updates += 1
        self.state, self._countdown = NOMINAL, self.interval_cycles
