"""``tacframe bench ablation`` (the paper's Tables I and II, in simulation, with many seeds) and
``tacframe bench sweep`` (randomised robustness, its draws in bench_sweep.py); ``tacframe bench
objects`` is in bench_objects.py, the scoring and tables in bench_tables.py.

Each episode is a full ``tacframe run`` of the scenario's config with ``world.object`` and
``task.ablation`` set, in a local process pool. Records do not depend on the worker count: each
episode is seeded by its own (object, group, scenario, seed) and runs alone in its process.
"""
from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tacframe.bench_sweep import SWEEP_RANGES, sweep_overrides, sweep_ranges
from tacframe.bench_tables import (GROUPS, OBJECTS, SCENARIOS, format_tables, held_summary,
                                   provenance, summarise, sweep_summary)

def run_episode(job: dict) -> dict:
    """One episode in a worker process."""
    from tacframe import config
    from tacframe.errors import ConfigError
    from tacframe.host import Host
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    from tacframe.plugins import default_manager
    m = default_manager()
    overrides = [f"world.object={job['object']}", f"task.ablation={job['group']}",
                 *job.get("draw_set", []), *job["set"]]
    from tacframe.bench_engines import job_config
    job = dict(job, config=job_config(job))
    try:
        cfg = config.load(job["config"], m.registry, overrides, require=(
            "tactile", "gripper", "arm", "pose", "task"), task_params=TASK_PARAMS,
            phase_params=PHASE_PARAMS)
    except ConfigError as exc:
        # The object bench: an object whose file no engine can build a rigid object from is
        # that object's record (not loaded), not the end of the bench; any other config error
        # is the bench's own and stops it.
        if "label" not in job or exc.key != "world.object":
            raise
        return _with_job({"outcome": "aborted", "reason": str(exc), "final_error_deg": None,
                          "max_slip_mm": 0.0, "failure_modes": [], "exit_code": 2,
                          "held": False, "cycles": 0, "duration_s": 0.0, "wall_s": 0.0}, job)
    observers = m.observers_for({"plot": job["plot"]}) if job.get("plot") else []
    result = Host(cfg, m, seed=job["seed"], quiet=True, handle_signals=False,
                  observers=observers).run()
    if job.get("plot") and Path(job["plot"]).exists():
        result["plot"] = job["plot"]
    return _with_job(result, job)


def _with_job(result: dict, job: dict) -> dict:
    """An episode's result with what the job was: object, group, scenario, seed, the config and
    the bench's own overrides (to reproduce it), and the object bench's library and draw."""
    result.update({k: job[k] for k in ("object", "group", "scenario", "seed")})
    result["config"], result["engine"] = job["config"], job.get("engine")
    result["set"] = list(job["set"])      # the bench's own --set overrides, to reproduce it
    if "label" in job:                   # the object bench: the manifest's name for the object
        result.update(object=job["label"], library=job["library"])
    phases = result.get("phases") or []
    if phases:
        result["final_rate_deg_s"] = phases[-1].get("final_rate_deg_s")
    if "draw" in job:
        result["draw"] = job["draw"]
    return result


def configure(p) -> None:
    from tacframe import bench_engines
    sub = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    a = sub.add_parser("ablation", help="5 objects x 5 groups x 2 scenarios, N seeds each")
    a.add_argument("--seeds", type=int, default=1, help="seeds per cell (default 1, as the paper)")
    bench_engines.add_run_options(a, "out/bench")
    a.add_argument("--objects", default=",".join(OBJECTS), help="comma-separated subset")
    a.add_argument("--groups", default=",".join(GROUPS), help="comma-separated subset")
    bench_engines.add_engine_options(a)
    a.add_argument("--no-plots", dest="plots", action="store_false",
                   help="skip the per-episode plot (DIR/episodes/*.png, about 0.5 s each)")
    w = sub.add_parser("sweep", help="randomised robustness: success rates with 95%% Wilson intervals")
    w.add_argument("--episodes", type=int, default=200, help="episodes per scenario and group")
    bench_engines.add_run_options(w, "out/sweep")
    w.add_argument("--groups", default="CG", help="comma-separated ablation groups (default CG)")
    w.add_argument("--ranges", dest="ranges_file", default=None, metavar="FILE",
                   help="the ranges from a YAML file "
                        "(examples/bench/sweep-ranges.yaml has the defaults)")
    w.add_argument("--range", dest="ranges", action="append", default=[], metavar="KEY=LO,HI",
                   help=f"override one range, after --ranges; keys: {', '.join(SWEEP_RANGES)}")
    w.add_argument("--seed", type=int, default=1, help="the sweep's seed")
    w.add_argument("--scenarios", default=",".join(SCENARIOS),
                   help="comma-separated (default contact,air)")
    bench_engines.add_engine_options(w)
    w.add_argument("--no-plots", dest="plots", action="store_false",
                   help="skip the per-episode plot (DIR/episodes/*.png, about 0.5 s each)")
    from tacframe import bench_objects
    bench_objects.configure(sub)
    bench_engines.configure(sub)


