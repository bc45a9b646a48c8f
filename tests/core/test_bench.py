"""The ablation bench: labels, table formatting against the paper, worker-count independence."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tacframe.bench_tables import PAPER, cell_label, format_tables, summarise, sweep_summary


ROOT = Path(__file__).resolve().parents[2]


def rec(s, o, g, outcome, modes=(), seed=1):
    return {"scenario": s, "object": o, "group": g, "outcome": outcome,
            "failure_modes": list(modes), "seed": seed}


def test_cell_labels():
    assert cell_label(rec("air", "mouse", "CG", "success")) == "ok"
    assert cell_label(rec("air", "mouse", "CG", "slipped", ["ST", "SL"])) == "ST&SL"
    assert cell_label(rec("air", "mouse", "CG", "slipped", ["SL"])) == "SL"
    assert cell_label(rec("air", "mouse", "CG", "stopped", ["ST"])) == "ST"
    assert cell_label(rec("air", "mouse", "CG", "aborted")) == "ABORT"


def test_tables_count_seeds_and_compare_with_the_paper():
    records = [rec("contact", "board_eraser", "NTO", "stopped", ["ST"], s) for s in (1, 2, 3)]
    records += [rec("contact", "board_eraser", "CG", "success", seed=s) for s in (1, 2)]
    records += [rec("contact", "board_eraser", "CG", "slipped", ["SL"], seed=3)]
    table = summarise(records, seeds=3)
    assert table["contact"]["board_eraser"]["NTO"] == "ST 3/3"
    assert table["contact"]["board_eraser"]["CG"] == "ok 2/3"
    text = format_tables(table)
    assert "| board eraser | ST 3/3 | - | - | - | ok 2/3 | | ST | ok | SL | ST&SL | ok |" in text
    assert "Agreement with the paper, cell by cell: 2/2" in text
    assert PAPER["air"]["stapler"][2] == "ST&SL"


def test_results_do_not_depend_on_the_worker_count(tmp_path):
    """On PyBullet's rigid pad box, the faster face: an episode's determinism on the default
    physics is tests/plugins/sim/test_engines.py's."""
    def bench(workers):
        out = tmp_path / f"w{workers}"
        r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "ablation", "--workers",
                            str(workers), "--objects", "glue_bottle,stapler", "--groups", "CG,NOA",
                            "--out", str(out), "--set", "task.budget_s=4",
                            "--set", "world.pad_face_tiles=0", "--no-plots"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        keep = ("object", "group", "scenario", "seed", "outcome", "final_error_deg", "cycles",
                "max_slip_mm", "final_force_n")
        return [{k: x[k] for k in keep} for x in json.loads((out / "results.json").read_text())]
    one, two = bench(1), bench(2)
    assert len(one) == 8 and one == two


def test_the_sweep_summary_counts_successes_reached_while_swinging_through():
    def ep(outcome, rate, held=False):
        r = rec("air", "glue_stick", "CG", outcome, () if outcome == "success" else ("ST",))
        r["phases"] = [{"final_rate_deg_s": rate}]
        r["held"] = held
        return r
    text = sweep_summary([ep("success", 3.0, True), ep("success", 450.0), ep("stopped", 500.0),
                          ep("success", 99.0, True)])
    assert "| air | CG | 3/4 = 75.0 % |" in text
    assert "| 2/4 = 50.0 % | [15.0 %, 85.0 %] |" in text          # held, beside the score
    assert "| air | glue stick | 3/4 | 2/4 | 1 |" in text  # the failure's rate does not count


