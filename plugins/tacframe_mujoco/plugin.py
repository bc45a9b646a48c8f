"""Entry point of the MuJoCo plugin (group ``tacframe``, name ``mujoco``).

Its drivers take the PyBullet plugin's configuration keys (tacframe.sim.params) wherever they
mean the same thing; the world adds MuJoCo's own physics settings.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import tacframe
from tacframe import DriverSpec, Param
from tacframe.errors import ConfigError
from tacframe.sim import engine_spec
from tacframe.sim.objects import check_object_params
from tacframe.sim.params import (ARM_LIMITS, GRIPPER_PARAMS, OBJECT_PARAMS, POSE_PARAMS,
                                 SCENE_PARAMS, TACTILE_PARAMS)
from tacframe.sim.shape import collision_meshes

TACFRAME_PLUGIN_API = 1
# What the plugin needs beyond the core, and the extra that installs it.
TACFRAME_REQUIRES = {"mujoco": "tacframe[mujoco]"}


def _world(params, ctx):
    from tacframe_mujoco.world import MuJoCoWorld
    return MuJoCoWorld(params, ctx)


def _factory(name):
    def make(params, ctx):
        from tacframe_mujoco import drivers
        return getattr(drivers, name)(params, ctx)
    return make


def _solimp(value):
    ok = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    if not ok or not (0 < value[0] < 1 and 0 < value[1] < 1 and value[2] > 0):
        raise ValueError(f"expected [d0, dwidth, width] with 0 < d0, dwidth < 1 and width > 0 m, "
                         f"got {value!r}")


# MuJoCo's own parameters (docs/simulation.md: the MuJoCo study has why each default is).
ENGINE_PARAMS = (
    Param("gui", bool, False, "open MuJoCo's passive viewer (needs a display)"),
    Param("time_step_s", float, 1.0 / 960.0, "fixed physics step, 32 per 30 Hz cycle "
          "(docs/simulation.md: the MuJoCo study)", "s", min=1e-5, max=0.01),
    Param("cone", str, "elliptic", "friction cone: elliptic (exact Coulomb) or pyramidal",
          choices=("elliptic", "pyramidal")),
    Param("impratio", float, 10.0, "frictional to normal constraint impedance: above 1 a held "
          "object creeps less (the creep falls as 1/impratio)", min=1.0),
    Param("solver_iterations", int, 100, "the Newton solver's iteration cap per step", min=1),
    Param("solver_tolerance", float, 1e-8, "the solver stops once the cost improves by less",
          min=0.0),
    Param("noslip_iterations", int, 0, "iterations of MuJoCo's no-slip solver, which removes "
          "the creep its soft friction allows below the friction cone; 0: off", min=0),
    Param("contact_time_constant_s", float, 0.005, "the contacts' time constant (solref[0]), "
          "at least two time steps", "s", min=1e-5),
    Param("contact_damping_ratio", float, 1.0, "the contacts' damping ratio (solref[1])",
          min=0.0),
    Param("arm_time_constant_s", float, 0.005, "the floating arm's weld to its target: its "
          "time constant (solref[0], critically damped), at least two time steps", "s",
          min=1e-5),
    Param("contact_solimp", list, [0.9, 0.95, 0.001], "the contacts' impedance [d0, dwidth, "
          "width (m)] (MuJoCo's solimp)", shape=(3,), check=_solimp),
)

WORLD_PARAMS = OBJECT_PARAMS[:1] + SCENE_PARAMS[:1] + ENGINE_PARAMS + SCENE_PARAMS[1:] \
    + OBJECT_PARAMS[1:]


def _check_world(params: dict) -> None:
    """The object's keys (tacframe.sim.objects.check_object_params), and a URDF's collision
    meshes in the formats MuJoCo reads: OBJ and STL, not the Collada that PyBullet reads too."""
    check_object_params(params)
    name = params["object"]
    if not name.lower().endswith(".urdf"):
        return
    path = Path(name).expanduser()
    for where, found in collision_meshes(ET.parse(path).getroot(), path):
        if found is not None and found.suffix.lower() == ".dae":
            raise ConfigError(f"{path}: {where} is a Collada mesh, which MuJoCo does not read "
                              f"(PyBullet does); convert it to an OBJ or a binary STL",
                              key="world.object")


@tacframe.hookimpl
def tacframe_drivers():
    return [
        DriverSpec("world", "mujoco", _world, WORLD_PARAMS, "MuJoCo world: table, object, hand",
                   check=_check_world),
        DriverSpec("gripper", "mujoco", _factory("SimGripper"), GRIPPER_PARAMS,
                   "two force-controlled pads", world="mujoco"),
        DriverSpec("arm", "mujoco_floating", _factory("FloatingArm"), ARM_LIMITS,
                   "the hand welded to a mocap target", world="mujoco"),
        DriverSpec("tactile", "mujoco", _factory("SimTactileSensor"), TACTILE_PARAMS,
                   "a Tac3D-like 20 x 20 marker gel on one pad", world="mujoco"),
        DriverSpec("pose", "mujoco", _factory("SimPoseSource"), POSE_PARAMS,
                   "ground-truth R_HO and slip", world="mujoco"),
    ]


@tacframe.hookimpl
def tacframe_engines():
    return [engine_spec("mujoco", __file__, "MuJoCo: the rig with a floating arm")]
