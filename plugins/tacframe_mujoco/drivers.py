"""Gripper, floating arm, tactile sensors and pose source on the MuJoCo world.

The drivers' behaviour is the simulated rig's (tacframe.sim.drivers); this is MuJoCo's side of it.
"""
from __future__ import annotations

import numpy as np

from tacframe.errors import world_needed
from tacframe.sim.drivers import ForceGripper, GelSensor, PoseSource, TrackingArm
from tacframe.sim.hand import LEFT, RIGHT
from tacframe_mujoco.world import MuJoCoWorld


def _world(ctx, role: str) -> MuJoCoWorld:
    if not isinstance(ctx.world, MuJoCoWorld):
        raise world_needed("mujoco", role)
    return ctx.world


class SimGripper(ForceGripper):
    """Two force-controlled pads: force actuators on the pads' prismatic joints."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))

    def _drive(self, force_n: float) -> None:
        self.world._drive_pads(force_n)

    def pad_forces_n(self) -> tuple[float, float]:
        return self.world.pad_normal_force(LEFT), self.world.pad_normal_force(RIGHT)

    def opening_m(self) -> float:
        return self.world.opening_m()


class FloatingArm(TrackingArm):
    """The hand welded to a mocap target that follows the commanded pose."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))

    def _follow(self, pos, R: np.ndarray) -> None:
        self.world.set_hand_target(pos, R)


class SimTactileSensor(GelSensor):
    """The gel on one pad, fed with MuJoCo's contacts on it: each point's position, and the
    whole contact force on the pad (normal and friction, from the contact frame)."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))

    def contacts_C(self, o_C: np.ndarray, R_GC: np.ndarray):
        pos, normal, force, fn = self.world.pad_contacts(self.side)
        if not len(fn):
            return np.zeros((0, 2)), np.zeros((0, 3)), np.zeros(3)
        x = (pos - o_C) @ R_GC * 1000.0
        force = force @ R_GC
        pressing = force[:, 2] < 0
        normal_C = None
        if self.normals:
            surface = self.world.surface_normals(pos[pressing], normal[pressing])
            normal_C = fn[pressing] @ surface @ R_GC
        return x[pressing, :2], force[pressing], normal_C


class SimPoseSource(PoseSource):
    """Ground truth R_HO and the macroscopic slip (tacframe.sim.drivers.PoseSource)."""

    def __init__(self, params: dict, ctx):
        super().__init__(params, ctx, _world(ctx, ctx.role))
