"""Tests that hold in every physics engine: each runs once per engine, on its example configs
(tacframe.bench_engines.ENGINES: examples/sim-*.yaml for PyBullet, examples/mujoco-*.yaml for
MuJoCo)."""
import pytest

from tacframe.bench_engines import ENGINES

from ..rigs import rig_factory


def example(engine: str, scenario: str) -> str:
    return ENGINES[engine][scenario]


@pytest.fixture(params=sorted(ENGINES))
def engine(request):
    pytest.importorskip(request.param, reason=f"needs the {request.param} extra")
    return request.param


@pytest.fixture
def rig(engine, tacframe_manager):
    """Open a rig of ``engine`` from its example config with overrides; closed after the test."""
    yield from rig_factory(tacframe_manager, lambda scenario: example(engine, scenario))
