"""What recording costs: the same episodes with and without ``--record``, wall time side by side.

Usage: python benchmarks/bench_record.py [--repeats 11]
The runs alternate (plain, recorded, plain, ..., plain) so that drifts in the machine's speed
cancel: each recorded run is compared with the mean of the plain runs either side of it, and the
median of those ratios is the overhead. The recorder's own time is every hook's time plus opening
and closing the file.
"""
import argparse
import os
import tempfile
import time
from statistics import median

from tacframe import config
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager

import machine


def run(m, scenario, obj, record):
    cfg = config.load(f"examples/sim-{scenario}.yaml", m.registry, [f"world.object={obj}"],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    obs = m.observers_for({"record": record})
    t0, c0 = time.perf_counter(), time.process_time()
    Host(cfg, m, observers=obs, quiet=True).run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    own = sum(getattr(o, "encode_s", 0.0) for o in obs)
    return wall, (os.path.getsize(record) if record else 0), own, cpu



def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=11)
    args = ap.parse_args()
    machine.start()
    m = default_manager()
    with tempfile.TemporaryDirectory() as d:
        for scenario, obj in (("air", "glue_bottle"), ("contact", "glue_bottle"), ("air", "stapler")):
            plain = [run(m, scenario, obj, None)]
            rec = []
            for _ in range(args.repeats):       # interleaved, so drifts in machine speed cancel
                rec.append(run(m, scenario, obj, f"{d}/r.mcap"))
                plain.append(run(m, scenario, obj, None))
            wall = [r[0] / (0.5 * (a[0] + b[0])) - 1 for r, a, b in zip(rec, plain, plain[1:])]
            cpu = [r[3] / (0.5 * (a[3] + b[3])) - 1 for r, a, b in zip(rec, plain, plain[1:])]
            p = median([r[0] for r in plain])
            own = median([r[2] for r in rec])
            p_min, w_min = min(r[0] for r in plain), min(r[0] for r in rec)
            print(f"{scenario:7s} {obj:12s}: plain {p:.3f} s (median); recorded vs its neighbours "
                  f"+{100 * median(wall):.1f} % wall, +{100 * median(cpu):.1f} % CPU (medians); "
                  f"fastest {p_min:.3f} s vs {w_min:.3f} s (+{100 * (w_min / p_min - 1):.1f} %); "
                  f"the recorder's own time {own:.3f} s = {100 * own / p:.1f} % of the plain "
                  f"episode; {rec[0][1] / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