def run(args) -> int:
    if args.bench == "objects":
        from tacframe import bench_objects
        return bench_objects.run(args)
    if args.bench == "engines":
        from tacframe import bench_engines
        return bench_engines.run(args)
    return run_sweep(args) if args.bench == "sweep" else run_ablation(args)


def _execute(jobs: list[dict], workers: int, ray_address: str | None) -> tuple[list[dict], bool, float]:
    """Run the jobs in a process pool (or as Ray tasks); keep what finished on Ctrl-C."""
    from tacframe.extras import require
    tqdm = require("tqdm", "bench").tqdm
    records: list[dict] = []
    t0 = time.perf_counter()
    interrupted = False
    # On a terminal the bar redraws in place; in a log (CI) a line every 5 s at most.
    bar = tqdm(total=len(jobs), desc="bench", unit="episode", file=sys.stderr,
               mininterval=0.2 if sys.stderr.isatty() else 5.0, dynamic_ncols=True)

    def progress(i: int, ok: int) -> None:
        bar.set_postfix_str(f"{ok} ok, {i - ok} failed", refresh=False)
        bar.update(i - bar.n)
    try:
        if ray_address is not None:
            records = _execute_ray(jobs, workers, ray_address, progress)
        else:
            pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
            try:
                futures = [pool.submit(run_episode, j) for j in jobs]
                for i, fut in enumerate(as_completed(futures), 1):
                    records.append(fut.result())
                    progress(i, sum(r["outcome"] == "success" for r in records))
            except KeyboardInterrupt:
                # Episodes still running are lost anyway: stop their processes now rather than
                # wait for them (ProcessPoolExecutor has no public terminate before 3.14).
                for proc in list((getattr(pool, "_processes", None) or {}).values()):
                    proc.terminate()
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            pool.shutdown()
    except KeyboardInterrupt:
        interrupted = True
        bar.close()
        print("bench: interrupted; keeping the episodes that finished", file=sys.stderr)
    finally:
        bar.close()              # an error then prints on a line of its own
    key = lambda r: (SCENARIOS.index(r["scenario"]), r["object"], GROUPS.index(r["group"]), r["seed"])
    records.sort(key=key)
    return records, interrupted, time.perf_counter() - t0


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which keeps what finished and cancels the rest."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _execute_ray(jobs, workers, address, progress) -> list[dict]:
    from tacframe.errors import TacframeError, UsageError
    try:
        import ray
    except ImportError:
        raise UsageError("--ray needs the ray package: pip install 'tacframe[cluster]'") from None
    if address == "local":
        # address="local": a new Ray of its own, never a cluster already running on the machine
        ray.init(address="local", num_cpus=workers, include_dashboard=False,
                 ignore_reinit_error=True, log_to_driver=False)
    else:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    task = ray.remote(_ray_episode)
    pending = [task.remote(j) for j in jobs]
    records = []
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        try:
            records.extend(ray.get(done))
        except ray.exceptions.RayTaskError as exc:
            # tacframe's own error (a config error met in the task) as the process pool gives
            # it, not wrapped in the task's remote traceback
            if isinstance(exc.cause, TacframeError):
                raise exc.cause from None
            raise
        progress(len(records), sum(r["outcome"] == "success" for r in records))
    return records


def _ray_episode(job: dict) -> dict:
    """One episode as a Ray task; the record says which node ran it (``ray_node``)."""
    import ray
    record = run_episode(job)
    record["ray_node"] = ray.get_runtime_context().get_node_id()
    return record


