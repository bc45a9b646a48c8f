"""Print an episode cycle by cycle: angle, slip, force, |S1|, S2, loss, plan, q, hand position.

Usage: python tools/trace_episode.py CONFIG [--every N] [--set K=V]... [--seed S]
       python tools/trace_episode.py CONFIG --sweep-episode I [--sweep-seed 1]  (episode I of
       ``tacframe bench sweep``: its object, draw and seed)
A developer's tool for seeing why an episode ends as it does (the mechanisms in docs/findings.md came
from traces like this). Reads the pose source only to print the in-hand angle.
"""
import argparse
import math

import numpy as np

import tacframe
from tacframe import config
from tacframe.geometry import rotvec_from_matrix
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager


class Trace:
    def __init__(self, every):
        self.every, self.R0 = every, None

    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        if self.R0 is None:
            self.R0 = record.pose.rotation
        c = record.command
        if record.cycle % self.every or c is None:
            return
        rv = np.degrees(rotvec_from_matrix(record.pose.rotation @ self.R0.T))
        ang, off = rv[1], math.hypot(rv[0], rv[2])
        f = c.features
        print(f"t={record.t_s:6.2f} angle={ang:6.1f}° off-axis={off:4.1f}° "
              f"slip={record.pose.slip_mm or 0:5.1f}mm "
              f"F={c.grip_force_n:5.2f}N (measured {record.grip.force_n:5.2f}) "
              f"|S1|={f.slip_mm:.3f} S2={f.s2_mm:+.3f} L={c.loss:+.4f} {c.plan:7s} "
              f"q={np.round(c.parts['q'], 3)} hand={np.round(record.arm.position_m * 1000, 1)}mm")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("config")
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sweep-episode", type=int, default=None)
    ap.add_argument("--sweep-seed", type=int, default=1)
    args = ap.parse_args()
    if args.sweep_episode is not None:
        from tacframe.bench_sweep import SWEEP_RANGES, sweep_overrides
        obj, draw, sets = sweep_overrides(args.sweep_episode, args.sweep_seed, SWEEP_RANGES)
        args.overrides = [f"world.object={obj}", *sets, *args.overrides]
        args.seed = args.sweep_episode
        print(f"sweep episode {args.sweep_episode}: {obj}, "
              + ", ".join(f"{k} {v:.3g}" for k, v in draw.items()))
    m = default_manager()
    cfg = config.load(args.config, m.registry, args.overrides, task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    r = Host(cfg, m, seed=args.seed, observers=[Trace(args.every)], quiet=True).run()
    print(f"{r['outcome']}: {r['reason']}")


if __name__ == "__main__":
    main()
