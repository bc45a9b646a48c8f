"""The pytest plugin (entry point ``pytest11: tacframe``): fixtures for tacframe tests."""
from __future__ import annotations

import os

import pytest

# Headless tests: MuJoCo picks its OpenGL platform when it is first imported, so choose EGL
# before any test imports it, unless there is a display or the user chose already.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_addoption(parser):
    group = parser.getgroup("tacframe")
    group.addoption("--tacframe-object", default="glue_bottle",
                    help="built-in object for the sim_rig fixture (default glue_bottle)")
    group.addoption("--tacframe-scenario", default="air", choices=("air", "contact"),
                    help="scenario for the sim_rig fixture (default air)")
    group.addoption("--tacframe-engine", default="pybullet",
                    help="physics engine for the sim_rig fixture, one a plugin provides "
                         "(default pybullet)")


def pytest_configure(config):
    config.addinivalue_line("markers", "tacframe_object(name): the object sim_rig builds")
    config.addinivalue_line("markers", "tacframe_scenario(name): the scenario sim_rig builds")
    config.addinivalue_line("markers", "tacframe_engine(name): the engine sim_rig builds on")


class SimClock:
    """A simulated clock that is also a SteppedWorld: ``time_s`` moves only when advanced."""

    def __init__(self, start_s: float = 0.0):
        self.time_s = start_s

    def open(self):
        pass

    def close(self):
        pass

    def advance(self, dt_s: float) -> None:
        if dt_s < 0:
            raise ValueError("a clock does not go backwards")
        self.time_s += dt_s


@pytest.fixture
def sim_clock():
    """A SimClock at t = 0: pass it as ``DriverContext(world=...)`` to drivers that read time."""
    return SimClock()


@pytest.fixture(scope="session")
def tacframe_manager():
    """Every installed tacframe plugin, loaded from its entry point."""
    from tacframe.plugins import default_manager
    return default_manager()


def _load(manager, path, overrides):
    from tacframe import config
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    return config.load(path, manager.registry, list(overrides), task_params=TASK_PARAMS,
                       phase_params=PHASE_PARAMS)


@pytest.fixture
def run_config(tacframe_manager):
    """run_config(path, *overrides, seed=0) -> the `tacframe run --json` result, in lock-step."""
    def run(path, *overrides, seed=0, observers=()):
        from tacframe.host import Host
        cfg = _load(tacframe_manager, path, overrides)
        return Host(cfg, tacframe_manager, seed=seed, observers=list(observers), quiet=True).run()
    return run


@pytest.fixture
def sim_rig(request, tacframe_manager):
    """An opened simulated rig (a Rig) for the object, scenario and engine chosen by marker or
    option: the engine's own config for the scenario (the one its benches run), with that
    object; ``rig.world.advance(dt)`` is the simulated clock. Closed after the test."""
    from tacframe.rig import Rig
    node = request.node

    def chosen(name):
        marker = node.get_closest_marker(f"tacframe_{name}")
        return marker.args[0] if marker else request.config.getoption(f"--tacframe-{name}")
    obj, scenario, engine = chosen("object"), chosen("scenario"), chosen("engine")
    registry = tacframe_manager.registry
    if engine in registry.unavailable_engines:
        pytest.skip(registry.unavailable_engines[engine])
    path = registry.engine(engine).configs[scenario]
    rig = Rig(_load(tacframe_manager, path, (f"world.object={obj}",)), registry)
    rig.build()
    rig.open()
    yield rig
    rig.close()

