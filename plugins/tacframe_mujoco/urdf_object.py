"""A user's URDF object in MuJoCo: MuJoCo's own URDF import, then measured from its collision
geometry over all links by tacframe.sim.shape, as PyBullet's is.

What MuJoCo needs told, and how it is told:

- **Convex pieces.** MuJoCo collides a mesh as the convex hull of all its vertices; PyBullet
  collides an OBJ file of several objects (a V-HACD decomposition) as a compound of their hulls.
  An OBJ file's objects and groups become one mesh each here, so both engines collide the same
  pieces (a mug keeps the hole of its handle).
- **Points measured.** MuJoCo keeps every vertex of a mesh and collides with their convex
  hull; PyBullet keeps each piece's points on its hull. A vertex inside the hull, in a
  concavity of a one-piece mesh, touches nothing, and would tilt the second moment the object's
  axes are measured from; so the points measured are those on the hull (:func:`hull_points`:
  the duck's 538 of its 2108 vertices, PyBullet's 537).
- **Scale.** ``world.object_scale`` multiplies the meshes' scales, the primitives' sizes and every
  position in the file, as PyBullet's global scaling does; the masses stay the file's.
- **Inertia.** As in PyBullet, unless ``world.object_inertia_from_file`` is true each link's inertia
  comes from its collision geometry (MuJoCo's, for a uniform density) at the file's mass; the
  file's mass and centre of mass are kept. ``world.object_mass_kg`` scales every link's mass and
  inertia by one factor.
- **Friction.** MuJoCo's importer ignores the ``<contact><lateral_friction>`` tag that PyBullet
  reads; it is read here, with PyBullet's default 0.5 where a file has none, so both engines
  hold the object with the same μ.
- Movable joints are refused with the config, for both engines alike
  (:func:`tacframe.sim.shape.check_urdf`): an object to reorient must be rigid.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from tacframe.errors import ConfigError
from tacframe.sim.mesh import obj_faces
from tacframe.sim.shape import (KEY, MAX_LENGTH_M, ObjectGeometry, composite, mesh_path,
                                 primitive_points)

DEFAULT_FRICTION = 0.5              # PyBullet's lateral friction for a link that sets none
PREFIX = "object_"


def obj_pieces(path: Path) -> list[np.ndarray]:
    """The vertices of each object or group of an OBJ file that has faces (one array each; all
    vertices as one piece if none does)."""
    v, pieces = obj_faces(path)
    out = [v[sorted({k for face in faces for k in face})] for faces in pieces]
    out = [p for p in out if len(p) >= 4]
    return out or ([v] if len(v) >= 4 else [])


def lateral_friction(path: Path) -> float:
    """The root link's ``<contact><lateral_friction value=...>``, PyBullet's URDF extension."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ConfigError(f"{path}: not a URDF file: {exc}", key=KEY) from None
    link = root.find("link")
    node = link.find("contact/lateral_friction") if link is not None else None
    return float(node.get("value", DEFAULT_FRICTION)) if node is not None else DEFAULT_FRICTION


