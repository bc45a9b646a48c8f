"""A user's URDF object: loaded as PyBullet builds it, measured from its own collision geometry
over **all** links (a fixed joint makes a link part of the rigid object) by tacframe.sim.shape:
the mesh vertices as PyBullet holds them (with the URDF's ``scale``, the global scale and the
collision origin applied) and the primitives, in the base link's centre-of-mass frame B, the one
PyBullet reports the base's pose in.

``getAABB`` is not used for any of it: it bounds a mesh's convex hull with its collision margin
and, for a rotated collision frame, an axis-aligned box around that, which for a mesh can read
twice the mesh's own size.

Inertia. Unless ``world.object_inertia_from_file`` is true, PyBullet (loadURDF without
URDF_USE_INERTIA_FROM_FILE) ignores the URDF's inertia tensor and computes each link's from its
collision shape and mass: many published URDFs carry a placeholder such as ``ixx=1``, which on a
100 g object is a body 6 m across. The URDF's mass and inertial origin are always used; a
placeholder mass is overridden with ``world.object_mass_kg``, which scales every link's mass and
inertia by one factor (so the centre of mass stays where the file puts it). A link without an
``<inertial>`` has no mass, by the URDF's rule (PyBullet would give it 1 kg): it is given
``MASSLESS_KG``. PyBullet's own ``<contact><inertia_scaling>`` extension (a stability aid for its
solver, 3 in every ``random_urdfs`` file) multiplies the inertia, computed or the file's: it is
taken out again, so the object turns with its shape's inertia.

What "computed from the collision shape" means in PyBullet: the inertia of the shape's
axis-aligned bounding box in the link's inertial frame, at the link's mass. For a box that is
exact; for a mesh (its convex hull) it is more than the hull's own (MuJoCo computes the hull's:
docs/simulation.md, "Two engines").
"""
from __future__ import annotations

from pathlib import Path

import xml.etree.ElementTree as ET

import numpy as np
import pybullet as pb

from tacframe.errors import ConfigError
from tacframe.sim.shape import KEY as _KEY
from tacframe.sim.shape import (MAX_LENGTH_M, ObjectGeometry, composite, links_without_inertial,
                                 primitive_points)

# A link without an <inertial>: no mass by the URDF's rule. Bullet needs some on a link that
# moves; a microgram with its inertia moves no centre of mass a measurable distance.
MASSLESS_KG = 1e-9


def _matrix(q) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)


# PyBullet's primitive geometry types by the names tacframe.sim.shape knows them.
_PRIMITIVES = {pb.GEOM_BOX: "box", pb.GEOM_SPHERE: "sphere", pb.GEOM_CYLINDER: "cylinder",
               pb.GEOM_CAPSULE: "capsule"}


def _link_frame(client: int, body: int, link: int) -> tuple[np.ndarray, np.ndarray]:
    """A link's centre-of-mass frame in the world."""
    if link < 0:
        pos, q = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    else:
        st = pb.getLinkState(body, link, computeForwardKinematics=1, physicsClientId=client)
        pos, q = st[0], st[1]
    return np.array(pos), _matrix(q)


