"""The disturbances (tacframe.sim.disturbances) applied to the object in PyBullet."""
from __future__ import annotations

import numpy as np
import pybullet as pb

from tacframe.sim.disturbances import BodyState, Disturbance, load


def apply(world, items: list[Disturbance]) -> None:
    """Apply every active disturbance to the object for this physics step."""
    c, t = world.client, world.time_s
    pos, q = pb.getBasePositionAndOrientation(world.obj.body, physicsClientId=c)
    state = None
    for d in items:
        if not d.active(t):
            continue
        if state is None:
            v, w = pb.getBaseVelocity(world.obj.body, physicsClientId=c)
            state = BodyState(np.array(pos), np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3),
                              np.array(v), np.array(w), world.R_KO)
        f, tq, at = load(d, t, world.rng, state)
        if np.any(f):
            pb.applyExternalForce(world.obj.body, -1, f.tolist(), at.tolist(), pb.WORLD_FRAME,
                                  physicsClientId=c)
        if np.any(tq):
            pb.applyExternalTorque(world.obj.body, -1, tq.tolist(), pb.WORLD_FRAME,
                                   physicsClientId=c)