def load(path: str, scale: float, inertia_from_file: bool, mass_kg: float | None,
         group: int) -> tuple[mujoco.MjSpec, float]:
    """The object as a MuJoCo spec of its own, ready to attach: its geoms split into convex
    pieces in ``group``, scaled, with the inertials the plugin uses; and its friction."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no URDF file at {path}", key=KEY)
    friction = lateral_friction(p)
    try:
        child = mujoco.MjSpec.from_file(str(p))
    except ValueError as exc:
        raise ConfigError(f"MuJoCo could not load {path}: {' '.join(str(exc).split())}",
                          key=KEY) from None
    # The config's check (tacframe.sim.shape.check_urdf) has refused movable joints, missing
    # meshes and a file without any inertial. Its importer drops geoms that collide with nothing
    # as visual; here every geom collides through explicit pairs, with contype and conaffinity 0.
    child.compiler.discardvisual = False
    bodies = [b for b in child.bodies if b.name != "world"]
    file_inertials = {b.name: (b.mass, np.asarray(b.ipos, float) * scale,
                               np.array(b.fullinertia), np.array(b.inertia)) for b in bodies}
    _pieces(child, p, scale, group)
    for b in bodies:
        b.pos = [x * scale for x in b.pos]
    _inertials(child, bodies, file_inertials, inertia_from_file, path)
    if mass_kg is not None:
        total = sum(b.mass for b in bodies)
        if total <= 0:
            raise ConfigError("the URDF's links have no mass to scale (a static body)",
                              key="world.object_mass_kg")
        f = mass_kg / total
        for b in bodies:
            b.mass *= f
            b.inertia = [x * f for x in b.inertia]
    return child, friction


def _pieces(child: mujoco.MjSpec, urdf: Path, scale: float, group: int) -> None:
    """Each OBJ mesh geom replaced by one geom per convex piece; every geom scaled, colliding
    through explicit pairs only, in ``group``."""
    meshes = {m.name: m for m in child.meshes}
    for g in list(child.geoms):
        g.contype = g.conaffinity = 0
        g.group = group
        g.pos = [x * scale for x in g.pos]
        if g.type != mujoco.mjtGeom.mjGEOM_MESH:
            g.size = [x * scale for x in g.size]
            continue
        mesh = meshes[g.meshname]
        file = mesh_path(urdf, mesh.file)
        if file is None:
            raise ConfigError(f"{urdf}: no mesh file at link {g.parent.name!r}: {mesh.file}",
                              key=KEY)
        mscale = np.asarray(mesh.scale, float) * scale
        if file.suffix.lower() != ".obj":
            mesh.file, mesh.scale = str(file), mscale.tolist()
            continue
        pieces = obj_pieces(file)
        if not pieces:
            raise ConfigError(f"{file}: no vertices to collide with", key=KEY)
        if not all(np.isfinite(p).all() for p in pieces):
            raise ConfigError(f"{file}: vertices that are not numbers (a broken mesh file)",
                              key=KEY)
        body = g.parent
        for i, verts in enumerate(pieces):
            name = f"{g.meshname}_{i}_{len(child.meshes)}"
            m = child.add_mesh(name=name)
            m.uservert = (verts * mscale).ravel().tolist()
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, pos=list(g.pos),
                          quat=list(g.quat), contype=0, conaffinity=0, group=group,
                          rgba=[0.8, 0.5, 0.2, 1])
        child.delete(g)
    for m in list(child.meshes):
        if not any(g.meshname == m.name for g in child.geoms):
            child.delete(m)


def _inertials(child, bodies, file_inertials, inertia_from_file: bool, path: str) -> None:
    """Each link's mass and centre of mass from the file; its inertia from the file or from its
    collision geometry at that mass."""
    if inertia_from_file:
        for b in bodies:
            b.explicitinertial = True
        return
    probe = child.copy()
    probe.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    probe.compiler.fusestatic = False          # every link keeps its name
    probe.worldbody.first_body().add_freejoint()
    for b in probe.bodies:                     # the file's tensor, a placeholder, is not read
        b.explicitinertial = False
        b.fullinertia = [np.nan] * 6
    m = compile_spec(probe, path)
    for b in bodies:
        mass, ipos, _, _ = file_inertials[b.name]
        k = m.body(b.name).id
        b.explicitinertial = True
        b.fullinertia = [np.nan] * 6               # unset: the diagonal below is the tensor
        b.mass = float(mass)
        b.ipos = ipos.tolist()
        if m.body_mass[k] > 0:
            b.iquat = m.body_iquat[k].tolist()
            b.inertia = (m.body_inertia[k] * (mass / m.body_mass[k])).tolist()
        else:                                  # a link without geometry: a small sphere
            b.inertia = [max(mass, 1e-6) * 1e-6] * 3


def compile_spec(spec: mujoco.MjSpec, path: str) -> mujoco.MjModel:
    """The compiled model; MuJoCo's complaint, on one line, as a config error naming the object."""
    try:
        return spec.compile()
    except ValueError as exc:
        raise ConfigError(f"MuJoCo could not build {path}: {' '.join(str(exc).split())}",
                          key=KEY) from None


HULL_TOLERANCE = 1e-5     # of the mesh's longest extent: a vertex this close to a face is on it


