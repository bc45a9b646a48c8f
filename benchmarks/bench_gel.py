"""The gel model's own cost (tacframe.sim.gel.GelPad.measure), apart from any engine: the calls
of whole episodes are recorded (both engines, both scenarios, three objects), then replayed into
fresh pads and timed, one core. The replay is checked to give the recorded frames bit for bit.
With ``--passes N`` each frame's partial-slip passes (tacframe.sim.gel.tangential_field) stop
after N, to show what they cost; the frames then differ, and the replay counts how many do.

Usage: python benchmarks/bench_gel.py [--engines pybullet,mujoco] [--repeats 3] [--passes N]
"""
import argparse
import functools
import time

import numpy as np

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.sim import gel

import machine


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
                    cfg = config.load(engine_configs(engine)[scenario], m.registry,
                                      [f"world.object={obj}", "tactile.left.noise_mm=0",
                                       "tactile.right.noise_mm=0"],
                                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
                    Host(cfg, m, quiet=True).run()
    finally:
        gel.GelPad.measure = inner
    return calls


def replay(calls, passes=None) -> tuple[np.ndarray, int]:
    """Each call's time (s), and how many frames differ from the recorded ones (none may, unless
    ``passes`` limits the partial-slip passes)."""
    pads, times, differ = {}, [], 0
    inner = gel.tangential_field
    if passes is not None:
        gel.tangential_field = functools.partial(inner, passes=passes)
    try:
        for pid, args, frame in calls:
            if pid not in pads:
                pads[pid] = gel.GelPad(gel.GelParams(), np.random.default_rng(0))
            t0 = time.perf_counter()
            reading = pads[pid].measure(*args)
            times.append(time.perf_counter() - t0)
            differ += not np.array_equal(reading.displacements_mm, frame)
    finally:
        gel.tangential_field = inner
    if differ and passes is None:
        raise SystemExit("the replay differs from the recorded frame")
    return np.array(times), differ


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--engines", default="pybullet,mujoco")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--passes", type=int, default=None,
                    help="stop each frame's partial-slip passes after N (the model's own: 8)")
    args = ap.parse_args()
    machine.start()
    calls = record(args.engines.split(","))
    for k in range(args.repeats):
        t, differ = replay(calls, args.passes)
        t *= 1e3
        print(f"replay {k + 1}: {len(t)} pad frames, p50 {np.percentile(t, 50):.3f} ms a pad "
              f"({2 * np.percentile(t, 50):.3f} ms for two), p99 {np.percentile(t, 99):.3f} ms"
              + (f"; passes stopped after {args.passes}: {differ} frames differ"
                 if args.passes is not None else ""))


if __name__ == "__main__":
    main()
