"""``tacframe bench ablation``: the paper's Tables I and II, in simulation, with many seeds.

Each episode is a full ``tacframe run`` of the scenario's config with ``world.object`` and
``task.ablation`` set, in a local process pool. Records do not depend on the worker count: each
episode is seeded by its own (object, group, scenario, seed) and runs alone in its process.
"""
from __future__ import annotations

import json
import os
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

OBJECTS = ("board_eraser", "glue_bottle", "glue_stick", "mouse", "stapler")
GROUPS = ("NTO", "NCB", "NC", "NOA", "CG")
SCENARIOS = ("contact", "air")

# The paper's results (METHOD.md, Tables I and II): object -> group -> cell.
PAPER = {
    "contact": {
        "board_eraser": ("ST", "ok", "SL", "ST&SL", "ok"),
        "glue_bottle": ("ST", "ok", "SL", "ST&SL", "ok"),
        "glue_stick": ("ST", "SL", "SL", "ST&SL", "ok"),
        "mouse": ("SL", "SL", "SL", "ST&SL", "ok"),
        "stapler": ("ST", "ok", "ok", "SL", "ok"),
    },
    "air": {
        "board_eraser": ("ST", "ok", "SL", "SL", "ok"),
        "glue_bottle": ("ok", "ok", "SL", "ST", "ok"),
        "glue_stick": ("ok", "ok", "SL", "SL", "ok"),
        "mouse": ("ST", "ok", "SL", "ST", "ok"),
        "stapler": ("ok", "ok", "ST&SL", "ST", "ok"),
    },
}


def cell_label(record: dict) -> str:
    """ok, ST, SL or ST&SL for one episode; an abort is its own label."""
    if record["outcome"] == "success":
        return "ok"
    modes = record.get("failure_modes") or []
    if record["outcome"] in ("aborted", "interrupted"):
        return "ABORT"
    return "&".join(m for m in ("ST", "SL") if m in modes) or "ST"


def run_episode(job: dict) -> dict:
    """One episode in a worker process."""
    from tacframe import config
    from tacframe.host import Host
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    from tacframe.plugins import default_manager
    m = default_manager()
    overrides = [f"world.object={job['object']}", f"task.ablation={job['group']}", *job["set"]]
    cfg = config.load(job["config"], m.registry, overrides, require=("tactile", "gripper", "arm",
                      "pose", "task"), task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    result = Host(cfg, m, seed=job["seed"], quiet=True).run()
    result.update({k: job[k] for k in ("object", "group", "scenario", "seed")})
    return result


def summarise(records: list[dict], seeds: int) -> dict:
    """scenario -> object -> group -> label text."""
    table: dict = {s: {o: {} for o in OBJECTS} for s in SCENARIOS}
    for s in SCENARIOS:
        for o in OBJECTS:
            for g in GROUPS:
                labels = [cell_label(r) for r in records
                          if (r["scenario"], r["object"], r["group"]) == (s, o, g)]
                if not labels:
                    table[s][o][g] = "-"
                    continue
                label, count = Counter(labels).most_common(1)[0]
                table[s][o][g] = label if seeds == 1 else f"{label} {count}/{len(labels)}"
    return table


def format_tables(table: dict) -> str:
    out = []
    for s, title in (("contact", "Table I, with object-environment contact"),
                     ("air", "Table II, without environment contact")):
        out.append(f"### {title}\n")
        out.append("| object | " + " | ".join(GROUPS) + " | | paper: " + " | ".join(GROUPS) + " |")
        out.append("|---" * (2 * len(GROUPS) + 2) + "|")
        agree = total = 0
        for o in OBJECTS:
            ours = [table[s][o][g] for g in GROUPS]
            paper = PAPER[s][o]
            for a, b in zip(ours, paper):
                if a != "-":
                    total += 1
                    agree += a.split(" ")[0] == b
            out.append(f"| {o.replace('_', ' ')} | " + " | ".join(ours) + " | | " +
                       " | ".join(paper) + " |")
        out.append(f"\nAgreement with the paper, cell by cell: {agree}/{total}\n")
    return "\n".join(out)


def configure(p) -> None:
    sub = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    a = sub.add_parser("ablation", help="5 objects x 5 groups x 2 scenarios, N seeds each")
    a.add_argument("--seeds", type=int, default=1, help="seeds per cell (default 1, as the paper)")
    a.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    a.add_argument("--out", default="out/bench", help="directory for results.json and tables.md")
    a.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    a.add_argument("--objects", default=",".join(OBJECTS), help="comma-separated subset")
    a.add_argument("--groups", default=",".join(GROUPS), help="comma-separated subset")
    a.add_argument("--config-air", default="examples/sim-air.yaml")
    a.add_argument("--config-contact", default="examples/sim-contact.yaml")


def run(args) -> int:
    from tacframe.errors import UsageError
    objects = [o for o in args.objects.split(",") if o]
    groups = [g for g in args.groups.split(",") if g]
    bad = [g for g in groups if g not in GROUPS]
    if bad or args.seeds < 1 or args.workers < 1:
        raise UsageError(f"groups must be among {GROUPS}; --seeds and --workers must be >= 1")
    configs = {"air": args.config_air, "contact": args.config_contact}
    jobs = [{"object": o, "group": g, "scenario": s, "seed": seed, "config": configs[s],
             "set": list(args.overrides)}
            for s in SCENARIOS for o in objects for g in groups for seed in range(1, args.seeds + 1)]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records: list[dict] = []
    t0 = time.perf_counter()
    interrupted = False
    tty = sys.stderr.isatty()
    lead = "\r" if tty else ""
    pool = ProcessPoolExecutor(max_workers=args.workers)
    try:
        futures = [pool.submit(run_episode, j) for j in jobs]
        ok = 0
        for i, fut in enumerate(as_completed(futures), 1):
            rec = fut.result()
            records.append(rec)
            ok += rec["outcome"] == "success"
            if tty or i == len(jobs) or i % max(1, len(jobs) // 10) == 0:
                print(f"{lead}bench: {i}/{len(jobs)} episodes, {ok} ok, "
                      f"{i - ok} failed, {time.perf_counter() - t0:.0f} s",
                      end="" if tty else "\n", file=sys.stderr, flush=True)
        if tty:
            print(file=sys.stderr)
    except KeyboardInterrupt:
        interrupted = True
        print("\nbench: interrupted; keeping the episodes that finished", file=sys.stderr)
        pool.shutdown(wait=False, cancel_futures=True)
    else:
        pool.shutdown()
    wall = time.perf_counter() - t0
    key = lambda r: (SCENARIOS.index(r["scenario"]), r["object"], GROUPS.index(r["group"]), r["seed"])
    records.sort(key=key)
    (out / "results.json").write_text(json.dumps(records, indent=1, default=str))
    tables = format_tables(summarise(records, args.seeds))
    header = (f"{len(records)} episodes, {args.seeds} seed(s) per cell, {args.workers} worker(s), "
              f"{wall:.1f} s wall{' (interrupted)' if interrupted else ''}\n\n")
    (out / "tables.md").write_text(header + tables)
    print(header + tables)
    return 130 if interrupted else 0
