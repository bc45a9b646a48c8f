"""tacframe-flaky against tacframe's conformance suite, and the example config end to end."""
from pathlib import Path

import numpy as np

from tacframe import config
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.testing import Harness, TactileSensorContract

ROOT = Path(__file__).resolve().parents[3]          # the tacframe repository
EXAMPLE = ROOT / "examples" / "flaky-sim.yaml"


def rig(*overrides):
    m = default_manager()
    cfg = config.load(EXAMPLE, m.registry, list(overrides), task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    r = Rig(cfg, m.registry)
    r.build()
    r.world.open()
    r.drivers["gripper"].open()
    return r


class TestFlakySensor(TactileSensorContract):
    def make(self):
        r = rig()
        return Harness(r.drivers["tactile.left"], lambda: r.world.advance(1 / 30), r.world.close)


def test_dropouts_are_flagged_and_latency_delays_delivery():
    r = rig("tactile.left.latency_s=0.1", "tactile.left.dropout_fraction=0.25")
    s = r.drivers["tactile.left"]
    s.open()
    seen = []
    for _ in range(20):
        r.world.advance(1 / 30)
        f = s.read()
        if f is not None:
            seen.append((r.world.time_s, f.timestamp_s, f.valid.mean()))
    r.world.close()
    lags = [now - ts for now, ts, _ in seen[3:]]
    assert min(lags) >= 0.1 - 1e-9 and 0.6 < np.mean([v for *_, v in seen]) < 0.9


def test_the_example_config_runs(run_config):
    result = run_config(str(EXAMPLE))
    assert result["cycles"] > 30 and result["outcome"] in ("success", "stopped", "slipped")
