"""``tacframe bench objects``: the method on objects it was not developed on.

Every object, in every scenario and seed, is a full ``tacframe run`` of the scenario's config with
``world.object`` set to the object's URDF. Objects come from the command line or from a manifest
(``--manifest FILE``), a YAML file of libraries:

.. code-block:: yaml

    root: pybullet_data            # paths are relative to pybullet_data's folder, or to a folder
                                   # (relative to the manifest) given here
    draw:                          # per episode, uniform in [LO, HI]; every object unless it
      length_mm: [60, 220]         # says otherwise: the long side (world.object_length_mm)
      mass_kg: [0.03, 0.4]         # the total mass (world.object_mass_kg)
    libraries:
      named:
        objects: [jenga/jenga.urdf, {path: duck_vhacd.urdf, draw: {mass_kg: [0.05, 0.1]}}]
      random_dev:
        range: {pattern: "random_urdfs/{:03d}/{:03d}.urdf", first: 0, last: 499}
      random_heldout:
        range: {pattern: "random_urdfs/{:03d}/{:03d}.urdf", first: 500, last: 999}
        held_out: true             # run only when named with --library

A held-out library is there to report on, never to tune on: the bench runs it only when
``--library`` names it, and the tables say which libraries were held out. An episode's draw
depends on (seed, object) only, so the same object is the same in both scenarios and on any
worker count.
"""
from __future__ import annotations

from pathlib import Path

DRAW_KEYS = {"length_mm": "world.object_length_mm", "mass_kg": "world.object_mass_kg"}


def configure(sub) -> None:
    from tacframe.bench_engines import add_engine_options, add_run_options
    o = sub.add_parser("objects", help="every object of a manifest or the command line, in "
                                       "each scenario and seed: success, held success, refusals")
    o.add_argument("paths", nargs="*", metavar="PATH.urdf", help="URDF objects, as they are, "
                   "or bare meshes (.obj, .stl; with --set world.object_mass_kg=KG)")
    o.add_argument("--manifest", default=None, metavar="FILE|NAME",
                   help="libraries of objects with their draws: a file, or one tacframe ships "
                        f"by name ({', '.join(shipped_manifests())})")
    o.add_argument("--library", default=None, metavar="NAME[,NAME]",
                   help="the manifest's libraries to run (default: all but the held-out ones)")
    o.add_argument("--scenarios", default="air,contact", help="comma-separated (default air,contact)")
    o.add_argument("--seeds", type=int, default=1, help="seeds per object and scenario (default 1)")
    add_run_options(o, "out/objects")
    add_engine_options(o)
    o.add_argument("--plots", action="store_true", help="a plot per episode (DIR/episodes/*.png)")


# The manifests tacframe ships (examples/bench/ links to them), found by name from any folder.
MANIFESTS = Path(__file__).with_name("manifests")


def shipped_manifests() -> list[str]:
    return sorted(p.stem for p in MANIFESTS.glob("*.yaml"))


def manifest_path(given: str) -> str:
    """``--manifest``'s file: the path given, else the shipped manifest of that name."""
    if Path(given).is_file():
        return given
    shipped = MANIFESTS / f"{Path(given).name.removesuffix('.yaml')}.yaml"
    if shipped.is_file() and Path(given).parent == Path("."):
        return str(shipped)
    from tacframe.errors import UsageError
    raise UsageError(f"--manifest: no such file, {given}; the manifests tacframe ships, by name: "
                     f"{', '.join(shipped_manifests())}")


def _fail(path: str, key: str, message: str, text: str = ""):
    from tacframe.config import line_of
    from tacframe.errors import ConfigError
    return ConfigError(message, file=str(path), key=key, line=line_of(text, key) if text else None)


def _span(value, path: str, key: str, text: str) -> tuple[float, float]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2 or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
            or value[0] > value[1] or value[0] <= 0):
        raise _fail(path, key, f"expected [LO, HI], two positive numbers with LO <= HI, got "
                               f"{value!r}", text)
    return float(value[0]), float(value[1])


def _draw(section, path: str, key: str, text: str, base: dict) -> dict:
    from tacframe.params import did_you_mean
    if section is None:
        return dict(base)
    if not isinstance(section, dict):
        raise _fail(path, key, "expected a mapping of draws", text)
    out = dict(base)
    for k, v in section.items():
        if k not in DRAW_KEYS:
            raise _fail(path, f"{key}.{k}", f"unknown draw{did_you_mean(str(k), DRAW_KEYS)}; "
                                            f"draws: {', '.join(DRAW_KEYS)}", text)
        out[k] = _span(v, path, f"{key}.{k}", text)
    return out


def _root(data: dict, path: str, text: str) -> Path:
    root = data.get("root", ".")
    if root == "pybullet_data":
        try:
            import pybullet_data
        except ImportError:
            raise _fail(path, "root", "root: pybullet_data needs the pybullet package (the "
                                      "simulation extra)", text) from None
        return Path(pybullet_data.getDataPath())
    if not isinstance(root, str):
        raise _fail(path, "root", f"expected pybullet_data or a folder, got {root!r}", text)
    return (Path(path).parent / root).resolve()


