"""A user's URDF object: loaded as PyBullet builds it, measured from its own collision geometry.

What is measured, over **all** links (a fixed joint makes a link part of the rigid object):

- the collision geometry as points in the base link's frame B (its centre-of-mass frame, the one
  PyBullet reports the base's pose in): a mesh's vertices as PyBullet holds them (with the URDF's
  ``scale``, the global scale and the collision origin applied), a primitive's corners and rims;
- the composite mass, centre of mass and inertia tensor from each link's inertial, as the physics
  uses them (parallel-axis theorem);
- the principal axes of the collision points' second moment about their centroid, ordered by the
  points' extent along it as the long axis (x of the canonical frame K, pointing to the end
  farther from the centre of mass, as a built-in's longer side); across it, the direction in which
  the points are narrowest (y, across which the fingers close), and z completing the frame; and
  the extents along them.

``getAABB`` is not used for any of it: it bounds a mesh's convex hull with its collision margin
and, for a rotated collision frame, an axis-aligned box around that, which for a mesh can read
twice the mesh's own size.

Inertia. Unless ``world.object_inertia_from_file`` is true, PyBullet (loadURDF without
URDF_USE_INERTIA_FROM_FILE) ignores the URDF's inertia tensor and computes each link's from its
collision shape and mass: many published URDFs carry a placeholder such as ``ixx=1``, which on a
100 g object is a body 6 m across. The URDF's mass and inertial origin are always used; a
placeholder mass is overridden with ``world.object_mass_kg``, which scales every link's mass and
inertia by one factor (so the centre of mass stays where the file puts it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from tacframe.errors import ConfigError

_KEY = "world.object"


@dataclass
class ObjectGeometry:
    """The rigid object's geometry and inertia in the base frame B (m, kg, kg m²)."""

    points_B: np.ndarray        # collision-geometry points, (N, 3)
    mass_kg: float
    com_B: np.ndarray           # composite centre of mass
    inertia_B: np.ndarray       # composite inertia tensor about com_B, axes of B
    axes_B: np.ndarray          # columns: the canonical x (long), y (small), z (middle) axes
    size_m: np.ndarray          # extents along those axes: long, small, middle

    @property
    def R_BK(self) -> np.ndarray:
        return self.axes_B


def _matrix(q) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)


def _primitive_points(geom_type: int, dims) -> np.ndarray:
    """Points on a primitive's surface in its own frame: a box's corners, a cylinder's or
    capsule's two rims (along its z), a sphere's poles and equator."""
    ring = np.array([(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 24,
                                                                     endpoint=False)])
    if geom_type == pb.GEOM_BOX:
        h = np.asarray(dims[:3], dtype=float) / 2.0
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    if geom_type == pb.GEOM_SPHERE:
        r = float(dims[0])
        pts = [[r * c, r * s, 0.0] for c, s in ring] + [[0, 0, r], [0, 0, -r]]
        pts += [[r * c, 0.0, r * s] for c, s in ring] + [[0.0, r * c, r * s] for c, s in ring]
        return np.array(pts)
    if geom_type in (pb.GEOM_CYLINDER, pb.GEOM_CAPSULE):
        length, r = float(dims[0]), float(dims[1])
        half = length / 2.0 + (r if geom_type == pb.GEOM_CAPSULE else 0.0)
        return np.array([[r * c, r * s, z] for c, s in ring for z in (-length / 2, length / 2)]
                        + [[0, 0, half], [0, 0, -half]])
    return np.zeros((0, 3))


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
        local = _primitive_points(geom_type, dims)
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
    for j in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, j, physicsClientId=client)
        if info[2] != pb.JOINT_FIXED:
            kind = {pb.JOINT_REVOLUTE: "revolute", pb.JOINT_PRISMATIC: "prismatic",
                    pb.JOINT_SPHERICAL: "spherical"}.get(info[2], "movable")
            pb.removeBody(body, physicsClientId=client)
            raise ConfigError(f"{path}: joint {info[1].decode()!r} is {kind}; an object to "
                              f"reorient must be rigid (fixed joints only)", key=_KEY)
    return body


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


def _canonical_axes(pts: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Columns x (long), y (small), z (middle): the long axis is the principal axis of the
    points' second moment with the largest extent along it, pointing to the end farther from the
    centre of mass; y is the direction across it in which the points are narrowest (searched by
    the degree, so a square section gives a face normal, not a diagonal)."""
    centred = pts - pts.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    x = vecs[:, int(np.argmax(np.ptp(centred @ vecs, axis=0)))]
    along = (pts - com) @ x
    if along.max() < -along.min():
        x = -x
    a = vecs[:, 0] if abs(vecs[:, 0] @ x) < 0.9 else vecs[:, 1]
    a = a - (a @ x) * x
    a /= np.linalg.norm(a)
    b = np.cross(x, a)
    angles = np.radians(np.arange(0.0, 180.0, 1.0))
    dirs = np.outer(np.cos(angles), a) + np.outer(np.sin(angles), b)
    y = dirs[int(np.argmin(np.ptp(centred @ dirs.T, axis=0)))]
    return np.column_stack([x, y, np.cross(x, y)])


def measure(client: int, body: int, path: str = "") -> ObjectGeometry:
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
        inertias.append(R_BI @ np.diag(info[2]) @ R_BI.T)
    if not points:
        raise ConfigError(f"{path}: the object has no collision geometry to grasp", key=_KEY)
    pts = np.concatenate(points)
    m = np.array(masses)
    mass = float(m.sum())
    if mass <= 0:
        raise ConfigError(f"{path}: the object has no mass (a static body); set "
                          f"world.object_mass_kg", key=_KEY)
    com = (m[:, None] * np.array(coms)).sum(axis=0) / mass
    inertia = np.zeros((3, 3))
    for mk, ck, Ik in zip(m, coms, inertias):        # parallel-axis theorem
        r = ck - com
        inertia += Ik + mk * (float(r @ r) * np.eye(3) - np.outer(r, r))
    axes = _canonical_axes(pts, com)
    size = np.ptp(pts @ axes, axis=0)
    if np.any(size <= 1e-4):
        raise ConfigError(f"{path}: the object has no extent to grasp "
                          f"({' x '.join(f'{s * 1000:.1f}' for s in size)} mm from the "
                          f"{len(pts)} collision points PyBullet kept: a degenerate mesh, or "
                          f"one whose vertices are not numbers)", key=_KEY)
    return ObjectGeometry(pts, mass, com, inertia, axes, size)