def hull_points(model: mujoco.MjModel, mesh: int) -> np.ndarray:
    """The mesh's vertices on the surface of its convex hull, in the mesh's frame: each lies on
    or outside every face's plane of the hull MuJoCo built (``mesh_graph``), within
    ``HULL_TOLERANCE``. Every vertex when MuJoCo built no hull."""
    a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    verts = model.mesh_vert[a:a + n]
    g = model.mesh_graphadr[mesh]
    if g < 0:
        return verts
    # numvert, numface, vert_edgeadr[numvert], vert_globalid[numvert],
    # edge_localid[numvert + 3 numface], face_globalid[3 numface] (MuJoCo's mjModel)
    nv, nf = int(model.mesh_graph[g]), int(model.mesh_graph[g + 1])
    hull = model.mesh_graph[g + 2 + nv:g + 2 + 2 * nv]
    start = g + 2 + 3 * nv + 3 * nf
    faces = model.mesh_graph[start:start + 3 * nf].reshape(nf, 3)
    v = verts.astype(float)
    corner = v[faces[:, 0]]
    normal = np.cross(v[faces[:, 1]] - corner, v[faces[:, 2]] - corner)
    size = np.linalg.norm(normal, axis=1)
    corner, normal = corner[size > 0], normal[size > 0] / size[size > 0, None]
    normal *= np.sign(np.einsum("ij,ij->i", normal, corner - v[hull].mean(axis=0)))[:, None]
    offset = np.einsum("ij,ij->i", normal, corner)
    height = np.full(len(v), -np.inf)      # the most a vertex stands out of a face's plane
    step = max(1, 4_000_000 // len(v))     # faces at a time: a bounded (vertices x faces) block
    for k in range(0, len(normal), step):
        height = np.maximum(height, (v @ normal[k:k + step].T - offset[k:k + step]).max(axis=1))
    on_hull = height >= -HULL_TOLERANCE * float(np.ptp(v, axis=0).max())
    return verts if on_hull.all() else verts[on_hull]


def measure(model: mujoco.MjModel, data: mujoco.MjData, root: int, path: str,
            max_length_m: float | None = MAX_LENGTH_M) -> ObjectGeometry:
    """The object's geometry and composite inertials in its root body's frame B, from the
    compiled scene (after a forward pass)."""
    bodies = [b for b in range(model.nbody) if model.body_rootid[b] == root]
    R_GB, p_GB = data.xmat[root].reshape(3, 3), data.xpos[root]
    points, masses, coms, inertias = [], [], [], []
    to_B = lambda x: (x - p_GB) @ R_GB                   # world points -> B  # noqa: E731
    for gid in range(model.ngeom):
        if model.geom_bodyid[gid] not in bodies:
            continue
        R, pos = data.geom_xmat[gid].reshape(3, 3), data.geom_xpos[gid]
        t = int(model.geom_type[gid])
        if t == mujoco.mjtGeom.mjGEOM_MESH:
            local = hull_points(model, model.geom_dataid[gid])
        else:
            size = model.geom_size[gid]
            kind, dims = {int(mujoco.mjtGeom.mjGEOM_BOX): ("box", 2 * size),
                          int(mujoco.mjtGeom.mjGEOM_SPHERE): ("sphere", size),
                          int(mujoco.mjtGeom.mjGEOM_CYLINDER): ("cylinder",
                                                                [2 * size[1], size[0]]),
                          int(mujoco.mjtGeom.mjGEOM_CAPSULE): ("capsule", [2 * size[1], size[0]]),
                          }.get(t, ("", size))
            local = primitive_points(kind, dims)
        if len(local):
            points.append(to_B(local @ R.T + pos))
    for b in bodies:
        R_GI = data.ximat[b].reshape(3, 3)
        R_BI = R_GB.T @ R_GI
        masses.append(float(model.body_mass[b]))
        coms.append(to_B(data.xipos[b]))
        inertias.append(R_BI @ np.diag(model.body_inertia[b]) @ R_BI.T)
    return composite(points, masses, coms, inertias, path, "MuJoCo", max_length_m)
