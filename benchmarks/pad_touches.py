"""Where the engine's pads touch an object once the grasp has settled: the contact points
each pad carries, where their force centre lies on the pad's face, the tilt of the line between
the two force centres off the closing axis, and the shear each pad carries against its normal
load, which the gel reads as S1 against the indentation (docs/tactile-model.md).

Each object of a manifest library is drawn as `tacframe bench objects` draws it (seed 1), grasped
by the world's planner, let go at the phase's grip force and left for `host.settle_s`; the
contacts are then those the tactile drivers feed their gels (`contacts_C`). With `--results`
(a `tacframe bench objects` results.json of the same library and engine) the figures are split
by each episode's outcome, and the outcomes counted by the settled line's tilt and by the
planner's (`grasp_plan.axis_tilt_deg`). `--object NAME|PATH` measures one object instead (a built-in one, a
URDF, or a mesh with `--set world.object_mass_kg=KG`), and `--bar DEG` a 120 × 40 mm bar of
100 g whose pinched faces taper by DEG (30 mm apart at the bottom), each pad printed.
`--winkler` prints what a gel would do: the force centre of a face tilted off the pad on a
Winkler layer of the tactile model's normal stiffness (tacframe.sim.gel.GelParams), the reference
the engines' rigid and soft contacts are compared with.

Usage: python benchmarks/pad_touches.py [--engine pybullet|mujoco] [--scenario air|contact]
           [--manifest FILE] [--library NAME] [--first N] [--count N] [--results FILE]
           [--object NAME|PATH | --bar DEG | --winkler] [--set KEY=VALUE]...
"""
import argparse
import json
import math
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.bench_objects import DRAW_KEYS, episode_draw, read_manifest
from tacframe.bench_tables import off_axis_miss
from tacframe.errors import ConfigError, ObjectRefused
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.sim.gel import GelParams
from tacframe.sim.hand import PAD_HALF_M

RIM_MM = 1.5          # a force centre this near the pad's edge sits at its rim or corner
# asin(5° / 30°) = 9.6°: a turn to a 30° target about a line tilted further leaves the object
# outside the success window about the other axes
TILT_BINS_DEG = (0.0, 2.0, 6.0, 9.6, 90.0)


def touches(m, cfg_path: str, path: str, draw: dict, overrides) -> dict | str:
    """The pads' contacts after settling, or why the world did not grasp the object."""
    sets = [f"world.object={path}", *(f"{DRAW_KEYS[k]}={v!r}" for k, v in draw.items()),
            *overrides]
    cfg = config.load(cfg_path, m.registry, sets, task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    rig = Rig(cfg, m.registry, 1)
    try:
        rig.build()
        rig.open()
    except ObjectRefused:
        rig.close()
        return "refused"
    except ConfigError:
        rig.close()
        return "not loaded"
    try:
        rig.get("gripper").set_force(cfg.task["grip_force_n"])
        rig.world.advance(cfg.host["settle_s"])
        pads, centres, normals = [], [], []
        for _, sensor in rig.tactile():
            o_C, R = rig.world.pad_pose(sensor.side)
            R_GC = R @ sensor.R_HC
            x_mm, force_n, _ = sensor.contacts_C(o_C, R_GC)
            fn = -force_n[:, 2]
            if len(fn) == 0 or fn.sum() <= 0:
                pads.append({"points": 0})
                continue
            c = (fn @ x_mm) / fn.sum()
            half_mm = 1000.0 * PAD_HALF_M[0]
            pads.append({"points": int(len(fn)), "centre_mm": c.round(2).tolist(),
                         "rim_mm": round(half_mm - float(np.abs(c).max()), 2),
                         "shear_ratio": round(float(np.hypot(*force_n[:, :2].sum(0)) / fn.sum()),
                                              3)})
            centres.append(o_C + R_GC @ np.array([c[0], c[1], 0.0]) / 1000.0)
            normals.append(R_GC[:, 2])
        out = {"pads": pads}
        plan = rig.world.grasp_plan
        if plan is not None:
            out["planned_tilt_deg"] = round(plan.axis_tilt_deg, 2)
        if len(centres) == 2:
            line = centres[1] - centres[0]
            cos = abs(float(line @ normals[0])) / (np.linalg.norm(line) or 1.0)
            out["line_tilt_deg"] = round(math.degrees(math.acos(min(1.0, cos))), 2)
        return out
    finally:
        rig.close()


def tapered_bar(path: Path, taper_deg: float, length_mm=120.0, height_mm=40.0,
                width_mm=30.0) -> None:
    """An OBJ bar along x whose two faces across y lean inwards by ``taper_deg`` toward +z."""
    top = width_mm / 2 - height_mm * math.tan(math.radians(taper_deg))
    corners = [(x, y, z) for x in (-length_mm / 2, length_mm / 2)
               for y, z in ((-width_mm / 2, -height_mm / 2), (width_mm / 2, -height_mm / 2),
                            (top, height_mm / 2), (-top, height_mm / 2))]
    faces = ((1, 2, 3, 4), (8, 7, 6, 5), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 8, 4), (4, 8, 5, 1))
    path.write_text("".join(f"v {x / 1000} {y / 1000} {z / 1000}\n" for x, y, z in corners)
                    + "".join("f " + " ".join(map(str, f)) + "\n" for f in faces))


