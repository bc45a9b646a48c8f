"""tacframe bench engines: the engines' cells side by side, their agreement and disagreements."""
import json
from pathlib import Path
import subprocess
import sys

import pytest

from tacframe.bench_engines import report


def rec(s, o, g, outcome, seed=1, modes=(), reason=""):
    return {"scenario": s, "object": o, "group": g, "outcome": outcome, "seed": seed,
            "failure_modes": list(modes), "reason": reason, "held": outcome == "success",
            "final_error_deg": 1.0, "max_slip_mm": 0.5}


def test_the_report_counts_agreement_and_lists_each_disagreeing_cell():
    a = [rec("contact", "mouse", "CG", "success", s) for s in (1, 2, 3)]
    a += [rec("air", "mouse", "CG", "success", s) for s in (1, 2, 3)]
    b = [rec("contact", "mouse", "CG", "success", s) for s in (1, 2)]
    b += [rec("contact", "mouse", "CG", "slipped", 3, ("SL",), "dropped: it slid 20.1 mm")]
    b += [rec("air", "mouse", "CG", "stopped", s, ("ST",), "no progress") for s in (1, 2, 3)]
    text = report(["pybullet", "mujoco"], {"pybullet": a, "mujoco": b}, {}, 3,
                  objects=["mouse"], groups=["CG"])
    assert "| mouse | ok 3/3 / ok 2/3 |" in text                  # same majority label: agree
    assert "| mouse | ok 3/3 / ST 3/3 * |" in text
    assert "Agreement, cell by cell (each engine's most frequent label): 1/2 = 50 %." in text
    assert "Episode by episode, mujoco against pybullet: the same label in 2/6." in text
    row = next(line for line in text.splitlines() if line.startswith("| air | mouse | CG |"))
    assert "ok 3" in row and "ST 3" in row and "seed 1: success" in row and "no progress" in row
    assert "| contact | mouse | CG |" not in text                  # agreeing cells are not listed


@pytest.mark.slow
def test_bench_engines_runs_both_engines_with_the_same_draws(tmp_path):
    pytest.importorskip("mujoco", reason="needs the mujoco extra")
    out = tmp_path / "engines"
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "engines", "--objects",
                        "glue_bottle", "--groups", "CG", "--seeds", "1", "--episodes", "2",
                        "--workers", "2", "--out", str(out), "--set", "task.budget_s=6"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    for engine in ("pybullet", "mujoco"):
        abl = json.loads((out / engine / "ablation" / "results.json").read_text())
        sweep = json.loads((out / engine / "sweep" / "results.json").read_text())
        assert len(abl) == 2 and len(sweep) == 4
        assert all(Path(x["config"]).parts[-3] == f"tacframe_{engine}" for x in abl)
    pb = json.loads((out / "pybullet" / "sweep" / "results.json").read_text())
    mj = json.loads((out / "mujoco" / "sweep" / "results.json").read_text())
    assert [x["draw"] for x in pb] == [x["draw"] for x in mj]
    text = (out / "report.md").read_text()
    assert "## The robustness sweep" in text and "Agreement, cell by cell" in text


def test_a_job_runs_its_engines_config_from_this_machines_install():
    """A Ray node's clone may lie elsewhere than the head's: a job names its engine, and each
    node runs the config that engine's plugin ships in its own install."""
    from tacframe.bench_engines import engine_configs, job_config
    here = engine_configs("pybullet")["contact"]
    assert job_config({"engine": "pybullet", "scenario": "contact",
                       "config": "/head/clone/plugins/tacframe_pybullet/configs/contact.yaml"}) \
        == here
    assert job_config({"engine": None, "scenario": "air", "config": "mine.yaml"}) == "mine.yaml"
