"""Rigs for the MuJoCo tests, opened from the MuJoCo examples with overrides (and, to compare
with, from PyBullet's), and pybullet_data's files."""
from pathlib import Path

import pytest

from tacframe import config
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.rig import Rig


def open_rig(manager, scenario="air", *overrides, open_roles=("gripper",), examples="mujoco"):
    """A rig of ``examples/{examples}-{scenario}.yaml`` with its world and ``open_roles`` open."""
    cfg = config.load(f"examples/{examples}-{scenario}.yaml", manager.registry, list(overrides),
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    r = Rig(cfg, manager.registry)
    r.build()
    r.world.open()
    for role in open_roles:
        r.drivers[role].open()
    return r


def _factory(manager, examples):
    opened = []

    def make(scenario="air", *overrides):
        r = open_rig(manager, scenario, *overrides, open_roles=(), examples=examples)
        opened.append(r)
        return r
    yield make
    for r in opened:
        r.world.close()


@pytest.fixture
def rig(tacframe_manager):
    """make(scenario, *overrides): a MuJoCo rig, its world open; closed after the test."""
    yield from _factory(tacframe_manager, "mujoco")


@pytest.fixture
def pybullet_rig(tacframe_manager):
    """The same from PyBullet's examples, to compare with."""
    pytest.importorskip("pybullet", reason="needs the sim extra, to compare with PyBullet")
    yield from _factory(tacframe_manager, "sim")


def data_file(name):
    """A file of pybullet_data, which the URDF tests load in MuJoCo too."""
    import pybullet_data
    return str(Path(pybullet_data.getDataPath()) / name)
