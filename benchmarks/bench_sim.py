"""Simulation speed, every engine side by side in one run (one core):

- bare physics: the scene (table, object, hand) with only the grip's drive attached;
- whole episodes: physics + tactile + controller + host, as a real-time factor, next to the
  same episode's own physics (the time spent stepping the engine during it), so the overhead
  is a ratio for the very scene that ran (contact and grasp change the physics' cost several
  fold from the bare scene's); where the wall went (the physics steps, the tactile drivers'
  frames, the controller, the rest); and each episode's ratio to the first engine's;
- tactile emulation: cost per frame for the two 400-marker pads.

Usage: python benchmarks/bench_sim.py [--engines pybullet,mujoco] [--objects a,b] [--set K=V]...
"""
import argparse
import importlib
import time

import numpy as np

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig

import machine

OBJECTS = "board_eraser,glue_bottle,glue_stick,mouse,stapler"
# Per engine: the world class whose physics step is timed.
WORLDS = {"pybullet": ("tacframe_pybullet.world", "PyBulletWorld"),
          "mujoco": ("tacframe_mujoco.world", "MuJoCoWorld")}


def load(m, engine, scenario, obj, *extra):
    return config.load(engine_configs(engine)[scenario], m.registry,
                       [f"world.object={obj}", *extra], task_params=TASK_PARAMS,
                       phase_params=PHASE_PARAMS)


class StepTimer:
    """Times every physics step of one engine's world class (the benchmark's own wrapper)."""

    def __init__(self, engine):
        module, name = WORLDS[engine]
        self.cls = getattr(importlib.import_module(module), name)
        self.inner, self.seconds, self.steps = self.cls._physics_step, 0.0, 0
        timer = self

        def timed(world):
            t0 = time.perf_counter()
            timer.inner(world)
            timer.seconds += time.perf_counter() - t0
            timer.steps += 1
        self.cls._physics_step = timed


def bare_physics(m, engine, obj, timer, overrides=(), seconds=5.0):
    rig = Rig(load(m, engine, "air", obj, *overrides), m.registry)
    rig.build()
    rig.world.open()
    rig.drivers["gripper"].open()        # the grip's drive, and nothing else
    w = rig.world
    timer.seconds, timer.steps = 0.0, 0
    w.advance(seconds)
    w.close()
    return timer.steps * w.dt / timer.seconds, timer.seconds / timer.steps * 1e6, 1.0 / w.dt


def episode(m, engine, scenario, obj, timer, overrides=()):
    cfg = load(m, engine, scenario, obj, "task.budget_s=20", *overrides)
    host = Host(cfg, m, quiet=True)
    timer.seconds = 0.0
    result = host.run()
    result["physics_s"] = timer.seconds
    tactile = [s.compute_s for _, s in host.rig.tactile()]
    per_frame = (np.array(tactile[0]) + np.array(tactile[1])) * 1e3
    result["tactile_s"] = float(np.sum(tactile[0]) + np.sum(tactile[1]))
    result["controller_s"] = float(np.sum(host.timing.controller_us)) / 1e6
    return result, per_frame


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--engines", default=",".join(WORLDS))
    ap.add_argument("--objects", default=OBJECTS)
    ap.add_argument("--scenarios", default="air,contact")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    args = ap.parse_args()
    machine.start()
    m = default_manager()
    engines, objs = args.engines.split(","), args.objects.split(",")
    first: dict = {}
    for engine in engines:
        timer = StepTimer(engine)
        rate, step_us, hz = bare_physics(m, engine, objs[0], timer, args.overrides)
        print(f"{engine}: bare physics ({objs[0]} scene, {hz:.0f} Hz): {rate:6.1f}x real time, "
              f"{step_us:.1f} us/step")
        tact = []
        for scenario in args.scenarios.split(","):
            for obj in objs:
                r, per_frame = episode(m, engine, scenario, obj, timer, args.overrides)
                tact.append(per_frame)
                rt, rt_phys = r["duration_s"] / r["wall_s"], r["duration_s"] / r["physics_s"]
                ratio = ""
                if (scenario, obj) in first:
                    ratio = f"; {rt / first[scenario, obj]:.1f}x {engines[0]}'s"
                else:
                    first[scenario, obj] = rt
                wall = r["wall_s"]
                rest = wall - r["physics_s"] - r["tactile_s"] - r["controller_s"]
                print(f"{engine}: episode {scenario:7s} {obj:13s}: {rt:6.1f}x real time "
                      f"({r['duration_s']:.1f} s simulated in {wall:.2f} s wall, "
                      f"{r['outcome']}); its physics alone {rt_phys:6.1f}x; the wall: physics "
                      f"{r['physics_s'] / wall:.0%}, tactile drivers {r['tactile_s'] / wall:.0%}, "
                      f"controller {r['controller_s'] / wall:.0%}, the rest (the drives, the "
                      f"arm, the host) {rest / wall:.0%}; controller p50 "
                      f"{r['timing']['controller_us_p50']:.0f} us{ratio}")
        t = np.concatenate(tact)
        print(f"{engine}: tactile emulation, two 400-marker pads: p50 {np.percentile(t, 50):.3f} "
              f"ms, p99 {np.percentile(t, 99):.3f} ms per frame ({len(t)} frames)")
        timer.cls._physics_step = timer.inner


if __name__ == "__main__":
    main()
