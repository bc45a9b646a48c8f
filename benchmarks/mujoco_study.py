"""The MuJoCo physics settled by measurement: the randomised sweep (the same draws at every
setting) run at each setting, its outcomes compared episode by episode with a much finer
reference. A setting is converged when it differs from the reference by no more than the
reference's own neighbour does (the sweep's noise floor: episodes that sit on a threshold).

Usage: python benchmarks/mujoco_study.py [--episodes 100] [--workers 2] [--out out/mujoco-study]
Prints one row per setting: CG success per scenario, outcomes that differ from the reference,
and the wall time of the sweep.
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REFERENCE = ("0.25 ms, 200 iterations, tol 1e-10",
             ["world.time_step_s=0.00025", "world.solver_iterations=200",
              "world.solver_tolerance=1e-10"])
# (label, overrides) over the plugin's defaults (1/960 s, elliptic, impratio 10, 100 iterations,
# 1e-8, solref (5 ms, 1), solimp (0.9, 0.95, 1 mm)); the rows that change another setting were
# measured at 1 ms.
SETTINGS = [
    REFERENCE,
    ("0.5 ms", ["world.time_step_s=0.0005"]),
    ("1 ms", ["world.time_step_s=0.001"]),
    ("2 ms", ["world.time_step_s=0.002"]),
    ("4 ms (solref clamped to 8 ms)", ["world.time_step_s=0.004"]),
    ("1 ms, pyramidal cone", ["world.time_step_s=0.001", "world.cone=pyramidal"]),
    ("1 ms, impratio 1", ["world.time_step_s=0.001", "world.impratio=1"]),
    ("1 ms, impratio 100", ["world.time_step_s=0.001", "world.impratio=100"]),
    ("1 ms, 20 iterations", ["world.time_step_s=0.001", "world.solver_iterations=20"]),
    ("1 ms, tolerance 1e-5", ["world.time_step_s=0.001", "world.solver_tolerance=1e-5"]),
    ("1 ms, solref 2 ms", ["world.time_step_s=0.001", "world.contact_time_constant_s=0.002"]),
    ("1 ms, solref 20 ms (MuJoCo's default)", ["world.time_step_s=0.001",
                                               "world.contact_time_constant_s=0.02"]),
    ("1 ms, solimp 0.95, 0.99", ["world.time_step_s=0.001",
                                 "world.contact_solimp=[0.95, 0.99, 0.001]"]),
    ("1 ms, no-slip solver, 10 iterations", ["world.time_step_s=0.001",
                                             "world.noslip_iterations=10"]),
    # Steps that divide the 30 Hz control period (32 and 16 steps a cycle); 1 ms and 2 ms give
    # cycles of 33 and 34 ms instead of 33.3 ms.
    ("1/960 s (the default)", []),
    ("1/480 s", ["world.time_step_s=0.00208333333333333"]),
]


def key(r):
    return r["scenario"], r["seed"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/mujoco-study")
    ap.add_argument("--only", default=None, help="comma-separated setting numbers (0 is the "
                    "reference)")
    args = ap.parse_args()
    out = Path(args.out)
    chosen = (range(len(SETTINGS)) if not args.only else
              [int(i) for i in args.only.split(",") if int(i) < len(SETTINGS)])
    for i in chosen:
        label, sets = SETTINGS[i]
        d = out / f"setting{i}"
        if not (d / "results.json").exists():
            cmd = [sys.executable, "-m", "tacframe", "bench", "sweep", "--engine", "mujoco",
                   "--episodes", str(args.episodes), "--workers", str(args.workers),
                   "--seed", "1", "--no-plots", "--out", str(d)]
            for s in sets:
                cmd += ["--set", s]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            (d / "wall_s").write_text(f"{time.perf_counter() - t0:.1f}")
    ref_path = out / "setting0" / "results.json"
    ref = ({key(r): r["outcome"] for r in json.loads(ref_path.read_text())}
           if ref_path.exists() else {})
    print("| setting | CG ok, contact / air | outcomes that differ from the reference | wall |")
    print("|---|---|---|---|")
    for i, (label, _) in enumerate(SETTINGS):
        d = out / f"setting{i}"
        if not (d / "results.json").exists():
            continue
        rs = json.loads((d / "results.json").read_text())
        ok = {s: sum(r["outcome"] == "success" for r in rs if r["scenario"] == s)
              for s in ("contact", "air")}
        n = {s: sum(r["scenario"] == s for r in rs) for s in ("contact", "air")}
        differ = sum(ref.get(key(r), r["outcome"]) != r["outcome"] for r in rs) if i else "-"
        print(f"| {label} | {ok['contact']}/{n['contact']} / {ok['air']}/{n['air']} | {differ} | "
              f"{(d / 'wall_s').read_text()} s |")


if __name__ == "__main__":
    main()