def winkler_rim_mm(tilt_deg: float, force_n: float, cells: int = 480) -> float:
    """How far inside the pad's edge the force centre of a flat face lies, the face tilted by
    ``tilt_deg`` about an axis along one edge and pressed with ``force_n`` into a Winkler layer
    of the gel's normal stiffness per area (k_n / pitch²): pressure k δ, δ = δ0 + x tan β where
    positive, δ0 found by bisection so that the pressure sums to the force."""
    g = GelParams()
    k = g.normal_stiffness_n_per_mm / g.pitch_mm ** 2          # N/mm³
    half = 1000.0 * PAD_HALF_M[0]
    x = np.linspace(-half, half, cells + 1)
    area = 2 * half * (x[1] - x[0])                            # each column of the face
    slope = math.tan(math.radians(tilt_deg))
    lo, hi = -10 * half, 10 * half
    for _ in range(100):
        d0 = (lo + hi) / 2
        depth = np.maximum(0.0, d0 + slope * x)
        lo, hi = (d0, hi) if k * depth.sum() * area < force_n else (lo, d0)
    return float(half - (depth @ x) / depth.sum())


def outcome_class(record: dict) -> str:
    if record["outcome"] == "success":
        return "success, held" if record.get("held") else "success, not held"
    if record["outcome"] == "aborted":
        return "grasp failed"
    if "turned to the target about the pivot axis" in record.get("reason", ""):
        return "ST, off the pivot axis"
    return "&".join(record.get("failure_modes") or ["?"])


