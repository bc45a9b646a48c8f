"""The built-in objects in PyBullet, from the engine-independent description
(tacframe.sim.objects), and URDF objects (urdf_object.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data

from tacframe.errors import ConfigError
from tacframe.sim.objects import (INNER_DAMPING_N_S_M, INNER_FRICTION_N, INNER_RADIUS_M,
                                  ObjectSpec, ellipsoid_vertices, nominal_com_m, prism_vertices,
                                  stapler_boxes)
from tacframe_pybullet import urdf_object


# The objects' own spinning friction: 0. The torsion of the contact patch is the gel's, set on
# the pads (world.PAD_SPIN_M); Bullet adds spin_obj × μ_pad to it, which would count it twice.
SPIN_M = 0.0


@dataclass
class Body:
    """A spawned object: its id, the link that carries it and its geometry for the grasp."""

    body: int
    size_m: np.ndarray
    spec: ObjectSpec | None
    inner_joint: int | None = None
    geometry: "urdf_object.ObjectGeometry | None" = None    # a URDF object's measured geometry
    com_B: np.ndarray = field(default_factory=lambda: np.zeros(3))  # composite centre of mass,
                                                             # in the base link's frame


def spawn_builtin(client: int, spec: ObjectSpec, position, orientation,
                  com_shift_m=(0.0, 0.0, 0.0)) -> Body:
    """``com_shift_m``: where the true centre of mass lies from the model's (m, object frame):
    the whole mass moves, the bottle's liquid with its shell."""
    L, W, H = spec.size_m
    shift = [float(x) for x in com_shift_m]
    cs = lambda **kw: pb.createCollisionShape(physicsClientId=client, **kw)
    vs = lambda **kw: pb.createVisualShape(physicsClientId=client, **kw)
    color = [0.8, 0.5, 0.2, 1]
    if spec.shape == "box":
        col = cs(shapeType=pb.GEOM_BOX, halfExtents=[L / 2, W / 2, H / 2])
        vis = vs(shapeType=pb.GEOM_BOX, halfExtents=[L / 2, W / 2, H / 2], rgbaColor=color)
    elif spec.shape == "cylinder_x":
        col = cs(shapeType=pb.GEOM_MESH, vertices=prism_vertices(L, W))
        q = pb.getQuaternionFromEuler([0, math.pi / 2, 0])
        vis = vs(shapeType=pb.GEOM_CYLINDER, radius=W / 2, length=L, visualFrameOrientation=q,
                 rgbaColor=color)
    elif spec.shape == "ellipsoid":
        col = cs(shapeType=pb.GEOM_MESH, vertices=ellipsoid_vertices(L / 2, W / 2, H / 2))
        sphere = str(Path(pybullet_data.getDataPath()) / "sphere_smooth.obj")   # radius 1
        vis = vs(shapeType=pb.GEOM_MESH, fileName=sphere, meshScale=[L / 2, W / 2, H / 2],
                 rgbaColor=color)
    elif spec.shape == "stapler":
        # base plate, the upper arm and a heavy head: the centre of mass is off the middle.
        halves, frames = stapler_boxes(spec)
        col = pb.createCollisionShapeArray([pb.GEOM_BOX] * 2, halfExtents=halves,
                                           collisionFramePositions=frames, physicsClientId=client)
        vis = pb.createVisualShapeArray([pb.GEOM_BOX] * 2, halfExtents=halves,
                                        visualFramePositions=frames,
                                        rgbaColors=[[0.2, 0.2, 0.25, 1], [0.6, 0.1, 0.1, 1]],
                                        physicsClientId=client)
    else:
        raise ConfigError(f"unknown shape {spec.shape!r}", key="world.object")
    inner = None
    if spec.inner_mass_kg > 0:
        # The liquid: a small sphere on a prismatic joint along x, damped, within the travel.
        lcol = cs(shapeType=pb.GEOM_SPHERE, radius=INNER_RADIUS_M)
        body = pb.createMultiBody(
            spec.mass_kg, col, vis, position, orientation,
            baseInertialFramePosition=[c + d for c, d in zip(nominal_com_m(spec), shift)],
            linkMasses=[spec.inner_mass_kg], linkCollisionShapeIndices=[lcol],
            linkVisualShapeIndices=[-1], linkPositions=[shift],
            linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[pb.JOINT_PRISMATIC], linkJointAxis=[[1, 0, 0]],
            physicsClientId=client)
        inner = 0
        travel = spec.inner_travel_m
        pb.changeDynamics(body, 0, jointLowerLimit=-travel, jointUpperLimit=travel,
                          jointDamping=INNER_DAMPING_N_S_M, physicsClientId=client)
        pb.setCollisionFilterGroupMask(body, 0, 0, 0, physicsClientId=client)
        pb.setJointMotorControl2(body, 0, pb.VELOCITY_CONTROL, force=INNER_FRICTION_N,
                                physicsClientId=client)
    else:
        com = [c + d for c, d in zip(nominal_com_m(spec), shift)]
        body = pb.createMultiBody(spec.mass_kg, col, vis, position, orientation,
                                  baseInertialFramePosition=com, physicsClientId=client)
    kw = {"lateralFriction": spec.friction, "spinningFriction": SPIN_M, "rollingFriction": 0.0}
    if spec.contact_stiffness_n_m is not None:
        kw.update(contactStiffness=spec.contact_stiffness_n_m, contactDamping=spec.contact_damping)
    if spec.anisotropic_friction is not None:
        kw["anisotropicFriction"] = list(spec.anisotropic_friction)
    pb.changeDynamics(body, -1, physicsClientId=client, **kw)
    return Body(body, np.array(spec.size_m), spec, inner)


def spawn_urdf(client: int, path: str, position, orientation, *, scale: float = 1.0,
               length_mm: float | None = None, mass_kg: float | None = None,
               inertia_from_file: bool = False, name: str | None = None) -> Body:
    """A URDF object (urdf_object.py), scaled by ``scale`` or to a long side of ``length_mm``
    (which wins), its total mass set to ``mass_kg`` where given. ``name``: the object as the
    user gave it, for its errors (a bare mesh's URDF is a temporary file)."""
    name = name or path
    body = urdf_object.load(client, path, position, orientation, scale=scale,
                            inertia_from_file=inertia_from_file)
    if length_mm is not None:
        natural = urdf_object.measure(client, body, name, max_length_m=None).size_m[0] / scale
        pb.removeBody(body, physicsClientId=client)
        scale = length_mm / 1000.0 / natural
        body = urdf_object.load(client, path, position, orientation, scale=scale,
                                inertia_from_file=inertia_from_file)
    if mass_kg is not None:
        urdf_object.set_total_mass(client, body, mass_kg)
    geometry = urdf_object.measure(client, body, name)
    return Body(body, geometry.size_m.copy(), None, geometry=geometry, com_B=geometry.com_B)
