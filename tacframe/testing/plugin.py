"""The pytest plugin (entry point ``pytest11: tacframe``): fixtures for tacframe tests."""
from __future__ import annotations

import os

import pytest

# Headless tests: MuJoCo picks its OpenGL platform when it is first imported, so choose EGL
# before any test imports it, unless there is a display or the user chose already.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

# sim_rig's engines: the world (and tactile, gripper, pose) driver name and the arm's.
ENGINES = {"pybullet": ("pybullet", "pybullet_floating"), "mujoco": ("mujoco", "mujoco_floating")}


def pytest_addoption(parser):
    group = parser.getgroup("tacframe")
    group.addoption("--tacframe-object", default="glue_bottle",
                    help="built-in object for the sim_rig fixture (default glue_bottle)")
    group.addoption("--tacframe-scenario", default="air", choices=("air", "contact"),
                    help="scenario for the sim_rig fixture (default air)")
    group.addoption("--tacframe-engine", default="pybullet", choices=tuple(ENGINES),
                    help="physics engine for the sim_rig fixture (default pybullet)")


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
def sim_rig(request, tacframe_manager, tmp_path):
    """An opened simulated rig (a Rig) for the object, scenario and engine chosen by marker or
    option; ``rig.world.advance(dt)`` is the simulated clock. Closed after the test."""
    from tacframe.rig import Rig
    node = request.node

    def chosen(name):
        marker = node.get_closest_marker(f"tacframe_{name}")
        return marker.args[0] if marker else request.config.getoption(f"--tacframe-{name}")
    obj, scenario, engine = chosen("object"), chosen("scenario"), chosen("engine")
    world, arm = ENGINES[engine]
    if world not in tacframe_manager.registry.names("world"):
        pytest.skip(f"the {engine} plugin is not installed")
    cfg_text = SIM_RIG.format(object=obj, scenario=scenario, world=world, arm=arm)
    path = tmp_path / "sim-rig.yaml"
    path.write_text(cfg_text)
    rig = Rig(_load(tacframe_manager, path, ()), tacframe_manager.registry)
    rig.build()
    rig.open()
    yield rig
    rig.close()


SIM_RIG = """
world: {{driver: {world}, object: {object}, scenario: {scenario}}}
tactile:
  left: {{driver: {world}, pad: left, R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}}
  right: {{driver: {world}, pad: right, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}}
gripper: {{driver: {world}}}
arm: {{driver: {arm}}}
pose: {{driver: {world}}}
task: {{scenario: {scenario}, target_deg: 30}}
"""
