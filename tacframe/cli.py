"""The command line. Exit codes come from :mod:`tacframe.errors`, mapped in one place."""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from typing import Sequence

import numpy as np

from tacframe import __version__
from tacframe.errors import EXIT_BY_OUTCOME, EXIT_USAGE, TacframeError, UsageError, exit_code_for


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse exits 2 with usage, which matches our contract
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="the YAML config")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a dotted key, the value parsed as YAML (repeatable)")


def build_parser(manager) -> argparse.ArgumentParser:
    parser = _Parser(prog="tacframe", description="Tactile in-hand reorientation framework.")
    parser.add_argument("--version", action="version", version=f"tacframe {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("run", help="run a task on the rig a config names")
    _config_args(p)
    p.add_argument("--seed", type=int, default=0, help="seed for simulation and noise (default 0)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--record", metavar="PATH", help="record the episode (needs a recorder plugin)")
    p.add_argument("--live", nargs="?", type=int, const=8765, default=None, metavar="PORT",
                   help="serve the episode live to Foxglove over WebSocket (extra [viz]; "
                        "port 8765 by default)")
    p.add_argument("--live-speed", type=float, default=1.0, metavar="X",
                   help="with --live, pace a simulated episode to X times real time (default "
                        "1; 0: as fast as it runs)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a config; exit 0, or 2 with the located error")
    _config_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("plugins", help="list plugins, their status, drivers and engines")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.set_defaults(func=cmd_plugins)

    p = sub.add_parser("probe", help="open each configured driver, read a few samples, close it")
    _config_args(p)
    p.add_argument("--frames", type=int, default=5, help="samples per driver (default 5)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    p.add_argument("--timeout", type=float, default=2.0, help="seconds to wait for each sample")
    p.set_defaults(func=cmd_probe)

    from tacframe import scaffold
    p = sub.add_parser("new-plugin", help="scaffold a third-party driver distribution")
    scaffold.configure(p)
    p.set_defaults(func=scaffold.run)

    from tacframe import bench
    p = sub.add_parser("bench", help="ablation bench in simulation (see `tacframe bench -h`)")
    bench.configure(p)
    p.set_defaults(func=bench.run)

    for spec in manager.commands:
        p = sub.add_parser(spec.name, help=spec.help)
        spec.configure(p)
        p.set_defaults(func=lambda args, _run=spec.run: _run(args))
    return parser


def _load(args, manager, require=()):
    from tacframe import config
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    return config.load(args.config, manager.registry, args.overrides, require=require,
                       task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)


RUN_REQUIRES = ("tactile", "gripper", "arm", "pose", "task")


def cmd_check(args, manager) -> int:
    cfg = _load(args, manager, RUN_REQUIRES)
    print(f"{args.config}: ok ({len(cfg.roles)} drivers, {len(cfg.task['phases'])} phase(s))",
          file=sys.stderr)
    return 0


def cmd_plugins(args, manager) -> int:
    infos = [i.as_json() for i in manager.infos]
    if args.json:
        print(json.dumps({"plugins": infos}))
        return 0
    for i in infos:
        drivers = ", ".join([f"{d['kind']}:{d['name']}" for d in i["drivers"]]
                            + [f"engine:{e}" for e in i["engines"]]) or "-"
        line = f"{i['name']:<12} {i['distribution']} {i['version']}  {i['status']}  {drivers}"
        print(line)
        if i["error"]:
            print(f"    error: {i['error']}")
    return 0


@contextlib.contextmanager
def _c_output_to_stderr():
    """While an episode runs, whatever is written to file descriptor 1 goes to stderr: engines
    print from C (PyBullet's URDF importer warns on stdout), and stdout carries the result alone
    (`run --json`: exactly one JSON object)."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def cmd_run(args, manager) -> int:
    from tacframe.host import Host
    cfg = _load(args, manager, RUN_REQUIRES)
    if args.live_speed < 0:
        raise UsageError(f"--live-speed {args.live_speed:g}: expected >= 0 (0: unpaced)")
    options = {"record": args.record, "live": args.live, "live_speed": args.live_speed,
               "config": cfg}
    observers = manager.observers_for(options)
    if args.record and not observers:
        raise UsageError("--record needs a recorder plugin; none is installed")
    with _c_output_to_stderr():
        host = Host(cfg, manager, seed=args.seed, observers=observers, quiet=args.quiet or False)
        result = host.run()
    picture = getattr(host.rig.world, "last_picture", None)
    if picture:
        result["picture"] = picture
    if args.json:
        print(json.dumps(result, default=_jsonable))
    else:
        held = ""
        phases = result.get("phases", [])
        if result["outcome"] == "success":
            why = "; ".join(ph.get("held_reason", "") for ph in phases)
            held = f"; held: {'yes' if result.get('held') else 'no'} ({why})"
        held = "".join(f"; went on {ph['went_on']['s']:.2f} s toward the target: "
                       f"{ph['went_on']['reason']}" for ph in phases if "went_on" in ph) + held
        error = result["final_error_deg"]
        # An episode that ended before its first cycle (a config error found as the drivers
        # were built, an object refused, a failed grasp) measured nothing to print.
        measured = "" if not result["cycles"] else (
            f" (final error {'not measured' if error is None else f'{error:.2f}°'}, "
            f"slip {result['max_slip_mm']} mm, {result['cycles']} cycles, "
            f"{result['duration_s']} s simulated/controller time, {result['wall_s']} s wall)")
        print(f"{result['outcome']}: {result['reason']}{measured}{held}")
        if result.get("grasp"):
            print(grasp_text(result["grasp"]))
    return result.get("exit_code", EXIT_BY_OUTCOME[result["outcome"]])


# A collision mesh denser than this is said to slow the physics. A 120 mm ellipsoid of 179 402
# vertices ran the air example at 0.07 times real time in PyBullet and 0.16 in MuJoCo, where a
# 120 mm box ran at 3 and 4.7 (tacframe 0.2.0.dev0, the AMD EPYC); the PyBullet data folder's
# objects hold 200-1200 points.
DENSE_COLLISION_POINTS = 20000


def grasp_text(grasp: dict) -> str:
    """A planned grasp as a run's record has it (a simulated world's ``grasp_report``): the
    section and the object as measured on a ``grasp:`` line, and how far inside each limit of
    the feasibility check it lies (tacframe.sim.feasibility.margins) on a ``limits:`` line."""
    m = grasp.get("margins") or {}
    cone = f" (the friction cone {m['friction_cone_deg']:g}°)" if m else ""
    text = (f"grasp: {grasp['width_mm']:g} mm across, pinched {grasp['pinch_deg']:g}° off the "
            f"faces' normals{cone}, its pivot axis {grasp['axis_tilt_deg']:g}° off the closing "
            f"axis")
    if grasp.get("turn_tilt_deg") is not None:
        text += f" (at most {grasp['turn_tilt_deg']:g}° as it turns to the target)"
    if grasp.get("roll_deg"):
        text += (f", closed across a direction {grasp['roll_deg']:g}° about the long axis from "
                 f"the narrowest")
    if grasp.get("end_deg"):
        text += ", the object laid out end for end"
    if grasp.get("start_tilt_deg") is not None:
        text += (f", its long axis tilted {grasp['start_tilt_deg']:g}° at the start (steeper, "
                 f"for the table's lever)")
    if obj := grasp.get("object"):
        size = " × ".join(f"{v:g}" for v in obj["size_mm"])
        text += f"; the object {size} mm, {obj['mass_kg'] * 1000:g} g"
        if obj.get("collision_points", 0) > DENSE_COLLISION_POINTS:
            text += (f"; its collision geometry holds {obj['collision_points']} points, which "
                     f"each physics step's contacts test, so it simulates many times slower "
                     f"than a simplified mesh or a convex decomposition (pybullet.vhacd) would")
    if m:
        text += (f"\nlimits: its weight {m['weight_n']:g} N of the {m['friction_hold_n']:g} N the "
                 f"pads hold at the grip's maximum")
        if m.get("friction_left", 1.0) < 0.995:
            text += (f" (the pinch leaves {m['friction_left']:.0%} of their friction for the "
                     f"object's own loads)")
        if "gravity_torque_nmm" in m:
            text += (f"; gravity's torque about the grasp {m['gravity_torque_nmm']:g} N·mm, "
                     f"which the pads' torsion ({m['torsion_at_min_nmm']:g}-"
                     f"{m['torsion_at_max_nmm']:g} N·mm over the grip's range) ")
            text += (f"matches at {m['breakaway_grip_n']:g} N: gripped less, it turns"
                     if m["breakaway_grip_n"] is not None else "cannot match at any grip")
        if "table_lever_mm" in m:
            text += (f"; the table pushes {m['table_lever_mm']:g} mm from the grasp, beyond "
                     f"r + s / μ = {m['table_lever_needed_mm']:g} mm needed")
            if grasp.get("lands"):
                text += (", and within it once the object has turned on its underside (no "
                         "straight section keeps the lever through the turn, either way round "
                         "or laid out steeper)")
    return text


def _jsonable(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def cmd_probe(args, manager) -> int:
    from tacframe.probe import probe
    cfg = _load(args, manager)
    report = probe(cfg, manager.registry, args.frames, args.timeout)
    if args.json:
        print(json.dumps(report, default=_jsonable))
    else:
        for role, entry in report["drivers"].items():
            print(f"{role} ({entry['driver']}):")
            for s in entry["samples"]:
                print("  " + "  ".join(f"{k}={_short(v)}" for k, v in s.items()))
            if entry.get("error"):
                print(f"  error: {entry['error']}")
            if entry.get("counters"):
                print(f"  counters: {entry['counters']}")
        if report.get("grasp"):
            print(grasp_text(report["grasp"]))
    return 0 if report["ok"] else 3


def _short(v):
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv: Sequence[str] | None = None) -> int:
    from tacframe.plugins import default_manager
    manager = default_manager()
    parser = build_parser(manager)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        if args.func in (cmd_run, cmd_check, cmd_plugins, cmd_probe):
            return args.func(args, manager)
        return args.func(args)
    except TacframeError as exc:
        print(f"tacframe: error: {exc}", file=sys.stderr)
        return exit_code_for(exc)
    except KeyboardInterrupt:
        print("tacframe: interrupted", file=sys.stderr)
        return exit_code_for(KeyboardInterrupt())


if __name__ == "__main__":
    sys.exit(main())
