"""External loads on the object: constant, sinusoidal, impulse, random, and a cable.

A cable is a spring-damper from an attachment point on the object to an anchor in the world,
slack below its rest length.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from tacframe.errors import ConfigError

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



def parse(items: list) -> list[Disturbance]:
    out = []
    for i, d in enumerate(items):
        key = f"world.disturbances.{i}"
        if not isinstance(d, dict):
            raise ConfigError("a disturbance is a mapping", key=key)
        kind = d.get("type")
        if kind not in ("constant", "sine", "impulse", "random", "cable"):
            raise ConfigError("type must be constant, sine, impulse, random or cable",
                              key=f"{key}.type")
        try:
            out.append(Disturbance(
                kind, np.array(d.get("force_n", [0, 0, 0]), float),
                np.array(d.get("torque_nm", [0, 0, 0]), float), float(d.get("start_s", 0.0)),
                float(d.get("duration_s", math.inf)), float(d.get("frequency_hz", 1.0)),
                float(d.get("std_n", 0.0)),
                np.array(d["anchor_m"], float) if "anchor_m" in d else None,
                float(d.get("stiffness_n_m", 0.0)), float(d.get("damping_n_s_m", 0.0)),
                float(d.get("rest_length_m", 0.0)),
                np.array(d.get("attach_m", [0, 0, 0]), float)))
        except (TypeError, ValueError, KeyError) as exc:
            raise ConfigError(f"bad disturbance: {exc}", key=key) from None
    return out


def apply(world, items: list[Disturbance]) -> None:
    """Apply every active disturbance to the object for this physics step."""
    c, t = world.client, world.time_s
    pos, q = pb.getBasePositionAndOrientation(world.obj.body, physicsClientId=c)
    pos = np.array(pos)
    for d in items:
        if t < d.start_s or t > d.start_s + d.duration_s:
            continue
        f = np.zeros(3)
        tq = np.zeros(3)
        at = pos
        if d.kind in ("constant", "impulse"):
            f, tq = d.force_n, d.torque_nm
        elif d.kind == "sine":
            s = math.sin(2 * math.pi * d.frequency_hz * (t - d.start_s))
            f, tq = d.force_n * s, d.torque_nm * s
        elif d.kind == "random":
            f = d.force_n + world.rng.normal(0.0, d.std_n, 3)
        elif d.kind == "cable":
            R = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
            at = pos + R @ (world.R_OK.T @ d.attach_m)
            v, w = pb.getBaseVelocity(world.obj.body, physicsClientId=c)
            vel = np.array(v) + np.cross(np.array(w), at - pos)
            span = d.anchor_m - at
            dist = float(np.linalg.norm(span))
            if dist > d.rest_length_m:
                u = span / dist
                f = u * (d.stiffness_n_m * (dist - d.rest_length_m) - d.damping_n_s_m * (vel @ u))
        if np.any(f):
            pb.applyExternalForce(world.obj.body, -1, f.tolist(), at.tolist(), pb.WORLD_FRAME,
                                  physicsClientId=c)
        if np.any(tq):
            pb.applyExternalTorque(world.obj.body, -1, tq.tolist(), pb.WORLD_FRAME,
                                   physicsClientId=c)