def read_manifest(path: str) -> dict:
    """{library: {"held_out": bool, "objects": [(label, absolute path, draw)]}}."""
    from tacframe.config import read_yaml
    from tacframe.params import did_you_mean
    data, text = read_yaml(path)
    for top in data:
        if top not in ("root", "draw", "libraries"):
            raise _fail(path, str(top), f"unknown key{did_you_mean(str(top), ['root', 'draw', 'libraries'])}"
                                        "; a manifest holds root, draw and libraries", text)
    root = _root(data, path, text)
    base = _draw(data.get("draw"), path, "draw", text, {})
    libs = data.get("libraries")
    if not isinstance(libs, dict) or not libs:
        raise _fail(path, "libraries", "expected a mapping NAME: {objects: [...]} or "
                                       "{range: {...}}", text)
    out = {}
    for name, lib in libs.items():
        key = f"libraries.{name}"
        if not isinstance(lib, dict):
            raise _fail(path, key, "expected a mapping with objects or range", text)
        draw = _draw(lib.get("draw"), path, f"{key}.draw", text, base)
        entries = []
        if "range" in lib:
            r = lib["range"]
            try:
                entries = [r["pattern"].format(i, i) for i in range(int(r["first"]),
                                                                     int(r["last"]) + 1)]
            except (KeyError, TypeError, ValueError, IndexError) as exc:
                raise _fail(path, f"{key}.range", f"expected {{pattern, first, last}}: {exc}",
                            text) from None
        for i, item in enumerate(lib.get("objects") or []):
            if isinstance(item, str):
                entries.append(item)
            elif isinstance(item, dict) and isinstance(item.get("path"), str):
                entries.append((item["path"], _draw(item.get("draw"), path,
                                                    f"{key}.objects.{i}.draw", text, draw)))
            else:
                raise _fail(path, f"{key}.objects.{i}", "expected a path or {path, draw}", text)
        if not entries:
            raise _fail(path, key, "the library has no objects", text)
        objects = []
        for e in entries:
            rel, d = (e, draw) if isinstance(e, str) else e
            full = root / rel
            if not full.is_file():
                raise _fail(path, key, f"no URDF file at {full}", text)
            objects.append((rel, str(full), d))
        out[str(name)] = {"held_out": bool(lib.get("held_out", False)), "objects": objects}
    return out


def episode_draw(seed: int, index: int, draw: dict) -> dict:
    """The drawn values of object ``index`` for ``seed`` (the same in every scenario)."""
    import numpy as np
    rng = np.random.default_rng([seed, index, 19])
    return {k: float(rng.uniform(*draw[k])) for k in DRAW_KEYS if k in draw}


def run(args) -> int:
    from tacframe.bench import _execute, _plan_plots, _report
    from tacframe.bench_tables import objects_summary
    from tacframe.errors import UsageError
    scenarios = [s for s in args.scenarios.split(",") if s]
    if any(s not in ("air", "contact") for s in scenarios) or not scenarios:
        raise UsageError(f"--scenarios {args.scenarios!r}: expected air, contact or both")
    if args.seeds < 1 or args.workers < 1:
        raise UsageError("--seeds and --workers must be >= 1")
    libraries: dict = {}
    if args.paths:
        for p in args.paths:
            if not Path(p).is_file():
                raise UsageError(f"no object file at {p}")
        libraries["command line"] = {"held_out": False, "objects": [
            (p, str(Path(p).resolve()), {}) for p in args.paths]}
    if args.manifest:
        manifest = read_manifest(manifest_path(args.manifest))
        wanted = args.library.split(",") if args.library else [
            n for n, lib in manifest.items() if not lib["held_out"]]
        for n in wanted:
            if n not in manifest:
                raise UsageError(f"--library {n!r}: the manifest's libraries are "
                                 f"{', '.join(manifest)}")
            libraries[n] = manifest[n]
    elif args.library:
        raise UsageError("--library needs --manifest")
    if not libraries:
        raise UsageError("name URDF files or --manifest FILE")
    from tacframe.bench_engines import scenario_configs
    configs = scenario_configs(args)
    jobs = []
    index = 0
    for lib_name, lib in libraries.items():
        for label, full, draw in lib["objects"]:
            for seed in range(1, args.seeds + 1):
                values = episode_draw(seed, index, draw)
                sets = [f"{DRAW_KEYS[k]}={v!r}" for k, v in values.items()]
                for s in scenarios:
                    jobs.append({"object": full, "label": label, "library": lib_name,
                                 "group": "CG", "scenario": s, "seed": seed,
                                 **configs[s], "set": list(args.overrides),
                                 "draw": values, "draw_set": sets})
            index += 1
    out = Path(args.out)
    _plan_plots(jobs, out, args.plots)
    records, interrupted, wall = _execute(jobs, args.workers, args.ray)
    held_out = [n for n, lib in libraries.items() if lib["held_out"]]
    header = (f"object bench: {len(records)} episodes, libraries {', '.join(libraries)}"
              f"{' (held out: ' + ', '.join(held_out) + ')' if held_out else ''}, "
              f"{args.seeds} seed(s), {args.workers} worker(s), {wall:.1f} s wall"
              f"{' (interrupted)' if interrupted else ''}\n\n")
    return _report(out, records, header + objects_summary(records), interrupted)
