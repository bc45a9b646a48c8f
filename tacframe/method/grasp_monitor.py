"""Is the object in the hand? The grasp check before the method starts, and the drop check in
every cycle. Both read only what a rig measures: each tactile sensor's normal load and the
gripper's measured force, against the force the host commanded.

A pad's normal load is the sum of its markers' normal forces when the sensor measures them
(Tac3D's ``3D_Forces``; the simulated gel), else the count of its markers in contact. The load is
used rather than the contact count because a light grip spread over a flat face indents each
marker less than ``contact_threshold_mm`` (0.5 N over 400 markers at 40 N/mm: 0.0125 mm) while
the object is still firmly held.

- **Grasp check** (once, after the grasp has settled): both pads touch the object (each carries
  at least ``drop_force_fraction`` of the commanded force) and the gripper measures at least
  ``grasp_min_force_fraction`` of it. Otherwise the episode aborts with "grasp failed": the method
  never runs on an empty grip. A pad's own load may read below the grip on a slanted face, where
  the gel measures the part of the contact force along its normal and friction carries the rest.
  A world that knows its grasp's physics (``ExplainsGrasp``, a simulation) adds why.
- **Settling** (while the grasp settles, before the grasp check): the pose source's in-hand turn
  rate. An object that turns in the grip faster than ``host.settle_max_rate_deg_s`` as it is let
  go (its weight's torque beyond the grip's torsional friction) raises the grip by
  ``host.settle_force_gain`` each cycle, up to the safety maximum, and the method starts from the
  force reached: the one that stopped it, or the maximum for one that still creeps. On a real rig
  this is what an operator does who feels the part twist in the fingers: squeeze until it stops.
- **Drop check** (each cycle): a pad's load, or the gripper's measured force, below
  ``drop_force_fraction`` of the force commanded for ``drop_cycles`` cycles in a row means the
  object has left the pads: the phase ends at once as slipped, dropped. A world that knows its
  pads still hold the object (``ExplainsDrop``, a simulation: both pads loaded with at least
  ``drop_force_fraction`` of the command in the engine) makes it stopped instead, with both
  readings: what fell short is what the sensors see of the contact, as at a pad's rim.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.errors import GraspFailed
from tacframe.geometry import angle_deg
from tacframe.interfaces import ExplainsGrasp, GripperState, PoseSample, TactileFrame
from tacframe.method.features import contact_mask


@dataclass
class PadLoad:
    load_n: float | None        # the normal load on the pad, when the sensor measures forces
    contact_count: int


def pad_load(frame: TactileFrame, contact_threshold_mm: float, max_displacement_mm: float,
             contact_count: int | None = None) -> PadLoad:
    """The normal load one pad carries (N), from its markers' forces where measured; else the
    count of its markers in contact (-1 when the load is known: not computed, on the hot path).
    ``contact_count``: that count where it is already known for this frame and these thresholds
    (the controller's features of the same cycle), else it is counted here."""
    if frame.forces_n is not None:
        fz = frame.forces_n[:, 2]
        fz = np.where(frame.valid & (fz == fz), fz, 0.0)    # a NaN (fz != fz) counts as 0
        return PadLoad(abs(float(np.add.reduce(fz))), -1)
    if contact_count is None:
        contact_count = int(contact_mask(frame, contact_threshold_mm, max_displacement_mm).sum())
    return PadLoad(None, contact_count)


def _short(frames: list[TactileFrame], grip: GripperState, force_n: float, fraction: float,
           thresholds: tuple[float, float], grip_fraction: float | None = None,
           counts: list[int] | None = None) -> str | None:
    """Which pad carries less than ``fraction`` of ``force_n``, or whether the gripper measures
    less than ``grip_fraction`` of it (default: ``fraction``), or None. ``counts``: each pad's
    markers in contact, where already counted (``pad_load``)."""
    floor = fraction * force_n
    for k, f in enumerate(frames):
        pl = pad_load(f, *thresholds, None if counts is None else counts[k])
        if pl.load_n is not None:
            if pl.load_n < floor:
                return (f"tactile sensor {k} ({f.sensor_id}) carries {pl.load_n:.2f} N of "
                        f"{force_n:.2f} N commanded")
        elif pl.contact_count == 0:
            return f"tactile sensor {k} ({f.sensor_id}) has no marker in contact"
    if grip.force_n < (fraction if grip_fraction is None else grip_fraction) * force_n:
        return f"the gripper measures {grip.force_n:.2f} N of {force_n:.2f} N commanded"
    return None


def grasp_problem(frames: list[TactileFrame], grip: GripperState, force_n: float,
                  touch_fraction: float, grip_fraction: float,
                  thresholds: tuple[float, float]) -> str | None:
    """Why the settled grasp does not hold the object at ``force_n``, or None."""
    return _short(frames, grip, force_n, touch_fraction, thresholds, grip_fraction)


def grasp_failed(why: str, host: dict, world, force_n: float,
                 let_go_at_n: float | None = None, seen: str | None = None) -> GraspFailed:
    """The abort for a grasp still short after ``host.grasp_timeout_s``: what fell short, the
    thresholds, the physics where the world knows it: at the force the object was let go at
    (``let_go_at_n``, before settling raised the grip), else at ``force_n``; and ``seen``, what
    the pose source saw of the object as it was let go (:meth:`SettleGrip.seen`)."""
    physics = None
    if isinstance(world, ExplainsGrasp):
        first = force_n if let_go_at_n is None else let_go_at_n
        physics = world.explain_grasp(first)
        if physics is None and first != force_n:
            physics = world.explain_grasp(force_n)
    return GraspFailed(f"grasp failed: {why} after {host['grasp_timeout_s']} s (each pad must "
                       f"carry {host['drop_force_fraction']:.0%} of it, the gripper measure "
                       f"{host['grasp_min_force_fraction']:.0%})"
                       + "".join(f"; {x}" for x in (physics, seen) if x))


class SettleGrip:
    """The grip while the grasp settles (module docstring, "Settling"): feed it every pose
    sample; ``update`` says when ``force_n`` has risen, for the host to command. No sample yet
    (None), unreliable samples and repeats of the last one are passed over. ``max_rate_deg_s``
    None: the grip never rises, and the turn is still measured."""

    def __init__(self, force_n: float, max_rate_deg_s: float | None, gain: float,
                 force_max_n: float):
        self.let_go_at_n = self.force_n = float(force_n)
        self.limit = math.inf if max_rate_deg_s is None else float(max_rate_deg_s)
        self.gain, self.force_max_n = float(gain), float(force_max_n)
        self.rate_deg_s = 0.0
        self.max_rate_deg_s = 0.0
        self.turned_deg = 0.0            # from the first sample to the latest
        self._first: np.ndarray | None = None
        self._last: tuple[float, np.ndarray] | None = None

    def update(self, sample: PoseSample | None) -> bool:
        """Whether the grip rose with this sample: the object turns at or above the limit."""
        if sample is None or not sample.reliable:
            return False
        if self._last is None:
            self._first = sample.rotation
        elif sample.timestamp_s > self._last[0]:
            self.rate_deg_s = (angle_deg(self._last[1], sample.rotation)
                               / (sample.timestamp_s - self._last[0]))
            self.max_rate_deg_s = max(self.max_rate_deg_s, self.rate_deg_s)
            self.turned_deg = angle_deg(self._first, sample.rotation)
        else:
            return False
        self._last = (sample.timestamp_s, sample.rotation)
        if self.rate_deg_s < self.limit or self.force_n >= self.force_max_n:
            return False
        self.force_n = min(self.force_n * self.gain, self.force_max_n)
        return True

    @property
    def raised(self) -> bool:
        return self.force_n > self.let_go_at_n

    def record(self) -> dict:
        """What ``run --json`` reports as ``settle``."""
        return {"force_n": round(self.force_n, 4), "turned_deg": round(self.turned_deg, 3),
                "max_rate_deg_s": round(self.max_rate_deg_s, 2)}

    def seen(self) -> str | None:
        """What the pose source saw of the object as it was let go, or None before a sample."""
        if self._last is None:
            return None
        return (f"the pose source saw it turn {self.turned_deg:.1f}° as it was let go, at up "
                f"to {self.max_rate_deg_s:.0f}°/s")

    def message(self) -> str:
        return (f"settling: the object turned {self.turned_deg:.1f}° in the grip as it was let "
                f"go, at up to {self.max_rate_deg_s:.0f}°/s; the grip rose from "
                f"{self.let_go_at_n:.2f} to {self.force_n:.2f} N")


class DropDetector:
    """Counts consecutive cycles in which a pad or the gripper carries too little of the
    commanded force; ``update`` returns the reason once they reach ``cycles``."""

    def __init__(self, fraction: float, cycles: int, thresholds: tuple[float, float]):
        self.fraction, self.cycles, self.thresholds = fraction, int(cycles), thresholds
        self.count = 0

    def update(self, frames: list[TactileFrame], grip: GripperState, force_n: float,
               counts: list[int] | None = None) -> str | None:
        """``counts``: each pad's markers in contact, where the controller's features of this
        cycle have counted them with the same thresholds (``pad_load``)."""
        why = _short(frames, grip, force_n, self.fraction, self.thresholds, counts=counts)
        self.count = self.count + 1 if why else 0
        return why if self.count >= self.cycles else None