def _link_points(client: int, body: int, link: int) -> np.ndarray:
    """The link's collision points in its centre-of-mass frame."""
    pts = []
    shapes = pb.getCollisionShapeData(body, link, physicsClientId=client)
    if any(s[2] == pb.GEOM_MESH for s in shapes):
        # PyBullet's own vertices of the link's collision meshes (every convex piece of a
        # decomposed mesh), in the link's inertial frame with the collision origin and the scale
        # applied (tests compare them with ray hits).
        _, verts = pb.getMeshData(body, link, physicsClientId=client)
        if len(verts):
            pts.append(np.asarray(verts, dtype=float))
    for s in shapes:
        geom_type, dims, local_pos, local_q = s[2], s[3], s[5], s[6]
        local = primitive_points(_PRIMITIVES.get(geom_type, ""), dims)
        if len(local):
            pts.append(local @ _matrix(local_q).T + np.asarray(local_pos))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def load(client: int, path: str, position, orientation, *, scale: float = 1.0,
         inertia_from_file: bool = False) -> int:
    """Load the URDF with PyBullet; a file it cannot use is a config error naming the object."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no URDF file at {path}", key=_KEY)
    flags = pb.URDF_USE_INERTIA_FROM_FILE if inertia_from_file else 0
    try:
        body = pb.loadURDF(str(p), position, orientation, globalScaling=float(scale), flags=flags,
                           physicsClientId=client)
    except pb.error as exc:
        raise ConfigError(f"PyBullet could not load {path}: {exc}", key=_KEY) from None
    # The config's check (tacframe.sim.shape.check_urdf) has refused movable joints and a file
    # without any inertial.
    massless = links_without_inertial(str(p))
    scaling = _inertia_scaling(p)
    for k in links(client, body):
        name = (pb.getBodyInfo(body, physicsClientId=client)[0] if k < 0 else
                pb.getJointInfo(body, k, physicsClientId=client)[12]).decode()
        if name in massless:
            pb.changeDynamics(body, k, mass=MASSLESS_KG, localInertiaDiagonal=[MASSLESS_KG] * 3,
                              physicsClientId=client)
        elif scaling.get(name, 1.0) != 1.0:
            inertia = pb.getDynamicsInfo(body, k, physicsClientId=client)[2]
            pb.changeDynamics(body, k, localInertiaDiagonal=[x / scaling[name] for x in inertia],
                              physicsClientId=client)
    return body


def _inertia_scaling(path: Path) -> dict[str, float]:
    """Each link's ``<contact><inertia_scaling value=...>``, where one is given."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        node = link.find("contact/inertia_scaling")
        if node is not None and node.get("value") is not None:
            out[link.get("name", "")] = float(node.get("value"))
    return out


def links(client: int, body: int) -> range:
    return range(-1, pb.getNumJoints(body, physicsClientId=client))


def set_total_mass(client: int, body: int, mass_kg: float) -> None:
    """Scale every link's mass and inertia by one factor so that they add up to ``mass_kg``."""
    infos = {k: pb.getDynamicsInfo(body, k, physicsClientId=client) for k in links(client, body)}
    total = sum(i[0] for i in infos.values())
    if total <= 0:
        raise ConfigError("the URDF's links have no mass to scale (a static body)",
                          key="world.object_mass_kg")
    f = mass_kg / total
    for k, info in infos.items():
        pb.changeDynamics(body, k, mass=info[0] * f,
                          localInertiaDiagonal=[x * f for x in info[2]], physicsClientId=client)


def measure(client: int, body: int, path: str = "",
            max_length_m: float | None = MAX_LENGTH_M) -> ObjectGeometry:
    """The object's geometry and composite inertials in the base frame B, from a body whose
    joints are all fixed (see :func:`load`)."""
    base_pos, R_GB = _link_frame(client, body, -1)
    points, masses, coms, inertias = [], [], [], []
    for k in links(client, body):
        pos, R = _link_frame(client, body, k)
        R_BL, p_BL = R_GB.T @ R, R_GB.T @ (pos - base_pos)
        local = _link_points(client, body, k)
        if len(local):
            points.append(local @ R_BL.T + p_BL)
        info = pb.getDynamicsInfo(body, k, physicsClientId=client)
        R_LI = _matrix(info[4])           # the inertia's principal frame in the link's frame
        masses.append(info[0])
        coms.append(p_BL)
        R_BI = R_BL @ R_LI
        with np.errstate(invalid="ignore"):   # a broken mesh's NaN inertia: composite names it
            inertias.append(R_BI @ np.diag(info[2]) @ R_BI.T)
    return composite(points, masses, coms, inertias, path, "PyBullet", max_length_m)
