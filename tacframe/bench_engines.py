"""The engines the benches run on (``--engine``: the configs each engine's plugin ships,
:class:`tacframe.registry.EngineSpec`), and ``tacframe bench engines``: the ablation bench and
the robustness sweep in each physics engine, with the same seeds and draws, and their cells side
by side.

Writes DIR/ENGINE/ablation and DIR/ENGINE/sweep (results.json and tables.md, as the benches do)
and DIR/report.md: the ablation cells of every engine with their agreement cell by cell and
episode by episode, success and held success with Wilson intervals, the sweep's rates and how
many of its episodes end the same, and every disagreeing cell with its episodes' outcomes, for
tracing. The mechanisms behind the disagreements are in docs/simulation.md ("Two engines").
"""
from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

from tacframe.bench_tables import GROUPS, OBJECTS, SCENARIOS, cell_label, rate, summarise

# The engine every bench runs on unless told, and the engines `bench engines` compares, the first
# the reference.
DEFAULT_ENGINE = "pybullet"
DEFAULT_ENGINES = "pybullet,mujoco"


def engine_configs(name: str) -> dict:
    """The config each scenario runs on the installed engine ``name`` (a UsageError names the
    installed engines, or what to install)."""
    from tacframe.plugins import default_manager
    return dict(default_manager().registry.engine(name).configs)


def add_engine_options(p) -> None:
    """``--engine`` and the per-scenario configs, for every bench."""
    p.add_argument("--engine", default=DEFAULT_ENGINE,
                   help=f"the physics engine, by the configs its plugin ships (`tacframe plugins` "
                        f"lists the installed ones); default {DEFAULT_ENGINE}")
    p.add_argument("--config-air", default=None, help="the air scenario's config (wins over "
                   "--engine)")
    p.add_argument("--config-contact", default=None, help="the contact scenario's config (wins "
                   "over --engine)")


def add_run_options(p, out: str, set_help: str = "override a config key in every episode, the "
                    "value parsed as YAML (repeatable)") -> None:
    """``--workers``, ``--out`` (default ``out``), ``--set`` and ``--ray``, for every bench."""
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="episodes run at once (default: the machine's cores)")
    p.add_argument("--out", default=out, help=f"the directory the bench writes its results to "
                   f"(default {out})")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help=set_help)
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="run the episodes as Ray tasks (extra [cluster]); a local Ray by default")


def scenario_configs(args) -> dict:
    """What each scenario's episodes run, as the jobs carry it: ``{"config": path, "engine":
    name}``, --config-air/--config-contact (engine None), else --engine's own config, which
    each worker finds in its own install (:func:`job_config`)."""
    given = {"air": args.config_air, "contact": args.config_contact}
    base = {} if all(given.values()) else engine_configs(args.engine)
    return {s: {"config": given[s], "engine": None} if given[s] else
            {"config": base[s], "engine": args.engine} for s in given}


def job_config(job: dict) -> str:
    """The config a job runs on this machine: its engine's own for its scenario, wherever this
    machine installed it (a Ray node's clone may lie elsewhere than the head's), else its path."""
    if job.get("engine"):
        return engine_configs(job["engine"])[job["scenario"]]
    return job["config"]



def configure(sub) -> None:
    e = sub.add_parser("engines", help="the ablation bench and the sweep in each engine, side "
                                       "by side: agreement, Wilson intervals, disagreements")
    e.add_argument("--engines", default=DEFAULT_ENGINES,
                   help=f"comma-separated, the first is the reference (default "
                        f"{DEFAULT_ENGINES})")
    e.add_argument("--seeds", type=int, default=5, help="ablation seeds per cell (default 5)")
    e.add_argument("--objects", default=",".join(OBJECTS), help="comma-separated subset")
    e.add_argument("--groups", default=",".join(GROUPS), help="comma-separated subset")
    e.add_argument("--episodes", type=int, default=200,
                   help="sweep episodes per scenario (default 200; 0 skips the sweep)")
    add_run_options(e, "out/engines", "override a config key in every episode of every engine "
                    "(a key both engines' drivers take; repeatable)")


def run(args) -> int:
    from tacframe.bench import _check, _execute, _report, ablation_jobs, ablation_text, sweep_jobs
    from tacframe.bench_sweep import SWEEP_RANGES
    from tacframe.bench_tables import sweep_summary
    from tacframe.errors import UsageError
    engines = [e for e in args.engines.split(",") if e]
    if len(set(engines)) < 2:
        raise UsageError(f"--engines: two or more engines, comma-separated (got {args.engines!r})")
    configs_of = {e: {s: {"config": c, "engine": e} for s, c in engine_configs(e).items()}
                  for e in engines}
    objects = [o for o in args.objects.split(",") if o]
    groups = [g for g in args.groups.split(",") if g]
    _check(groups, args.seeds, args.workers)
    out = Path(args.out)
    ablation, sweep, interrupted = {}, {}, False
    for engine in engines:
        configs = configs_of[engine]
        jobs = ablation_jobs(objects, groups, args.seeds, configs, args.overrides)
        d = out / engine / "ablation"
        d.mkdir(parents=True, exist_ok=True)
        records, stop, wall = _execute(jobs, args.workers, args.ray)
        _report(d, records, ablation_text(records, args.seeds, f"{engine}, {wall:.1f} s wall\n\n"),
                stop)
        ablation[engine], interrupted = records, interrupted or stop
        if args.episodes > 0 and not interrupted:
            jobs = sweep_jobs(SCENARIOS, ["CG"], args.episodes, 1, SWEEP_RANGES, configs,
                              args.overrides)
            d = out / engine / "sweep"
            d.mkdir(parents=True, exist_ok=True)
            records, stop, wall = _execute(jobs, args.workers, args.ray)
            _report(d, records, f"{engine}, {wall:.1f} s wall\n\n" + sweep_summary(records), stop)
            sweep[engine], interrupted = records, interrupted or stop
        if interrupted:
            break
    text = report(engines, ablation, sweep, args.seeds, objects, groups)
    (out / "report.md").write_text(text)
    print(text)
    return 130 if interrupted else 0


