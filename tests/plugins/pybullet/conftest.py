import pytest

from tacframe import config
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig


@pytest.fixture(scope="session")
def manager():
    return default_manager()


@pytest.fixture
def rig(manager):
    """Open a PyBullet rig from an example config with overrides; closed after the test."""
    opened = []

    def make(scenario="air", *overrides):
        cfg = config.load(f"examples/sim-{scenario}.yaml", manager.registry, list(overrides),
                          task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
        r = Rig(cfg, manager.registry)
        r.build()
        r.open()
        opened.append(r)
        return r
    yield make
    for r in opened:
        r.close()
