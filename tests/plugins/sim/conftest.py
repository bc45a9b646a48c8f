"""Tests that hold in every physics engine: each runs once per engine, on its example configs
(examples/sim-*.yaml for PyBullet, examples/mujoco-*.yaml for MuJoCo)."""
import pytest

from tacframe import config
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.rig import Rig

# The engine's package, and its example configs' prefix.
ENGINES = {"pybullet": ("pybullet", "sim"), "mujoco": ("mujoco", "mujoco")}


def example(engine: str, scenario: str) -> str:
    return f"examples/{ENGINES[engine][1]}-{scenario}.yaml"


@pytest.fixture(params=sorted(ENGINES))
def engine(request):
    module, _ = ENGINES[request.param]
    pytest.importorskip(module, reason=f"needs the {request.param} extra")
    return request.param


@pytest.fixture
def rig(engine, tacframe_manager):
    """Open a rig of ``engine`` from its example config with overrides; closed after the test."""
    opened = []

    def make(scenario="air", *overrides):
        cfg = config.load(example(engine, scenario), tacframe_manager.registry, list(overrides),
                          task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
        r = Rig(cfg, tacframe_manager.registry)
        r.build()
        r.open()
        opened.append(r)
        return r
    yield make
    for r in opened:
        r.close()
