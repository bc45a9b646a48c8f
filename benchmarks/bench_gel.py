"""The gel model's own cost (tacframe.sim.gel.GelPad.measure), apart from any engine: the calls
of whole episodes are recorded (both engines, both scenarios, three objects), then replayed into
fresh pads and timed, one core. The replay is checked to give the recorded frames bit for bit.

Usage: python benchmarks/bench_gel.py [--engines pybullet,mujoco] [--repeats 3]
"""
import argparse
import os
import time

import numpy as np

from tacframe import config
from tacframe.bench_engines import ENGINES
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.sim import gel



def record(engines) -> list:
    """(pad index, arguments, frame) of every GelPad.measure call in the episodes."""
    calls, seen = [], []                 # the pads themselves, kept, so that none shares an index
    inner = gel.GelPad.measure

    def measure(self, *args):
        reading = inner(self, *args)
        if not any(p is self for p in seen):
            seen.append(self)
        index = next(i for i, p in enumerate(seen) if p is self)
        calls.append((index, [None if a is None else np.array(a) for a in args],
                      reading.displacements_mm.copy()))
        return reading
    gel.GelPad.measure = measure
    m = default_manager()
    try:
        for engine in engines:
            for scenario in ("air", "contact"):
                for obj in ("glue_bottle", "mouse", "stapler"):
                    cfg = config.load(ENGINES[engine][scenario], m.registry,
                                      [f"world.object={obj}", "tactile.left.noise_mm=0",
                                       "tactile.right.noise_mm=0"],
                                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
                    Host(cfg, m, quiet=True).run()
    finally:
        gel.GelPad.measure = inner
    return calls


def replay(calls) -> np.ndarray:
    pads, times = {}, []
    for pid, args, frame in calls:
        if pid not in pads:
            pads[pid] = gel.GelPad(gel.GelParams(), np.random.default_rng(0))
        t0 = time.perf_counter()
        reading = pads[pid].measure(*args)
        times.append(time.perf_counter() - t0)
        if not np.array_equal(reading.displacements_mm, frame):
            raise SystemExit("the replay differs from the recorded frame")
    return np.array(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--engines", default="pybullet,mujoco")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})
    calls = record(args.engines.split(","))
    for k in range(args.repeats):
        t = replay(calls) * 1e3
        print(f"replay {k + 1}: {len(t)} pad frames, p50 {np.percentile(t, 50):.3f} ms a pad "
              f"({2 * np.percentile(t, 50):.3f} ms for two), p99 {np.percentile(t, 99):.3f} ms")


if __name__ == "__main__":
    main()
