"""The built-in objects, each modelled for the property its class stands for, and URDF objects.

Every object is laid out in its own frame O with its longest dimension along x, its smallest along
y (the fingers close across it) and the middle one along z. ``docs/objects.md`` has the table.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as pb
import pybullet_data

from tacframe.errors import ConfigError
from tacframe_pybullet import urdf_object


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    size_m: tuple[float, float, float]      # bounding box, x (long) > z (middle) > y (grasped)
    mass_kg: float
    friction: float
    property: str                           # the class property it stands for
    shape: str = "box"                      # box, cylinder_x, ellipsoid, stapler, bottle
    com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    contact_stiffness_n_m: float | None = None   # compliant contact (soft objects)
    contact_damping: float | None = None
    anisotropic_friction: tuple[float, float, float] | None = None
    inner_mass_kg: float = 0.0              # the bottle's liquid, on a damped prismatic joint
    inner_travel_m: float = 0.0
    extra: dict = field(default_factory=dict)


# The objects' own spinning friction: 0. The torsion of the contact patch is the gel's, set on
# the pads (world.PAD_SPIN_M); Bullet adds spin_obj × μ_pad to it, which would count it twice.
SPIN_M = 0.0

BUILTIN = {
    "board_eraser": ObjectSpec(
        "board_eraser", (0.140, 0.030, 0.050), 0.060, 0.9, "soft: compliant felt and foam",
        contact_stiffness_n_m=1500.0, contact_damping=40.0),
    "glue_bottle": ObjectSpec(
        "glue_bottle", (0.120, 0.032, 0.032), 0.045, 0.6,
        "shifting centre of mass: liquid on a damped prismatic joint along the bottle",
        shape="cylinder_x", inner_mass_kg=0.045, inner_travel_m=0.035),
    "glue_stick": ObjectSpec(
        "glue_stick", (0.100, 0.022, 0.022), 0.030, 0.7,
        "textured: ridges make friction anisotropic (lower along the stick)",
        shape="cylinder_x", anisotropic_friction=(0.6, 1.0, 1.0)),
    "mouse": ObjectSpec(
        "mouse", (0.110, 0.060, 0.040), 0.090, 0.6,
        "curved: an ellipsoidal convex hull, the normal varies over the patch", shape="ellipsoid"),
    "stapler": ObjectSpec(
        "stapler", (0.150, 0.034, 0.050), 0.140, 0.7,
        "asymmetric: a compound body whose centre of mass is off its middle", shape="stapler"),
    "charger": ObjectSpec(
        "charger", (0.060, 0.024, 0.040), 0.050, 0.7,
        "a charger whose cable pulls on it (a spring-damper to an anchor on the table)"),
}


def _ellipsoid_vertices(a: float, b: float, c: float, n: int = 10) -> list[list[float]]:
    pts = []
    for i in range(n + 1):
        t = math.pi * i / n
        for j in range(2 * n):
            u = 2 * math.pi * j / (2 * n)
            pts.append([a * math.sin(t) * math.cos(u), b * math.sin(t) * math.sin(u), c * math.cos(t)])
    return pts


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


def scaled(spec: ObjectSpec, size: float = 1.0, mass: float = 1.0, friction: float = 1.0,
           stiffness: float = 1.0) -> ObjectSpec:
    """The same object, resized, reweighted, with its friction scaled and, if its contact is
    compliant, its contact stiffness (robustness sweeps). A rigid object stays rigid: the gel,
    about 40 N/mm over the pad, is then the only compliance in the contact."""
    import dataclasses
    k = spec.contact_stiffness_n_m
    return dataclasses.replace(
        spec, size_m=tuple(x * size for x in spec.size_m), mass_kg=spec.mass_kg * mass,
        inner_mass_kg=spec.inner_mass_kg * mass, inner_travel_m=spec.inner_travel_m * size,
        friction=spec.friction * friction,
        com_offset_m=tuple(x * size for x in spec.com_offset_m),
        contact_stiffness_n_m=None if k is None else k * stiffness)


def nominal_com_m(spec: ObjectSpec) -> list[float]:
    """Where the model puts the centre of mass, in the object's frame (m)."""
    if spec.shape == "stapler":
        return [0.18 * spec.size_m[0], 0.0, 0.004]     # the heavy head's side
    return list(spec.com_offset_m)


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
        # A 16-sided prism: Bullet's cylinder meets a flat pad at one or two points with almost no
        # torsional grip; a real cylinder on a gel makes a strip along its length. Each face of the
        # prism is a 6 mm strip (for a 32 mm diameter), which the gel model then widens.
        verts = [[sx * L / 2, W / 2 * math.cos(2 * math.pi * (k + 0.5) / 16),
                  W / 2 * math.sin(2 * math.pi * (k + 0.5) / 16)] for k in range(16) for sx in (-1, 1)]
        col = cs(shapeType=pb.GEOM_MESH, vertices=verts)
        q = pb.getQuaternionFromEuler([0, math.pi / 2, 0])
        vis = vs(shapeType=pb.GEOM_CYLINDER, radius=W / 2, length=L, visualFrameOrientation=q,
                 rgbaColor=color)
    elif spec.shape == "ellipsoid":
        verts = _ellipsoid_vertices(L / 2, W / 2, H / 2)
        col = cs(shapeType=pb.GEOM_MESH, vertices=verts)
        sphere = str(Path(pybullet_data.getDataPath()) / "sphere_smooth.obj")   # radius 1
        vis = vs(shapeType=pb.GEOM_MESH, fileName=sphere, meshScale=[L / 2, W / 2, H / 2],
                 rgbaColor=color)
    elif spec.shape == "stapler":
        # base plate, the upper arm and a heavy head: the centre of mass is off the middle. The
        # arm's flanks are flush with the base's, as on a desk stapler, so pads closing at
        # mid-height grip both (with an arm 0.9 W wide the pads would hold only the top 5 mm of
        # the base plate, at the pad's edge).
        base_h, arm_h = 0.018, 0.026
        halves = [[L / 2, W / 2, base_h / 2], [0.42 * L, W / 2, arm_h / 2]]
        frames = [[0, 0, -H / 2 + base_h / 2], [0.06 * L, 0, H / 2 - arm_h / 2]]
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
        lcol = cs(shapeType=pb.GEOM_SPHERE, radius=0.004)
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
                          jointDamping=0.05, physicsClientId=client)
        pb.setCollisionFilterGroupMask(body, 0, 0, 0, physicsClientId=client)
        pb.setJointMotorControl2(body, 0, pb.VELOCITY_CONTROL, force=0.002, physicsClientId=client)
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
               inertia_from_file: bool = False) -> Body:
    """A URDF object (urdf_object.py), scaled by ``scale`` or to a long side of ``length_mm``
    (which wins), its total mass set to ``mass_kg`` where given."""
    body = urdf_object.load(client, path, position, orientation, scale=scale,
                            inertia_from_file=inertia_from_file)
    if length_mm is not None:
        natural = urdf_object.measure(client, body, path).size_m[0] / scale
        pb.removeBody(body, physicsClientId=client)
        scale = length_mm / 1000.0 / natural
        body = urdf_object.load(client, path, position, orientation, scale=scale,
                                inertia_from_file=inertia_from_file)
    if mass_kg is not None:
        urdf_object.set_total_mass(client, body, mass_kg)
    geometry = urdf_object.measure(client, body, path)
    return Body(body, geometry.size_m.copy(), None, geometry=geometry, com_B=geometry.com_B)
