"""A user's object as any engine holds it: its collision points, composite inertials and the
canonical frame K the grasp is planned in, computed the same way whatever engine supplied the
per-link numbers; and what both engines take from the URDF file alike (where its meshes are,
which links have no mass).

- the collision geometry as points in the base link's frame B (a mesh's vertices as the engine
  holds them, a primitive's corners and rims);
- the composite mass, centre of mass and inertia tensor from each link's inertial, as the physics
  uses them (parallel-axis theorem);
- the principal axes of the collision points' second moment about their centroid, ordered by the
  points' extent along it as the long axis (x of K, pointing to the end farther from the centre
  of mass, as a built-in's longer side); across it, the direction in which the points are
  narrowest (y, across which the fingers close), and z completing the frame; and the extents
  along them.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tacframe.errors import ConfigError
from tacframe.sim.mesh import stl_is_binary

KEY = "world.object"
# The longest object taken: far beyond what a two-finger gripper turns in its hand (the bench
# draws 60-220 mm), and short enough that the grasp's ray map (tacframe.sim.facemap, a ray every
# 2 mm) stays small. Its purpose is a mesh in the wrong unit: 120 mm drawn in millimetres is a
# 120 m object in metres, whose map would take tens of GiB.
MAX_LENGTH_M = 1.0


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


PACKAGE = "package://"
FILE_URI = "file://"


def mesh_path(urdf: Path, filename: str) -> Path | None:
    """Where a URDF's mesh file is, or None: an absolute path (also as a ``file://`` URI, which
    ROS tools write), one relative to the URDF's folder, or a ROS ``package://NAME/...``
    reference, looked for from the URDF's folder up through its parents (a package's folder
    NAME holds its urdf/ and meshes/ folders)."""
    if filename.startswith(FILE_URI):
        filename = filename[len(FILE_URI):]        # as PyBullet reads it: no %-escapes
    if filename.startswith(PACKAGE):
        rest = filename[len(PACKAGE):]
        for folder in [urdf.parent, *urdf.parent.parents]:
            if (folder / rest).is_file():
                return folder / rest
        return None
    p = Path(filename) if Path(filename).is_absolute() else urdf.parent / filename
    return p if p.is_file() else None


def collision_meshes(root: ET.Element, urdf: Path) -> list[tuple[str, Path | None]]:
    """Each collision mesh of the parsed URDF (``root``, from ``urdf``): ("link 'L': F", where
    :func:`mesh_path` finds it or None)."""
    return [(f"link {link.get('name', '')!r}: {mesh.get('filename', '')}",
             mesh_path(urdf, mesh.get("filename", "")))
            for link in root.findall("link")
            for mesh in link.findall("collision/geometry/mesh")]


# The collision mesh formats the engines read: both OBJ and binary STL, PyBullet Collada too
# (MuJoCo's world refuses it with its config).
READ_MESH_SUFFIXES = (".obj", ".stl", ".dae")


def unread_meshes(root: ET.Element, urdf: Path) -> list[str]:
    """The collision meshes of the parsed URDF that neither engine reads, each with why: an
    ASCII STL, or a format other than READ_MESH_SUFFIXES."""
    out = []
    for where, path in collision_meshes(root, urdf):
        if path is None:
            continue
        suffix = path.suffix.lower()
        if suffix == ".stl" and not stl_is_binary(path):
            out.append(f"{where} is an ASCII STL, which neither engine reads; save it as a "
                       f"binary STL or an OBJ")
        elif suffix not in READ_MESH_SUFFIXES:
            out.append(f"{where} is a {suffix or 'suffix-less'} file, a mesh format neither "
                       f"engine reads; convert it to an OBJ or a binary STL")
    return out


def _massless(root: ET.Element) -> set[str]:
    """The names of the links that carry no ``<inertial>``."""
    return {link.get("name", "") for link in root.findall("link")
            if link.find("inertial") is None}


def check_urdf(path: Path) -> None:
    """What both engines need of a URDF object, checked with the config (``world.object``'s check),
    before either opens the file: it parses as a URDF; it holds no soft body and its joints are
    fixed, since an object to reorient must be rigid; it has collision geometry, every collision
    mesh is found (:func:`mesh_path`) in a format the engines read (:func:`unread_meshes`), some
    link carries an ``<inertial>`` (:func:`links_without_inertial`), and the masses are numbers,
    none negative, not all 0. Raises ValueError with the reason."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a URDF file: {exc}") from None
    if root.tag != "robot":
        raise ValueError(f"{path}: not a URDF file: its root element is <{root.tag}>, not "
                         f"<robot>")
    for body in root.findall("deformable"):
        raise ValueError(f"{path}: <deformable> {body.get('name', '')!r} is a soft body (PyBullet's "
                         f"URDF extension); an object to reorient must be rigid")
    for joint in root.findall("joint"):
        if joint.get("type") != "fixed":
            raise ValueError(f"{path}: joint {joint.get('name', '')!r} is "
                             f"{joint.get('type', 'of no type')}; an object to reorient must be "
                             f"rigid (fixed joints only)")
    if root.find("link/collision/geometry/*") is None:
        raise ValueError(f"{path}: the object has no collision geometry to grasp (only "
                         f"<collision> elements collide; <visual> ones are drawn)")
    missing = [where for where, found in collision_meshes(root, path) if found is None]
    if missing:
        raise ValueError(f"{path}: no mesh file at {', '.join(missing)}")
    unread = unread_meshes(root, path)
    if unread:
        raise ValueError(f"{path}: {unread[0]}")
    if root.find("link/inertial") is None:
        raise ValueError(f"{path}: no link has an <inertial>, and by the URDF's rule a link "
                         f"without one has no mass, so the object has no mass or centre of "
                         f"mass; give its links <inertial> elements")
    masses = []
    for link in root.findall("link"):
        node = link.find("inertial/mass")
        if node is None:
            continue
        try:
            masses.append(float(node.get("value", "")))
        except ValueError:
            raise ValueError(f"{path}: link {link.get('name', '')!r}: mass "
                             f"{node.get('value')!r} is not a number") from None
        if masses[-1] < 0:
            raise ValueError(f"{path}: link {link.get('name', '')!r} has a negative mass")
    if masses and not any(masses) and len(masses) == len(root.findall("link/inertial")):
        raise ValueError(f"{path}: every link's mass is 0, which marks a static body (a floor, a "
                         f"scene), not an object to reorient; give its links their masses "
                         f"(world.object_mass_kg scales them to a total, it cannot make them)")


