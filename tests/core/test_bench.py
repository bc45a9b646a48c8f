"""The ablation bench: labels, table formatting against the paper, worker-count independence."""
import json
import subprocess
import sys

from tacframe.bench import PAPER, cell_label, format_tables, summarise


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
    def bench(workers):
        out = tmp_path / f"w{workers}"
        r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "ablation", "--workers",
                            str(workers), "--objects", "glue_bottle,stapler", "--groups", "CG,NOA",
                            "--out", str(out), "--set", "task.budget_s=4"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        keep = ("object", "group", "scenario", "seed", "outcome", "final_error_deg", "cycles",
                "max_slip_mm", "final_force_n")
        return [{k: x[k] for k in keep} for x in json.loads((out / "results.json").read_text())]
    one, two = bench(1), bench(2)
    assert len(one) == 8 and one == two
