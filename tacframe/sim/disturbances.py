"""External loads on the object: constant, sinusoidal, impulse, random, and a cable.

A cable is a spring-damper from an attachment point on the object to an anchor in the world,
slack below its rest length. :func:`parse` checks a config's list; :func:`load` gives one
disturbance's force, torque and point of application from the object's state, which an engine
then applies for the step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tacframe.sim.spec import choice, mapping, number, only, vec3

# About the pull of 30 cm of USB cable hanging from the plug (~0.1-0.2 N), plus damping, to an
# anchor on the table behind the plug.
CHARGER_CABLE = {"type": "cable", "anchor_m": [-0.25, 0.0, 0.0], "attach_m": [-0.03, 0, 0],
                 "stiffness_n_m": 2.0, "damping_n_s_m": 0.2, "rest_length_m": 0.30}


@dataclass
class Disturbance:
    kind: str
    force_n: np.ndarray
    torque_nm: np.ndarray
    start_s: float
    duration_s: float
    frequency_hz: float
    std_n: float
    anchor_m: np.ndarray | None = None
    stiffness_n_m: float = 0.0
    damping_n_s_m: float = 0.0
    rest_length_m: float = 0.0
    attach_m: np.ndarray | None = None

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s <= self.start_s + self.duration_s


@dataclass
class BodyState:
    """The object's base, as an engine reports it: position (m), R_GB, linear and angular
    velocity (m/s, rad/s, world frame), and R_KO (its canonical frame K from the base's)."""

    position_m: np.ndarray
    R_GB: np.ndarray
    velocity_m_s: np.ndarray
    angular_velocity_rad_s: np.ndarray
    R_KO: np.ndarray


# The keys each type takes besides type, start_s and duration_s (docs/simulation.md: disturbances). An
# impulse is a constant load over a short duration_s; random adds N(0, std_n²) per axis and step
# to force_n; a cable is slack below rest_length_m.
TYPE_KEYS = {"constant": ("force_n", "torque_nm"), "impulse": ("force_n", "torque_nm"),
             "sine": ("force_n", "torque_nm", "frequency_hz"), "random": ("force_n", "std_n"),
             "cable": ("anchor_m", "attach_m", "stiffness_n_m", "damping_n_s_m",
                       "rest_length_m")}


def parse(items, prefix: str = "world.disturbances") -> list[Disturbance]:
    """The disturbances of a config, checked; a ConfigError names the first bad key."""
    out = []
    zero = [0.0, 0.0, 0.0]
    for i, d in enumerate(items or []):
        key = f"{prefix}.{i}"
        mapping(d, key, "a disturbance")
        kind = choice(d.get("type"), tuple(TYPE_KEYS), f"{key}.type", "type")
        only(d, ("type", "start_s", "duration_s", *TYPE_KEYS[kind]), key, f"a {kind} disturbance")
        vec = lambda name, default=zero: np.array(vec3(d.get(name, default), f"{key}.{name}"))
        num = lambda name, default=0.0, **kw: number(d.get(name, default), f"{key}.{name}", **kw)
        out.append(Disturbance(
            kind, vec("force_n"), vec("torque_nm"), num("start_s"),
            num("duration_s", math.inf, nonnegative=True), num("frequency_hz", 1.0),
            num("std_n", nonnegative=True),
            vec("anchor_m", None) if kind == "cable" else None,
            num("stiffness_n_m", nonnegative=True), num("damping_n_s_m", nonnegative=True),
            num("rest_length_m", nonnegative=True), vec("attach_m")))
    return out


def check(items) -> None:
    """The ``world.disturbances`` parameter's check."""
    parse(items)


def _constant(d, t, rng, s):
    return d.force_n, d.torque_nm, s.position_m


def _sine(d, t, rng, s):
    k = math.sin(2 * math.pi * d.frequency_hz * (t - d.start_s))
    return d.force_n * k, d.torque_nm * k, s.position_m


def _random(d, t, rng, s):
    return d.force_n + rng.normal(0.0, d.std_n, 3), _ZERO, s.position_m


def _cable(d, t, rng, s):
    """A spring-damper from the attachment on the object to the anchor, slack below rest."""
    at = s.position_m + s.R_GB @ (s.R_KO.T @ d.attach_m)
    vel = s.velocity_m_s + np.cross(s.angular_velocity_rad_s, at - s.position_m)
    span = d.anchor_m - at
    dist = float(np.linalg.norm(span))
    if dist <= d.rest_length_m:
        return _ZERO, _ZERO, at
    u = span / dist
    return u * (d.stiffness_n_m * (dist - d.rest_length_m) - d.damping_n_s_m * (vel @ u)), _ZERO, at


_ZERO = np.zeros(3)
# Per type: (disturbance, t, rng, object state) -> (force, torque, where), world frame.
LOADS = {"constant": _constant, "impulse": _constant, "sine": _sine, "random": _random,
         "cable": _cable}


def load(d: Disturbance, t_s: float, rng, state: BodyState):
    """One active disturbance's (force N, torque N m, point of application m), world frame."""
    return LOADS[d.kind](d, t_s, rng, state)