def links_without_inertial(path: str) -> set[str]:
    """The URDF's links that carry no ``<inertial>``: by the URDF's rule such a link has no mass
    (a frame, a sensor mount, a visual part). PyBullet's importer gives it 1 kg at the link's
    origin instead, which moves a small object's centre of mass onto the helper link. A file
    whose every link lacks one was refused with the config (:func:`check_urdf`)."""
    return _massless(ET.parse(path).getroot())


def primitive_points(kind: str, dims) -> np.ndarray:
    """Points on a primitive's surface in its own frame: a box's corners (``dims`` its full
    sizes), a cylinder's or capsule's two rims along its z (length, radius), a sphere's poles and
    great circles (radius)."""
    ring = np.array([(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * math.pi, 24,
                                                                     endpoint=False)])
    if kind == "box":
        h = np.asarray(dims[:3], dtype=float) / 2.0
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    if kind == "sphere":
        r = float(dims[0])
        pts = [[r * c, r * s, 0.0] for c, s in ring] + [[0, 0, r], [0, 0, -r]]
        pts += [[r * c, 0.0, r * s] for c, s in ring] + [[0.0, r * c, r * s] for c, s in ring]
        return np.array(pts)
    if kind in ("cylinder", "capsule"):
        length, r = float(dims[0]), float(dims[1])
        half = length / 2.0 + (r if kind == "capsule" else 0.0)
        return np.array([[r * c, r * s, z] for c, s in ring for z in (-length / 2, length / 2)]
                        + [[0, 0, half], [0, 0, -half]])
    return np.zeros((0, 3))


def canonical_axes(pts: np.ndarray, com: np.ndarray) -> np.ndarray:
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


def composite(points: list[np.ndarray], masses, coms, inertias, path: str,
              engine: str, max_length_m: float | None = MAX_LENGTH_M) -> ObjectGeometry:
    """The object from its links, each in B: collision points, mass, centre of mass and inertia
    tensor about it. A file with no geometry, no mass or no extent is a config error, and so is
    one longer than ``max_length_m`` (None: not checked, for the length measured at scale 1 that
    ``world.object_length_mm`` scales from)."""
    points = [p for p in points if len(p)]
    if not points:
        raise ConfigError(f"{path}: the object has no collision geometry to grasp", key=KEY)
    pts = np.concatenate(points)
    m = np.array(masses, dtype=float)
    mass = float(m.sum())
    if mass <= 0:
        raise ConfigError(f"{path}: the object has no mass (a static body)", key=KEY)
    com = (m[:, None] * np.array(coms)).sum(axis=0) / mass
    inertia = np.zeros((3, 3))
    for mk, ck, Ik in zip(m, coms, inertias):        # parallel-axis theorem
        r = ck - com
        inertia += Ik + mk * (float(r @ r) * np.eye(3) - np.outer(r, r))
    axes = canonical_axes(pts, com)
    size = np.ptp(pts @ axes, axis=0)
    if max_length_m is not None and size[0] > max_length_m:
        raise ConfigError(f"{path}: the object is {' x '.join(f'{s * 1000:.0f}' for s in size)} "
                          f"mm, with a long side over {max_length_m * 1000:.0f} mm, which no "
                          f"two-finger gripper turns in its hand; a mesh drawn in millimetres "
                          f"reads as metres: world.object_scale=0.001 (or world.object_length_mm) "
                          f"gives its size", key=KEY)
    if np.any(size <= 1e-4):
        raise ConfigError(f"{path}: the object has no extent to grasp "
                          f"({' x '.join(f'{s * 1000:.1f}' for s in size)} mm from the "
                          f"{len(pts)} collision points {engine} kept: a degenerate mesh, or "
                          f"one whose vertices are not numbers)", key=KEY)
    return ObjectGeometry(pts, mass, com, inertia, axes, size)
