"""Rigs for the MuJoCo tests, opened from the MuJoCo examples with overrides (and, to compare
with, from PyBullet's), and pybullet_data's files."""
from pathlib import Path

import pytest

from ..rigs import open_rig as _open_rig
from ..rigs import rig_factory


def open_rig(manager, scenario="air", *overrides, open_roles=("gripper",)):
    """A rig of examples/mujoco-{scenario}.yaml with its world and ``open_roles`` open."""
    return _open_rig(manager, f"examples/mujoco-{scenario}.yaml", overrides, open_roles)


@pytest.fixture
def rig(tacframe_manager):
    """make(scenario, *overrides): a MuJoCo rig, its world open; closed after the test."""
    yield from rig_factory(tacframe_manager, lambda scenario: f"examples/mujoco-{scenario}.yaml",
                           roles=())


@pytest.fixture
def pybullet_rig(tacframe_manager):
    """The same from PyBullet's examples, to compare with."""
    pytest.importorskip("pybullet", reason="needs the sim extra, to compare with PyBullet")
    yield from rig_factory(tacframe_manager, lambda scenario: f"examples/sim-{scenario}.yaml",
                           roles=())


def data_file(name):
    """A file of pybullet_data, which the URDF tests load in MuJoCo too."""
    import pybullet_data
    return str(Path(pybullet_data.getDataPath()) / name)
