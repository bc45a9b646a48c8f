"""Controller compute per cycle: 2 x 400 markers, features + actions + optimiser bookkeeping.

Usage: python benchmarks/bench_controller.py [--cycles N]
Pins itself to one core where the OS allows, and prints p50/p99 in µs per scenario.
"""
import argparse
import time

import numpy as np

from tacframe import ArmPose, GripperState, TactileFrame
from tacframe.method.controller import Controller, Observation
from tacframe.method.params import TASK_PARAMS
from tacframe.params import validate_params

import machine

R_LEFT = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
R_RIGHT = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])


def frames(rng, k):
    g = (np.arange(20) - 9.5) * 1.2
    xx, yy = np.meshgrid(g, g)
    ref = np.stack([xx.ravel(), yy.ravel(), np.zeros(400)], axis=1)
    out = []
    for side in (1, -1):
        d = rng.normal(0, 0.05, (400, 3))
        d[:, 2] = -np.clip(0.4 - np.hypot(ref[:, 0], ref[:, 1]) / 20, 0, None)
        out.append(TactileFrame("s", k, k / 30, ref + d, d, np.ones(400, bool)))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    machine.start()
    rng = np.random.default_rng(0)
    pool = [frames(rng, k) for k in range(200)]
    grip = GripperState(40.0, 4.0, 0.0)
    arm = ArmPose(np.zeros(3), np.eye(3), 0.0)
    for scenario in ("contact", "air"):
        runs = []
        for rep in range(args.repeats):   # this VM's speed drifts; report every run and the median
            ph = validate_params(TASK_PARAMS, {"scenario": scenario, "target_deg": 30}, "task")
            ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05)
            times = []
            for k in range(args.cycles):
                obs = Observation(k / 30, pool[k % len(pool)], grip, arm)
                t0 = time.perf_counter_ns()
                ctrl.step(obs)
                times.append((time.perf_counter_ns() - t0) / 1e3)
            t = np.array(times[100:])
            runs.append((np.percentile(t, 50), np.percentile(t, 99)))
        p50s = ", ".join(f"{a:.1f}" for a, _ in runs)
        p99s = ", ".join(f"{b:.1f}" for _, b in runs)
        med = sorted(runs)[len(runs) // 2]
        print(f"controller {scenario:8s} 2x400 markers, {args.cycles} cycles x {args.repeats} runs: "
              f"p50 {p50s} us (median {med[0]:.1f}); p99 {p99s} us")


if __name__ == "__main__":
    main()
