"""Which axis an object turns about in the hand, through one episode: every ``--every`` seconds of
the method, the grip, the turn so far about the pivot axis and about the other axes (from the
in-hand pose at the phase's first cycle), and the axis of the turn since the last line, its tilt
off the pivot axis and its direction in the hand's frame. A pivot turns the object about the
line between the pads' contacts; where that line tilts by α, a turn of θ leaves about θ sin α
about the other axes, which no pivot takes back (docs/results.md, "What a pivot's axis leaves").

An episode of a bench's results.json is run again with ``--record FILE --object PATH``: its
config, draw and seed (docs/results.md's traces are made so).

Usage: python benchmarks/turn_axis.py CONFIG [--set KEY=VALUE]... [--seed N] [--every S]
       python benchmarks/turn_axis.py --record RESULTS.json --object PATH [--every S]
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import tacframe
from tacframe import config
from tacframe.bench_objects import DRAW_KEYS
from tacframe.geometry import norm, rotvec_from_matrix
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager

MIN_TURN_DEG = 0.3      # a shorter turn between lines has no axis worth printing


class TurnAxis:
    """An observer printing the in-hand turn (tacframe_cycle: the pose source's R_HO)."""

    def __init__(self, pivot_hand, every_s: float, out=sys.stdout):
        self.axis = np.asarray(pivot_hand, dtype=float) / norm(pivot_hand)
        self.every_s, self.out = every_s, out
        self.phase, self.start, self.last, self.t_last = None, None, None, -math.inf

    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        pose = record.pose
        if pose is None or not getattr(pose, "reliable", True) or record.command is None:
            return
        R = np.asarray(pose.rotation, dtype=float)
        if record.phase != self.phase:
            self.phase, self.start, self.last, self.t_last = record.phase, R, R, record.t_s
            print(f"phase {record.phase}: t (s), grip (N), about the pivot axis (deg), about the "
                  f"others (deg), the turn since the last line: angle (deg), its axis's tilt "
                  f"off the pivot axis (deg), its direction in the hand", file=self.out)
            return
        if record.t_s - self.t_last < self.every_s:
            return
        w = rotvec_from_matrix(R @ self.start.T)
        about = float(w @ self.axis)
        line = (f"{record.t_s:7.2f} {record.grip.force_n:6.2f} {math.degrees(about):7.2f} "
                f"{math.degrees(norm(w - about * self.axis)):6.2f}")
        step = rotvec_from_matrix(R @ self.last.T)
        angle = norm(step)
        if angle >= math.radians(MIN_TURN_DEG):
            tilt = math.degrees(math.acos(min(1.0, abs(float(step @ self.axis)) / angle)))
            line += (f" {math.degrees(angle):6.2f} {tilt:5.1f} "
                     f"{np.array2string(step / angle, precision=2, suppress_small=True)}")
        print(line, file=self.out)
        self.last, self.t_last = R, record.t_s


def from_record(path: str, obj: str) -> tuple[str, list, int]:
    """The config, the --set list and the seed of the episode of ``obj`` in a results.json."""
    import pybullet_data
    for r in json.loads(Path(path).read_text()):
        if r["object"] == obj or r["object"].endswith("/" + obj) or Path(r["object"]).name == obj:
            full = Path(r["object"])
            if not full.is_file():
                full = Path(pybullet_data.getDataPath()) / r["object"]
            sets = [f"world.object={full}", *r.get("set", []),
                    *(f"{DRAW_KEYS[k]}={v!r}" for k, v in r.get("draw", {}).items())]
            return r["config"], sets, r["seed"]
    raise SystemExit(f"{path}: no episode of {obj}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--every", type=float, default=0.5, help="seconds between lines")
    ap.add_argument("--record", help="a tacframe bench objects results.json")
    ap.add_argument("--object", help="with --record: the episode's object (its path or name)")
    args = ap.parse_args()
    if args.record:
        if not args.object:
            ap.error("--record needs --object")
        path, sets, seed = from_record(args.record, args.object)
        sets += args.overrides
    elif args.config:
        path, sets, seed = args.config, args.overrides, args.seed
    else:
        ap.error("give a CONFIG, or --record with --object")
    m = default_manager()
    cfg = config.load(path, m.registry, sets, task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    phases = cfg.task.get("phases") or [cfg.task]
    observer = TurnAxis(phases[0]["pivot_axis_hand"], args.every)
    res = Host(cfg, m, seed=seed, observers=[observer], quiet=True, handle_signals=False).run()
    print(f"{res['outcome']}: {res['reason']}; final error {res['final_error_deg']:.2f}°")


if __name__ == "__main__":
    main()