def test_wilson_intervals_against_known_values():
    from tacframe.bench_tables import wilson
    lo, hi = wilson(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    lo, hi = wilson(95, 100)
    assert (round(lo, 4), round(hi, 4)) == (0.8882, 0.9785)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and round(hi, 4) == 0.2775
    assert wilson(10, 10)[1] == 1.0 and wilson(0, 0) == (0.0, 1.0)


def test_sweep_draws_are_reproducible_and_within_range():
    from tacframe.bench_sweep import SWEEP_RANGES, sweep_overrides
    a = [sweep_overrides(i, 7, SWEEP_RANGES) for i in range(20)]
    assert a == [sweep_overrides(i, 7, SWEEP_RANGES) for i in range(20)]
    for obj, draw, sets in a:
        assert all(lo <= draw[k] <= hi for k, (lo, hi) in SWEEP_RANGES.items())
        assert f"task.target_deg={draw['target_deg']!r}" in sets
        # every drawn value reaches the episode (the noise as tactile.*, the rest by name; the
        # initial q only when its ranges are not [0, 0]: test_bench_objects.py)
        for key in list(SWEEP_RANGES)[:9]:
            assert any(key in item for item in sets) or key == "disturbance_std_n", key


def test_adding_a_range_keeps_the_earlier_draws():
    from tacframe.bench_sweep import SWEEP_RANGES, sweep_draw
    fewer = dict(list(SWEEP_RANGES.items())[:7])      # before the centre of mass and stiffness
    for i in range(5):
        o_all, d_all = sweep_draw(i, 3, SWEEP_RANGES)
        o_few, d_few = sweep_draw(i, 3, fewer)
        assert o_all == o_few and {k: d_all[k] for k in fewer} == d_few


def test_the_example_ranges_file_holds_the_defaults():
    from tacframe.bench_sweep import SWEEP_RANGES, read_ranges
    path = ROOT / "examples" / "bench" / "sweep-ranges.yaml"
    assert read_ranges(str(path), SWEEP_RANGES) == SWEEP_RANGES


@pytest.mark.parametrize("body, where, message", [
    ("ranges:\n  mass_scale: [0.5, 1.5]\n", "2: ranges.mass_scale",
     "did you mean 'object_mass_scale'"),
    ("ranges:\n  noise_mm: [0, 0.01]\n  target_deg: [40, 20]\n", "3: ranges.target_deg",
     "LO 40 is above HI 20"),
    ("ranges:\n  target_deg: 30\n", "2: ranges.target_deg", "expected [LO, HI]"),
    ("range:\n  target_deg: [20, 40]\n", "1: range", "did you mean 'ranges'"),
])
def test_a_bad_ranges_file_exits_2_naming_the_file_line_and_key(tmp_path, body, where, message):
    f = tmp_path / "r.yaml"
    f.write_text(body)
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "sweep", "--episodes", "1",
                        "--ranges", str(f), "--out", str(tmp_path / "o"), "--no-plots"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    assert f"{f}:{where}" in r.stderr, r.stderr
    assert message in r.stderr


def test_a_ranges_file_sets_what_it_names_and_keeps_the_rest(tmp_path):
    from tacframe.bench_sweep import SWEEP_RANGES, read_ranges
    f = tmp_path / "r.yaml"
    f.write_text("ranges:\n  target_deg: [30, 30]\n")
    got = read_ranges(str(f), SWEEP_RANGES)
    assert got["target_deg"] == (30.0, 30.0)
    assert {k: v for k, v in got.items() if k != "target_deg"} == {
        k: v for k, v in SWEEP_RANGES.items() if k != "target_deg"}


def test_an_interrupted_bench_keeps_what_finished(tmp_path):
    import signal
    import time
    out = tmp_path / "b"
    # A job started in the background by a shell without job control inherits SIGINT ignored,
    # and Python then keeps it ignored: the bench gets Ctrl-C's default, as at a terminal.
    proc = subprocess.Popen([sys.executable, "-m", "tacframe", "bench", "ablation", "--workers", "1",
                             "--seeds", "3", "--out", str(out), "--no-plots"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    import os
    import re
    import select
    # The bar redraws with a carriage return, no newline: read what arrives, not lines.
    deadline = time.time() + 180
    seen = ""
    while time.time() < deadline and not re.search(r"\b[1-9]\d*/150", seen):   # one finished
        if select.select([proc.stderr], [], [], 1.0)[0]:
            seen += os.read(proc.stderr.fileno(), 65536).decode(errors="replace")
    assert re.search(r"\b[1-9]\d*/150", seen), seen
    proc.send_signal(signal.SIGINT)
    out_text, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in out_text
    records = json.loads((out / "results.json").read_text())
    assert 1 <= len(records) < 150


def test_ray_backend_gives_the_same_records(tmp_path):
    """The same episodes as Ray tasks and in the process pool (on PyBullet's rigid pad box, the
    faster face)."""
    pytest = __import__("pytest")
    pytest.importorskip("ray", reason="Ray is the optional extra [cluster]; not installed here")
    def bench(*extra):
        out = tmp_path / ("ray" if extra else "pool")
        r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "ablation", "--objects",
                            "glue_bottle,stapler", "--groups", "CG,NOA", "--workers", "2",
                            "--out", str(out), "--set", "task.budget_s=4",
                            "--set", "world.pad_face_tiles=0", "--no-plots", *extra],
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        keep = ("object", "group", "scenario", "seed", "outcome", "final_error_deg", "cycles")
        return [{k: x[k] for k in keep} for x in json.loads((out / "results.json").read_text())]
    assert bench() == bench("--ray")


@pytest.mark.parametrize("backend", ["pool", "ray"])
def test_a_config_error_in_an_episode_ends_the_bench_with_its_location(tmp_path, backend):
    """A mesh without its mass is found as its episode's config loads, in a worker process or a
    Ray task; the bench exits 2 with the error located as `tacframe check` gives it."""
    pytest.importorskip("pybullet", reason="needs the sim extra")
    if backend == "ray":
        pytest.importorskip("ray", reason="Ray is the optional extra [cluster]; not installed here")
    from tests.meshes import write_obj
    mesh = tmp_path / "box.obj"
    write_obj(mesh, [((0.1, 0.03, 0.05), (0, 0, 0))])
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "objects", str(mesh),
                        "--scenarios", "air", "--workers", "1", "--out", str(tmp_path / "b"),
                        *(["--ray"] if backend == "ray" else [])],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    line = next(l for l in r.stderr.replace("\r", "\n").splitlines() if "error:" in l)
    where, _, why = line.partition(": world.object_mass_kg: ")
    from tacframe.bench_engines import engine_configs
    config = engine_configs("pybullet")["air"]           # the engine's, which its plugin ships
    assert where.startswith(f"tacframe: error: {config}:"), line   # with its line
    assert why == f"{mesh}: a mesh carries no mass; set world.object_mass_kg", line
    assert "Traceback" not in r.stderr and "ray::" not in r.stderr, r.stderr


def test_each_episode_gets_its_plot_and_the_bar_counts(tmp_path):
    out = tmp_path / "p"
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "ablation", "--workers", "2",
                        "--objects", "glue_bottle", "--groups", "CG", "--out", str(out),
                        "--set", "task.budget_s=4"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    records = json.loads((out / "results.json").read_text())
    pngs = sorted(p.name for p in (out / "episodes").glob("*.png"))
    assert pngs == ["air-glue_bottle-CG-s1.png", "contact-glue_bottle-CG-s1.png"]
    assert all(rec["plot"].endswith(".png") for rec in records)
    assert not list((out / "episodes").glob("*.tmp")), "the temporary recordings are removed"
    assert "2/2" in r.stderr and "failed" in r.stderr          # the progress bar, on stderr


def test_a_sweep_on_a_two_node_ray_cluster_reproduces_the_local_outcomes(tmp_path):
    """A local two-node cluster (Ray's own test utility): the sweep's episodes run on both
    nodes and their records match the process pool's, seed for seed (on PyBullet's rigid pad
    box, the faster face)."""
    pytest = __import__("pytest")
    pytest.importorskip("ray", reason="Ray is the optional extra [cluster]; not installed here")
    from ray.cluster_utils import Cluster
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    cluster.add_node(num_cpus=1)
    try:
        cluster.wait_for_nodes()

        def sweep(*extra):
            out = tmp_path / ("ray" if extra else "pool")
            r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "sweep", "--episodes",
                                "4", "--scenarios", "air", "--workers", "2", "--no-plots",
                                "--set", "task.budget_s=3", "--set", "world.pad_face_tiles=0",
                                "--out", str(out), *extra],
                               capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, r.stderr
            return json.loads((out / "results.json").read_text())
        on_ray, local = sweep("--ray", cluster.address), sweep()
        keep = ("object", "scenario", "seed", "outcome", "final_error_deg", "cycles", "held")
        assert [{k: x[k] for k in keep} for x in on_ray] == [{k: x[k] for k in keep} for x in local]
        assert len({x["ray_node"] for x in on_ray}) == 2
    finally:
        cluster.shutdown()
