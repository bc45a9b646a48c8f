"""What limits a URDF object's contact episode: the table's lever against its friction.

Pushing straight down, the object turns about the grasp only if the table's push has a torque
about it; as it turns, the point on the table slides outward at v0 h / d (d the horizontal,
h the vertical distance from the grasp centre to the object's lowest point), and the table's
friction, μ_t times its push, acts back at depth h. Its torque, μ_t h, against the push's, d:
below d / h = μ_t the friction wedges the object and the push slides it through the pads.

For the contact episodes of an object bench's results.json, this opens each object's rig as the
episode did (the planner's levers, ``world.grasp_levers_m``) and prints success by d / h, then
success and the stalls that end off the pivot axis by c, the distance along the pivot axis from
the grasp centre to the point the object rests on: there the table's push has a moment about an
axis in the pads' plane, which the pads carry by shifting their force centres. With
``--oracle`` it then runs each episode again with the push fixed perpendicular to the line from
the grasp centre to the lowest point (task.n_task_initial from the levers, NOA, the paper's v2,
``task.table_lever_from_plan=false``): the shipped start without its updates or its constraint
on v2, the reference docs/results.md compares the online optimisation with.

Usage: python benchmarks/contact_lever.py RESULTS.json [--oracle] [--workers W] [--first N]
"""
import argparse
import json
import math
from collections import Counter
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from tacframe.bench_tables import off_axis_miss

BINS = (0.0, 0.3, 0.5, 0.6, 0.7, 0.85, 1.0, math.inf)
ALONG_BINS_MM = (0.0, 5.0, 10.0, 20.0, 30.0, math.inf)


def _config(record: dict, extra=()):
    import pybullet_data
    from tacframe import config
    from tacframe.bench_objects import DRAW_KEYS
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    from tacframe.plugins import default_manager
    path = Path(record["object"])
    if not path.is_file():
        path = Path(pybullet_data.getDataPath()) / record["object"]
    m = default_manager()
    sets = [f"world.object={path}", *(f"{DRAW_KEYS[k]}={v!r}" for k, v in
                                      record.get("draw", {}).items()), *extra]
    return m, config.load(record["config"], m.registry, sets, task_params=TASK_PARAMS,
                          phase_params=PHASE_PARAMS)


def levers(record: dict) -> dict | None:
    from tacframe.rig import Rig
    m, cfg = _config(record)
    rig = Rig(cfg, m.registry)
    rig.build()
    try:
        rig.open()
        world = next(d for d in rig.drivers.values() if hasattr(d, "grasp_levers_m"))
        return dict(world.grasp_levers_m)
    finally:
        rig.close()


def oracle(job) -> str:
    from tacframe.host import Host
    from tacframe.method.loss import push_across_lever
    record, lv = job
    # Across the grasp-to-table line, down (the arm starts with the hand's axes along the
    # world's, so the pivot axis is the world's y), held fixed, with the paper's v2.
    n, _ = push_across_lever(np.array(lv["table_offset"]), np.array([0.0, 1.0, 0.0]))
    m, cfg = _config(record, [f"task.n_task_initial={n.tolist()}", "task.ablation=NOA",
                              "task.table_lever_from_plan=false"])
    return Host(cfg, m, seed=record["seed"], quiet=True, handle_signals=False).run()["outcome"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--oracle", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--first", type=int, default=0, help="only the first N contact episodes")
    args = ap.parse_args()
    records = [r for r in json.loads(Path(args.results).read_text())
               if r["scenario"] == "contact" and r["outcome"] not in ("refused", "aborted")]
    if args.first:
        records = records[:args.first]
    with Pool(args.workers) as pool:
        lv = pool.map(levers, records)
        print(f"{len(records)} contact episodes neither refused nor aborted; success by d / h:")
        ratio = [abs(v["table_x"]) / v["table_depth"] for v in lv]
        for lo, hi in zip(BINS, BINS[1:]):
            inside = [r for r, x in zip(records, ratio) if lo <= x < hi]
            ok = sum(r["outcome"] == "success" for r in inside)
            print(f"  d/h {lo:.2f}-{hi:.2f}: {ok}/{len(inside)}")
        # The arm starts with the hand's axes along the world's: the pivot axis is the world's y.
        along_mm = [1000.0 * abs(v["table_offset"][1]) for v in lv]
        print("success, and stalls off the pivot axis, by |c| (the table point along it):")
        for lo, hi in zip(ALONG_BINS_MM, ALONG_BINS_MM[1:]):
            inside = [r for r, c in zip(records, along_mm) if lo <= c < hi]
            ok = sum(r["outcome"] == "success" for r in inside)
            off = sum(r["outcome"] == "stopped" and off_axis_miss(r) for r in inside)
            print(f"  |c| {lo:.0f}-{hi:.0f} mm: {ok}/{len(inside)} succeed, {off} stall off the axis")
        if args.oracle:
            outcomes = pool.map(oracle, list(zip(records, lv)))
            print("as run:", dict(Counter(r["outcome"] for r in records)))
            print("pushed perpendicular to the grasp-to-table line (NOA):", dict(Counter(outcomes)))


if __name__ == "__main__":
    main()
