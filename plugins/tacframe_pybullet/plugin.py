"""Entry point of the PyBullet plugin (group ``tacframe``, name ``pybullet``)."""
from __future__ import annotations

import tacframe
from tacframe import DriverSpec, Param
from tacframe.sim import engine_spec
from tacframe.sim.objects import check_object_params
from tacframe.sim.params import (ARM_LIMITS, GRIPPER_PARAMS, OBJECT_PARAMS, POSE_PARAMS,
                                 SCENE_PARAMS, TACTILE_PARAMS)

TACFRAME_PLUGIN_API = 1
# What the plugin needs beyond the core, and the extra that installs it.
TACFRAME_REQUIRES = {"pybullet": "tacframe[sim]"}

def _world(params, ctx):
    from tacframe_pybullet.world import PyBulletWorld
    return PyBulletWorld(params, ctx)


def _factory(name, module="drivers"):
    def make(params, ctx):
        import importlib
        return getattr(importlib.import_module(f"tacframe_pybullet.{module}"), name)(params, ctx)
    return make


# The engine's own parameters, then the scene and the object every engine shares.
WORLD_PARAMS = OBJECT_PARAMS[:1] + SCENE_PARAMS[:1] + (
    Param("gui", bool, False, "open PyBullet's GUI (needs a display)"),
    Param("time_step_s", float, 1.0 / 960.0, "fixed physics step (docs/simulation.md: the "
          "coarsest step at which the outcomes agree with 1/1920 s)", "s", min=1e-4, max=0.01),
    Param("solver_iterations", int, 60, "contact solver iterations per step", min=1),
    Param("solver_residual_threshold", float, 1e-7, "the solver stops iterating early once its "
          "least-squares residual falls below this (PyBullet's default); 0 always runs "
          "solver_iterations (docs/simulation.md: the time step)", min=0.0),
    Param("arm_max_force_n", float, 400.0, "force the floating base's constraint may use", "N",
          min=1.0),
    Param("pad_face_tiles", int, 4, "split each pad's face into N x N compliant tiles that "
          "share the gel's normal stiffness, with friction anchors, so that a face's load "
          "spreads over the pad as on the gel (docs/simulation.md: a tiled pad face); at most "
          "4, the 16 shapes a PyBullet compound keeps; 0: one rigid box, which touches a "
          "tilted facet at a corner and runs four to fifteen times faster", min=0, max=4),
) + SCENE_PARAMS[1:] + OBJECT_PARAMS[1:]


@tacframe.hookimpl
def tacframe_drivers():
    return [
        DriverSpec("world", "pybullet", _world, WORLD_PARAMS, "PyBullet world: table, object, hand",
                   check=check_object_params),
        DriverSpec("gripper", "pybullet", _factory("SimGripper"), GRIPPER_PARAMS,
                   "two force-controlled pads", world="pybullet"),
        DriverSpec("arm", "pybullet_floating", _factory("FloatingArm", "arms"), ARM_LIMITS,
                   "the hand on a constraint-driven floating base", world="pybullet"),
        DriverSpec("arm", "pybullet_panda", _factory("PandaArm", "arms"), ARM_LIMITS + (
            Param("base_position_m", list, [-0.5, 0.0, 0.0], "the Panda's base in the world",
                  "m", shape=(3,)),
            Param("position_gain", float, 0.3, "PyBullet's joint position gain", min=0.01,
                  max=1.0),
            Param("ik_iterations", int, 100, "IK iterations per physics step", min=1),),
                   "a Franka Panda (pybullet_data) carrying the hand, through IK",
                   world="pybullet"),
        DriverSpec("tactile", "pybullet", _factory("SimTactileSensor"), TACTILE_PARAMS,
                   "a Tac3D-like 20 x 20 marker gel on one pad", world="pybullet"),
        DriverSpec("pose", "pybullet", _factory("SimPoseSource"), POSE_PARAMS,
                   "ground-truth R_HO and slip", world="pybullet"),
    ]


@tacframe.hookimpl
def tacframe_engines():
    return [engine_spec("pybullet", __file__, "PyBullet: the rig with a floating arm")]
