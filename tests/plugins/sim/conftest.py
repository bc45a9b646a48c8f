"""Tests that hold in every physics engine: each runs once per engine a plugin provides, on the
configs its plugin ships (tacframe.registry.EngineSpec; examples/sim-*.yaml and
examples/mujoco-*.yaml link to PyBullet's and MuJoCo's)."""
import pytest

from tacframe.bench_engines import engine_configs
from tacframe.plugins import default_manager

from ..rigs import rig_factory

REGISTRY = default_manager().registry
ENGINES = sorted({*REGISTRY.engines, *REGISTRY.unavailable_engines})


def example(engine: str, scenario: str) -> str:
    return engine_configs(engine)[scenario]


@pytest.fixture(params=ENGINES)
def engine(request):
    if request.param in REGISTRY.unavailable_engines:
        pytest.skip(REGISTRY.unavailable_engines[request.param])
    return request.param


@pytest.fixture
def rig(engine, tacframe_manager):
    """Open a rig of ``engine`` from its example config with overrides; closed after the test."""
    yield from rig_factory(tacframe_manager, lambda scenario: example(engine, scenario))
