import pytest

from tacframe.plugins import default_manager

from ..rigs import rig_factory


@pytest.fixture(scope="session")
def manager():
    return default_manager()


@pytest.fixture
def rig(manager):
    """Open a PyBullet rig from an example config with overrides; closed after the test."""
    yield from rig_factory(manager, lambda scenario: f"examples/sim-{scenario}.yaml")