def _error(error_deg) -> str:
    """An episode's final error for a table cell; an episode that never measured one says so."""
    return "no error measured" if error_deg is None else f"{error_deg:.1f}°"


def _episode_key(r: dict) -> tuple:
    return r["scenario"], r["object"], r["group"], r["seed"]


def report(engines: list[str], ablation: dict, sweep: dict, seeds: int, objects=OBJECTS,
           groups=GROUPS) -> str:
    """The engines' cells side by side (the first engine is the reference)."""
    ref = engines[0]
    tables = {e: summarise(ablation[e], seeds) for e in engines if e in ablation}
    lines = [f"# {' and '.join(engines)}: the ablation bench ({seeds} seed(s) per cell) and the "
             f"sweep, side by side", ""]
    disagreeing = []
    for s, title in (("contact", "Table I, with object-environment contact"),
                     ("air", "Table II, without environment contact")):
        lines += [f"## {title}", "", "Each cell: " + " / ".join(tables) + "; * where they "
                  "differ.", "", "| object | " + " | ".join(groups) + " |",
                  "|---" * (len(groups) + 1) + "|"]
        for o in objects:
            cells = []
            for g in groups:
                labels = [tables[e][s][o][g] for e in tables]
                heads = {x.split(" ")[0] for x in labels}
                differ = len(heads) > 1
                if differ:
                    disagreeing.append((s, o, g))
                cells.append(" / ".join(labels) + (" *" if differ else ""))
            lines.append(f"| {o.replace('_', ' ')} | " + " | ".join(cells) + " |")
        lines.append("")
    cells = len(SCENARIOS) * len(objects) * len(groups)
    lines.append(f"Agreement, cell by cell (each engine's most frequent label): "
                 f"{cells - len(disagreeing)}/{cells} = "
                 f"{100 * (cells - len(disagreeing)) / cells:.0f} %.")
    for e in engines[1:]:
        if e in ablation and ref in ablation:
            same, n = _same_outcomes(ablation[ref], ablation[e])
            lines.append(f"Episode by episode, {e} against {ref}: the same label in {same}/{n}.")
    lines += ["", "## Success and held success, ablation bench", "",
              "| scenario | group | " + " | ".join(f"{e} success | {e} held" for e in ablation)
              + " |", "|---|---|" + "---|---|" * len(ablation)]
    for s in SCENARIOS:
        for g in groups:
            row = []
            for e in ablation:
                rs = [r for r in ablation[e] if r["scenario"] == s and r["group"] == g]
                ok = sum(r["outcome"] == "success" for r in rs)
                held = sum(bool(r.get("held")) for r in rs)
                row += [rate(ok, len(rs)), rate(held, len(rs))]
            lines.append(f"| {s} | {g} | " + " | ".join(row) + " |")
    if sweep:
        lines += ["", "## The robustness sweep (CG, the same draws in every engine)", "",
                  "| scenario | " + " | ".join(f"{e} success | {e} held" for e in sweep) + " |",
                  "|---|" + "---|---|" * len(sweep)]
        for s in SCENARIOS:
            row = []
            for e in sweep:
                rs = [r for r in sweep[e] if r["scenario"] == s]
                ok = sum(r["outcome"] == "success" for r in rs)
                held = sum(bool(r.get("held")) for r in rs)
                row += [rate(ok, len(rs)), rate(held, len(rs))]
            lines.append(f"| {s} | " + " | ".join(row) + " |")
        for e in engines[1:]:
            if e in sweep and ref in sweep:
                same, n = _same_outcomes(sweep[ref], sweep[e])
                lines.append(f"\nEpisode by episode, {e} against {ref}: the same outcome in "
                             f"{same}/{n}.")
    lines += ["", "## The disagreeing cells", "",
              "Their mechanisms: docs/simulation.md, \"Two engines\".", "",
              "| scenario | object | group | " + " | ".join(f"{e}: outcomes" for e in tables)
              + " | a differing episode (" + " / ".join(tables) + ") |",
              "|---|---|---|" + "---|" * (len(tables) + 1)]
    for s, o, g in disagreeing:
        by = {e: sorted((r for r in ablation[e] if (r["scenario"], r["object"], r["group"])
                         == (s, o, g)), key=lambda r: r["seed"]) for e in tables}
        outcomes = [", ".join(f"{k} {v}" for k, v in Counter(cell_label(r) for r in by[e]).items())
                    for e in tables]
        example = ""
        for rs in zip(*by.values()):
            if len({cell_label(r) for r in rs}) > 1:
                example = f"seed {rs[0]['seed']}: " + " / ".join(
                    f"{r['outcome']} ({str(r.get('reason', '')).replace('|', '/')}, "
                    f"{_error(r.get('final_error_deg'))}, "
                    f"{r.get('max_slip_mm', 0.0):.1f} mm)" for r in rs)
                break
        lines.append(f"| {s} | {o.replace('_', ' ')} | {g} | " + " | ".join(outcomes)
                     + f" | {example} |")
    return "\n".join(lines) + "\n"


def _same_outcomes(a: list[dict], b: list[dict]) -> tuple[int, int]:
    """How many episodes (the same scenario, object, group and seed) end with the same label."""
    index = {_episode_key(r): cell_label(r) for r in a}
    pairs = [(index[_episode_key(r)], cell_label(r)) for r in b if _episode_key(r) in index]
    return sum(x == y for x, y in pairs), len(pairs)
