"""benchmarks/turn_axis.py on a MuJoCo episode: the turn it prints is the episode's."""
import importlib.util
import io
import math
from pathlib import Path

import pytest

pytest.importorskip("mujoco", reason="needs the mujoco extra")

from tacframe import config  # noqa: E402
from tacframe.host import Host  # noqa: E402
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]


def load():
    spec = importlib.util.spec_from_file_location("turn_axis", ROOT / "benchmarks" / "turn_axis.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_trace_ends_where_the_episode_scores_its_turn(tacframe_manager):
    """The eraser turned to its 30° target in the air, a line each cycle: the last line's turn
    about the pivot axis and about the others make up the episode's final error from the target,
    within a degree, and each step's axis has its angle and its tilt."""
    turn_axis = load()
    cfg = config.load(str(ROOT / "examples" / "mujoco-air.yaml"), tacframe_manager.registry,
                      ["world.object=board_eraser"], task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    out = io.StringIO()
    observer = turn_axis.TurnAxis(cfg.task["pivot_axis_hand"], 0.0, out)
    res = Host(cfg, tacframe_manager, seed=1, observers=[observer], quiet=True,
               handle_signals=False).run()
    assert res["outcome"] == "success", res
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("phase 0:")
    rows = [line.split() for line in lines[1:]]
    assert len(rows) >= 4
    t, grip, about, others = map(float, rows[-1][:4])
    assert 0.0 < grip <= 20.0
    assert abs(math.hypot(cfg.task["target_deg"] - about, others)
               - res["final_error_deg"]) < 1.0
    steps = [r for r in rows if len(r) > 4]
    assert steps
    for r in steps:
        angle, tilt = float(r[4]), float(r[5])
        assert angle >= turn_axis.MIN_TURN_DEG and 0.0 <= tilt <= 90.0
