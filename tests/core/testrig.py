"""A plain kinematic rig for testing the host, registered as a real plugin (``testrig``).

It is not a simulation of anything physical: the tactile pattern and the object rotation are
prescribed functions of time, so the host's lifecycle, watchdog, clamps and shutdown can be tested
with exact expectations. Every driver appends to ``JOURNAL`` (open/close/release/...).
"""
import math
import os

import numpy as np

import tacframe
from tacframe import (ArmPose, DeviceFault, DriverSpec, GripperState, Param, PoseSample,
                      TactileFrame)
from tacframe.geometry import matrix_from_rotvec, rpy_world

TACFRAME_PLUGIN_API = 1


class _Journal(list):
    """A list that also appends each entry to $TESTRIG_JOURNAL, for subprocess tests."""

    def append(self, item):
        super().append(item)
        path = os.environ.get("TESTRIG_JOURNAL")
        if path:
            with open(path, "a") as f:
                f.write(item + "\n")


JOURNAL = _Journal()


def now(world) -> float:
    """The world's clock, or wall time when the world is only a shared bus (paced mode)."""
    t = getattr(world, "time_s", None)
    if t is None:
        import time
        return time.monotonic()
    return t


class ClockWorld:
    def __init__(self, params, ctx):
        self.time_s = 0.0
        self.fault_at_s = params["fault_at_s"]
        self.raise_at_s = params["raise_at_s"]
        self.sleep_s = params["sleep_per_advance_s"]

    def open(self):
        JOURNAL.append("open world")

    def close(self):
        JOURNAL.append("close world")

    def advance(self, dt_s):
        if self.sleep_s:
            import time
            time.sleep(self.sleep_s)
        self.time_s += dt_s
        if self.raise_at_s is not None and self.time_s >= self.raise_at_s:
            raise RuntimeError("injected exception in world.advance")


class WallWorld:
    """A world without a simulated clock: the host runs paced by the sensors, in real time."""

    def __init__(self, params, ctx):
        import time
        self._t0 = time.monotonic()

    @property
    def time_s(self):
        import time
        return time.monotonic() - self._t0

    def open(self):
        JOURNAL.append("open world")

    def close(self):
        JOURNAL.append("close world")


class PatternSensor:
    def __init__(self, params, ctx):
        self.world, self.p, self.role = ctx.world, params, ctx.role
        g = np.arange(20) - 9.5
        xx, yy = np.meshgrid(g, g)
        self.ref = np.stack([xx.ravel(), yy.ravel(), np.zeros(400)], axis=1)
        self.index = -1

    def open(self):
        JOURNAL.append(f"open {self.role}")

    def close(self):
        JOURNAL.append(f"close {self.role}")

    def zero(self):
        pass

    def read(self):
        t = now(self.world)
        stale = self.p["stale_after_s"]
        if stale is not None and t >= stale:
            t = stale
        self.index = int(t * 30)
        d = np.zeros((400, 3))
        d[:, 2] = -0.2                   # indented: every marker in contact
        d[:, 0] = self.p["shear_mm"]
        valid = np.ones(400, bool)
        inv = self.p["invalid_after_s"]
        if inv is not None and now(self.world) >= inv:
            valid[:] = False
        return TactileFrame(self.role, self.index, self.index / 30.0, self.ref + d, d, valid)


class IdealGripper:
    def __init__(self, params, ctx):
        self.world, self.force, self.p = ctx.world, 0.0, params
        self.commands = []

    def open(self):
        JOURNAL.append("open gripper")

    def close(self):
        JOURNAL.append(f"close gripper holding {self.force:.2f} N")

    def set_force(self, force_n):
        self.force = force_n
        self.commands.append(force_n)

    def release(self):
        JOURNAL.append("release")
        self.force = 0.0

    def state(self):
        fault = None
        if self.p["fault_at_s"] is not None and now(self.world) >= self.p["fault_at_s"]:
            fault = "injected overcurrent"
        return GripperState(30.0, self.force, now(self.world), fault)


class IdealArm:
    def __init__(self, params, ctx):
        self.world = ctx.world
        self.position = np.array([0.0, 0.0, 0.3])
        self.R = np.eye(3)
        self.moves = []

    def open(self):
        JOURNAL.append("open arm")

    def close(self):
        JOURNAL.append("close arm")

    def pose(self):
        return ArmPose(self.position.copy(), self.R.copy(), now(self.world))

    def translate(self, delta_m, speed_m_s):
        self.moves.append((np.array(delta_m), speed_m_s))
        self.position = self.position + delta_m

    def rotate(self, rpy_rad):
        self.R = rpy_world(rpy_rad) @ self.R

    def stop(self):
        JOURNAL.append("stop arm")


class RampPose:
    """The object turns about the hand's y axis at a fixed rate once control starts."""

    def __init__(self, params, ctx):
        self.world, self.rate = ctx.world, math.radians(params["rate_deg_s"])
        self.slip_at_s = params["slip_at_s"]

    def open(self):
        JOURNAL.append("open pose")

    def close(self):
        JOURNAL.append("close pose")

    def read(self):
        t = now(self.world)
        slip = 0.0 if self.slip_at_s is None or t < self.slip_at_s else 25.0
        return PoseSample(matrix_from_rotvec(np.array([0.0, self.rate * t, 0.0])), t, slip)


@tacframe.hookimpl
def tacframe_drivers():
    opt = (float, type(None))
    return [
        DriverSpec("world", "clock", ClockWorld, (
            Param("fault_at_s", opt, None), Param("raise_at_s", opt, None),
            Param("sleep_per_advance_s", float, 0.0))),
        DriverSpec("world", "wall", WallWorld, ()),
        DriverSpec("tactile", "pattern", PatternSensor, (
            Param("shear_mm", float, 0.0, unit="mm"), Param("stale_after_s", opt, None),
            Param("invalid_after_s", opt, None))),
        DriverSpec("gripper", "ideal", IdealGripper, (Param("fault_at_s", opt, None),)),
        DriverSpec("arm", "ideal", IdealArm, ()),
        DriverSpec("pose", "ramp", RampPose, (Param("rate_deg_s", float, 10.0),
                                              Param("slip_at_s", opt, None, unit="s"))),
    ]
