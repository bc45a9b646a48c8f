"""Simulation speed, side by side in one run (one core):

- bare physics: the same scene (table, object, hand) stepped with no drivers attached;
- tactile emulation: cost per frame for the two 400-marker pads;
- whole episodes: physics + tactile + controller + host, as a real-time factor, next to the
  same episode's own physics (the time spent inside stepSimulation during it), so the overhead
  is a ratio for the very scene that ran (contact and grasp change the physics' cost several
  fold from the bare scene's).

Usage: python benchmarks/bench_sim.py [--objects glue_bottle,glue_stick] [--set K=V]...
"""
import argparse
import os
import time

import numpy as np
import pybullet as pb

from tacframe import config
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig


def load(m, scenario, obj, *extra):
    return config.load(f"examples/sim-{scenario}.yaml", m.registry, [f"world.object={obj}", *extra],
                       task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)


def bare_physics(m, obj, overrides=(), seconds=5.0):
    rig = Rig(load(m, "air", obj, *overrides), m.registry)
    rig.build()
    rig.world.open()           # the world alone: no gripper, arm or sensor hooks
    w = rig.world
    w._close_pads(10.0)
    n = int(seconds / w.dt)
    t0 = time.perf_counter()
    for _ in range(n):
        pb.stepSimulation(physicsClientId=w.client)
    wall = time.perf_counter() - t0
    w.close()
    return n * w.dt / wall, wall / n * 1e6, 1.0 / w.dt


class StepTimer:
    """Times every pb.stepSimulation call the world makes (the benchmark's own wrapper)."""

    def __init__(self):
        import tacframe_pybullet.world as world_module
        self.module, self.inner, self.seconds = world_module.pb, pb.stepSimulation, 0.0
        self.module.stepSimulation = self

    def __call__(self, **kw):
        t0 = time.perf_counter()
        self.inner(**kw)
        self.seconds += time.perf_counter() - t0


def episode(m, scenario, obj, timer, overrides=()):
    cfg = load(m, scenario, obj, "task.budget_s=20", *overrides)
    host = Host(cfg, m, quiet=True)
    timer.seconds = 0.0
    result = host.run()
    result["physics_s"] = timer.seconds
    tactile = [s.compute_s for _, s in host.rig.tactile()]
    per_frame = (np.array(tactile[0]) + np.array(tactile[1])) * 1e3
    return result, per_frame


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", default="glue_bottle,glue_stick,board_eraser")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    m = default_manager()
    objs = args.objects.split(",")
    rate, step_us, hz = bare_physics(m, objs[0], args.overrides)
    print(f"bare physics ({objs[0]} scene, {hz:.0f} Hz): {rate:6.1f}x real time, {step_us:.0f} us/step")
    tact = []
    timer = StepTimer()
    for scenario in ("air", "contact"):
        for obj in objs:
            r, per_frame = episode(m, scenario, obj, timer, args.overrides)
            tact.append(per_frame)
            rt, rt_phys = r["duration_s"] / r["wall_s"], r["duration_s"] / r["physics_s"]
            print(f"episode {scenario:7s} {obj:13s}: {rt:6.1f}x real time "
                  f"({r['duration_s']:.1f} s simulated in {r['wall_s']:.2f} s wall, {r['outcome']}); "
                  f"its physics alone {rt_phys:5.1f}x ({r['physics_s'] / r['wall_s']:.0%} of the wall, "
                  f"overhead x{rt_phys / rt:.1f}); controller p50 "
                  f"{r['timing']['controller_us_p50']:.0f} us")
    t = np.concatenate(tact)
    print(f"tactile emulation, two 400-marker pads: p50 {np.percentile(t, 50):.3f} ms, "
          f"p99 {np.percentile(t, 99):.3f} ms per frame ({len(t)} frames)")


if __name__ == "__main__":
    main()