def summary(rows: list[dict]) -> str:
    pads = [p for r in rows for p in r["pads"]]
    one = sum(p["points"] == 1 for p in pads)
    rim = sum(p["points"] > 0 and p["rim_mm"] < RIM_MM for p in pads)
    tilt = [r["line_tilt_deg"] for r in rows if "line_tilt_deg" in r]
    shear = [p["shear_ratio"] for p in pads if p["points"]]
    return (f"{len(rows):4d} grasps | pads on one point {one}/{len(pads)} | force centre within "
            f"{RIM_MM} mm of the rim {rim}/{len(pads)} | line's tilt median "
            f"{np.median(tilt) if tilt else float('nan'):.1f}° | shear / normal median "
            f"{np.median(shear) if shear else float('nan'):.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engine", default="pybullet")
    ap.add_argument("--scenario", choices=("air", "contact"), default="air")
    ap.add_argument("--manifest", default="examples/bench/objects-pybullet-data.yaml")
    ap.add_argument("--library", default="random_urdfs_dev")
    ap.add_argument("--first", type=int, default=0, help="the library's first object (0-based)")
    ap.add_argument("--count", type=int, default=100)
    ap.add_argument("--results", help="a tacframe bench objects results.json to split by outcome")
    one = ap.add_mutually_exclusive_group()
    one.add_argument("--object", metavar="NAME|PATH", help="measure this one object instead")
    one.add_argument("--bar", type=float, metavar="DEG",
                     help="measure a bar whose pinched faces taper by DEG instead")
    one.add_argument("--winkler", action="store_true",
                     help="print a gel layer's force centre under a tilted face instead")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    args = ap.parse_args()
    if args.winkler:
        print("a face tilted off the pad on a Winkler layer of the gel's stiffness: the force "
              "centre's distance inside the pad's edge (mm)")
        for force in (10.0, 20.0):
            print(f"{force:4.0f} N: " + ", ".join(
                f"{t}° {winkler_rim_mm(t, force):.1f}" for t in (0.5, 1.0, 2.0, 4.0)))
        return
    m = default_manager()
    cfg_path = engine_configs(args.engine)[args.scenario]
    if args.object is not None or args.bar is not None:
        with tempfile.TemporaryDirectory() as tmp:
            what, sets = args.object, args.overrides
            if args.bar is not None:
                what = str(Path(tmp) / "bar.obj")
                tapered_bar(Path(what), args.bar)
                sets = ["world.object_mass_kg=0.1", *sets]
            t = touches(m, cfg_path, what, {}, sets)
        name = args.object or f"a bar tapered by {args.bar}°"
        print(f"{args.engine}, {args.scenario}, {name}:")
        print(json.dumps(t, indent=1) if isinstance(t, dict) else t)
        return
    manifest = read_manifest(args.manifest)
    if args.library not in manifest:
        ap.error(f"--library {args.library!r}: the manifest has {', '.join(manifest)}")
    objects = manifest[args.library]["objects"][args.first:args.first + args.count]
    outcomes, off_axis = {}, {}
    if args.results:
        for r in json.load(open(args.results)):
            if r.get("scenario") == args.scenario and r.get("seed") == 1:
                outcomes[r["object"]] = outcome_class(r)
                off_axis[r["object"]] = r["outcome"] == "stopped" and off_axis_miss(r)
    rows, skipped = [], defaultdict(int)
    for i, (label, path, draw) in enumerate(objects, start=args.first):
        t = touches(m, cfg_path, path, episode_draw(1, i, draw), args.overrides)
        if isinstance(t, str):
            skipped[t] += 1
            continue
        t["outcome"] = outcomes.get(label, "")
        t["off_axis"] = off_axis.get(label, False)
        rows.append(t)
    print(f"{args.engine}, {args.scenario}, {args.library} {args.first}-"
          f"{args.first + len(objects) - 1}: "
          + (", ".join(f"{n} {k}" for k, n in skipped.items()) or "every object grasped"))
    print(f"{'all':22s}", summary(rows))
    by = defaultdict(list)
    for r in rows:
        if r["outcome"]:
            by[r["outcome"]].append(r)
    for name in sorted(by):
        print(f"{name:22s}", summary(by[name]))
    if by:
        print("successes / grasps (stalls ending off the pivot axis) by the line's tilt off the "
              "closing axis: after settling, and as the planner judged it (grasp.axis_tilt_deg)")
        for key, label in (("line_tilt_deg", "settled"), ("planned_tilt_deg", "planned")):
            cells = []
            for lo, hi in zip(TILT_BINS_DEG, TILT_BINS_DEG[1:]):
                inside = [r for r in rows if r["outcome"] and key in r and lo <= r[key] < hi]
                ok = sum(r["outcome"].startswith("success") for r in inside)
                off = sum(r["off_axis"] for r in inside)
                cells.append(f"{lo:g}-{hi:g}°: {ok}/{len(inside)} ({off})")
            print(f"  {label:8s}", " | ".join(cells))


if __name__ == "__main__":
    main()