def _plan_plots(jobs: list[dict], out: Path, plots: bool) -> None:
    """Make DIR (and DIR/episodes for the plots), and give each job its plot's path."""
    out.mkdir(parents=True, exist_ok=True)
    if not plots:
        return
    (out / "episodes").mkdir(exist_ok=True)
    for j in jobs:      # the object bench's objects by their file's stem
        name = Path(j.get("label", j["object"])).stem
        j["plot"] = str(out / "episodes" / f"{j['scenario']}-{name}-{j['group']}-s{j['seed']}.png")


def _check(groups, *counts):
    from tacframe.errors import UsageError
    bad = [g for g in groups if g not in GROUPS]
    if bad or any(c < 1 for c in counts):
        raise UsageError(f"groups must be among {GROUPS}; counts and --workers must be >= 1")


def ablation_jobs(objects, groups, seeds: int, configs: dict, overrides) -> list[dict]:
    """Every (scenario, object, group, seed) of the ablation bench, seeds 1..seeds."""
    return [{"object": o, "group": g, "scenario": s, "seed": seed, **configs[s],
             "set": list(overrides)}
            for s in SCENARIOS for o in objects for g in groups for seed in range(1, seeds + 1)]


def run_ablation(args) -> int:
    objects = [o for o in args.objects.split(",") if o]
    groups = [g for g in args.groups.split(",") if g]
    _check(groups, args.seeds, args.workers)
    out = Path(args.out)
    from tacframe.bench_engines import scenario_configs
    jobs = ablation_jobs(objects, groups, args.seeds, scenario_configs(args), args.overrides)
    _plan_plots(jobs, out, args.plots)
    records, interrupted, wall = _execute(jobs, args.workers, args.ray)
    header = (f"{len(records)} episodes, {args.seeds} seed(s) per cell, {args.workers} worker(s), "
              f"{wall:.1f} s wall{' (interrupted)' if interrupted else ''}\n\n")
    return _report(out, records, ablation_text(records, args.seeds, header), interrupted)


def ablation_text(records: list[dict], seeds: int, header: str = "") -> str:
    return (header + format_tables(summarise(records, seeds))
            + "\n### Success and held success\n\n" + held_summary(records))


def _report(out: Path, records: list[dict], text: str, interrupted: bool) -> int:
    """DIR/results.json and DIR/tables.md (after the provenance line), the tables printed; exit
    130 if interrupted."""
    (out / "results.json").write_text(json.dumps(records, indent=1, default=str))
    (out / "tables.md").write_text(provenance() + text)
    print(text)
    return 130 if interrupted else 0


def sweep_jobs(scenarios, groups, episodes: int, seed: int, ranges: dict, configs: dict,
               overrides) -> list[dict]:
    """The sweep's episodes: the same draws for every scenario and group (:func:`sweep_draw`)."""
    jobs = []
    for s in scenarios:
        for g in groups:
            for i in range(episodes):
                obj, draw, sets = sweep_overrides(i, seed, ranges)
                jobs.append({"object": obj, "group": g, "scenario": s, "seed": i,
                             **configs[s], "set": list(overrides),
                             "draw": draw, "draw_set": sets})
    return jobs


def run_sweep(args) -> int:
    from tacframe.errors import UsageError
    groups = [g for g in args.groups.split(",") if g]
    _check(groups, args.episodes, args.workers)
    ranges = sweep_ranges(args.ranges_file, args.ranges)
    scenarios = [s for s in args.scenarios.split(",") if s]
    if not scenarios or any(s not in SCENARIOS for s in scenarios):
        raise UsageError(f"--scenarios {args.scenarios!r}: expected among {', '.join(SCENARIOS)}")
    from tacframe.bench_engines import scenario_configs
    jobs = sweep_jobs(scenarios, groups, args.episodes, args.seed, ranges,
                      scenario_configs(args), args.overrides)
    out = Path(args.out)
    _plan_plots(jobs, out, args.plots)
    records, interrupted, wall = _execute(jobs, args.workers, args.ray)
    header = (f"robustness sweep: {len(records)} episodes, seed {args.seed}, ranges {ranges}, "
              f"{wall:.1f} s wall{' (interrupted)' if interrupted else ''}\n\n")
    return _report(out, records, header + sweep_summary(records), interrupted)
