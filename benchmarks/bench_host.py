"""Host overhead per cycle, excluding drivers and controller (target: p50 <= 20 µs).

Runs the real Host in lock-step on null drivers that return pre-built data at once, with a
controller stub that returns a fixed command, so what is timed is the host's own work: the
watchdog, safety clamps, drop check, outcome tracking, early stop, timing and dispatch. The
null sensors' frames carry no forces, so the drop check reads each pad's contact. Prints
p50/p99 in µs; an episode that runs no cycle (a grasp the checks refuse) exits with its reason.

Usage: python benchmarks/bench_host.py
"""
import sys
import types

import numpy as np

import tacframe
from tacframe import ArmPose, DriverSpec, GripperState, PoseSample, TactileFrame, config
from tacframe.host import Host
from tacframe.method import controller as controller_mod
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import PluginManager

import machine

# A pad pressed on a patch of 60 markers, 0.3 mm deep (+z toward the object), so that the host's
# grasp check and drop check see an object held.
_INDENT_MM = np.zeros((400, 3))
_INDENT_MM[:60, 2] = -0.3
FRAME = TactileFrame("s", 0, 0.0, np.zeros((400, 3)), _INDENT_MM, np.ones(400, bool))


class World:
    time_s = 0.0
    def __init__(self, p, c): pass
    def open(self): pass
    def close(self): pass
    def advance(self, dt): self.time_s += dt


class Sensor:
    def __init__(self, p, c): self.w = c.world
    def open(self): pass
    def close(self): pass
    def zero(self): pass
    def read(self):
        return TactileFrame("s", int(self.w.time_s * 1e6), self.w.time_s, FRAME.positions_mm,
                            FRAME.displacements_mm, FRAME.valid)


class Gripper:
    def __init__(self, p, c): self.s = GripperState(30.0, 10.0, 0.0)   # the grip commanded
    def open(self): pass
    def close(self): pass
    def set_force(self, f): pass
    def release(self): pass
    def state(self): return self.s


class Arm:
    def __init__(self, p, c): self.p = ArmPose(np.zeros(3), np.eye(3), 0.0)
    def open(self): pass
    def close(self): pass
    def pose(self): return self.p
    def translate(self, d, s): pass
    def rotate(self, r): pass
    def stop(self): pass


class Pose:
    def __init__(self, p, c): self.s = PoseSample(np.eye(3), 0.0, 0.0)
    def open(self): pass
    def close(self): pass
    def read(self): return self.s


plugin = types.SimpleNamespace(TACFRAME_PLUGIN_API=1)


@tacframe.hookimpl
def tacframe_drivers():
    return [DriverSpec(k, "null", f) for k, f in
            (("world", World), ("tactile", Sensor), ("gripper", Gripper), ("arm", Arm),
             ("pose", Pose))]


plugin.tacframe_drivers = tacframe_drivers


class FixedController(controller_mod.Controller):
    """The real controller's construction, but step() returns one precomputed command."""

    def step(self, obs):
        return self._fixed


def main():
    machine.start()
    m = PluginManager()
    from tacframe.plugins import PluginInfo
    m.register_module(plugin, PluginInfo("null", "bench", "0"))
    raw = {"world": {"driver": "null"},
           "tactile": {n: {"driver": "null", "R_HC": np.eye(3).tolist()} for n in ("l", "r")},
           "gripper": {"driver": "null"}, "arm": {"driver": "null"}, "pose": {"driver": "null"},
           "task": {"scenario": "contact", "target_deg": 30, "budget_s": 400.0,
                    "stall_window_s": 1e6},
           "host": {"settle_s": 0.0}}
    cfg = config.validate(raw, m.registry, task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    import tacframe.phase as phase_mod
    real = phase_mod.Controller

    def make(*a, **k):
        c = FixedController(*a, **k)
        feats = c.features([FRAME, FRAME])
        c._fixed = controller_mod.Command(5.0, np.array([1e-4, 0, 0]), np.zeros(3), 0.003, feats,
                                          0.0, "nominal", {"q": c.opt.q})
        return c
    phase_mod.Controller = make
    try:
        result = Host(cfg, m, quiet=True).run()
    finally:
        phase_mod.Controller = real
    if not result["cycles"]:
        sys.exit(f"the episode ran no cycle: {result['outcome']}, {result['reason']}")
    t = result["timing"]
    print(f"host overhead per cycle (excluding drivers and controller), {result['cycles']} cycles: "
          f"p50 {t['host_us_p50']:.1f} us  p99 {t['host_us_p99']:.1f} us")


if __name__ == "__main__":
    sys.exit(main())
