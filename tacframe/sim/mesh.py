"""A bare mesh file as an object: an OBJ or STL file read for its triangles, checked to bound a
solid, and written as a one-link URDF that both engines load as they load any user's URDF
(``world.object``; docs/simulation.md, "Your own objects"). The mesh is in metres, as a URDF's
are; ``world.object_scale`` scales it."""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from tacframe.errors import ConfigError

MESH_SUFFIXES = (".obj", ".stl")


# A binary STL: an 80-byte header, the triangle count, then each triangle's normal, vertices and
# attribute word. The engines read STL in this form only; an ASCII STL ("solid ... facet
# normal ...") is read here and, for a bare mesh, written out in it.
_STL_RECORD = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])


def _stl_count(head: bytes, size: int) -> int | None:
    """A binary STL's triangle count from its first 84 bytes and its size, or None for a file
    that is not one (its size is not the 84 bytes and 50 a triangle its count says)."""
    if len(head) < 84:
        return None
    count = int.from_bytes(head[80:84], "little")
    return count if 84 + 50 * count == size else None


def stl_is_binary(path) -> bool:
    """Whether an STL file is binary, the only STL the engines read (its head and size read)."""
    path = Path(path)
    with path.open("rb") as f:
        return _stl_count(f.read(84), path.stat().st_size) is not None


def _stl_pieces(path) -> list[np.ndarray]:
    """An STL file's triangles, binary or ASCII, as one piece: [(T, 3, 3)] (m, as written)."""
    data = path.read_bytes()
    count = _stl_count(data[:84], len(data))
    if count is not None:
        return [np.frombuffer(data, _STL_RECORD, count, 84)["v"].astype(float)]
    verts = [line.split()[1:4] for line in data.decode(errors="replace").splitlines()
             if line.strip().startswith("vertex")]
    return [np.array(verts, dtype=float).reshape(-1, 3, 3)]


def write_binary_stl(triangles: np.ndarray, path) -> None:
    """(T, 3, 3) triangles as a binary STL file, each with its unit normal (right-handed)."""
    rec = np.zeros(len(triangles), _STL_RECORD)
    rec["v"] = triangles
    n = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    rec["n"] = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    Path(path).write_bytes(b"tacframe binary STL".ljust(80, b" ")
                           + np.uint32(len(rec)).tobytes() + rec.tobytes())


def obj_faces(path) -> tuple[np.ndarray, list[list[list[int]]]]:
    """An OBJ file's vertices (V, 3) and its faces, each a list of vertex indices (0-based), one
    list of faces for each of its objects or groups that has any: a V-HACD file's convex
    pieces."""
    verts, pieces = [], [[]]
    for line in path.read_text(errors="replace").splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v" and len(parts) >= 4:
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] in ("o", "g") and pieces[-1]:
            pieces.append([])
        elif parts[0] == "f":
            idx = [int(ref.split("/")[0]) for ref in parts[1:]]
            pieces[-1].append([k - 1 if k > 0 else len(verts) + k for k in idx])
    return np.array(verts, dtype=float).reshape(-1, 3), [p for p in pieces if p]


def _obj_pieces(path) -> list[np.ndarray]:
    """An OBJ file's faces as triangles (each polygon a fan), one (T, 3, 3) array for each of its
    objects or groups (m, as written), each of a V-HACD file's pieces a closed surface."""
    v, pieces = obj_faces(path)
    tris = [[(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)]
            for faces in pieces]
    return [v[np.array(t, dtype=int)] for t in tris if t]


def open_edges(triangles: np.ndarray) -> int:
    """How many edges of a triangle surface (T, 3, 3) border one triangle only, or more than
    two: none on a closed surface (vertices are matched by position, to a nanometre, as an STL
    file repeats them per triangle)."""
    keys = np.round(triangles.reshape(-1, 3) * 1e9).astype(np.int64)
    _, ids = np.unique(keys, axis=0, return_inverse=True)
    ids = ids.reshape(-1, 3)
    edges = np.sort(np.concatenate([ids[:, [0, 1]], ids[:, [1, 2]], ids[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]          # a degenerate triangle's collapsed edge
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int(np.count_nonzero(counts != 2))


def mesh_centroid_m(triangles: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre of mass of the solid a closed triangle surface bounds, at uniform density, and
    its volume (m, m³): by the divergence theorem, the sum over the tetrahedra each triangle
    spans with the origin, V_t = a · (b × c) / 6 and centroid (a + b + c) / 4, signed."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    total = float(vol.sum())
    if abs(total) < 1e-15:
        return np.zeros(3), 0.0
    return (vol[:, None] * (a + b + c) / 4.0).sum(axis=0) / total, abs(total)


MESH_URDF = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="{name}">
    <inertial>
      <origin xyz="{x!r} {y!r} {z!r}"/>
      <mass value="{mass!r}"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision>
  </link>
</robot>
"""


def require_mass(mesh_path: str, mass_kg: float | None) -> None:
    """A bare mesh's mass must be given (``world.object_mass_kg``): a ConfigError if not."""
    if mass_kg is None:
        raise ConfigError(f"{mesh_path}: a mesh carries no mass; set world.object_mass_kg",
                          key="world.object_mass_kg")


def mesh_urdf(mesh_path: str, mass_kg: float | None, directory) -> str:
    """A bare mesh file (OBJ or STL, in metres) as a one-link URDF object written into
    ``directory``: the mesh as both its visual and its collision shape, ``mass_kg``
    (``world.object_mass_kg``, required: a mesh carries no mass) at the centre of mass of the
    solid it bounds (uniform density, :func:`mesh_centroid_m`), and a placeholder inertia that
    the engines replace with their own from the collision shape (``object_inertia_from_file``
    false, the default). The URDF's friction is the engines' default for a file that sets none.
    An ASCII STL is written beside the URDF as a binary one, which is what the engines read.
    Errors name ``world.object`` or ``world.object_mass_kg``."""
    mesh = Path(mesh_path).expanduser().resolve()
    if not mesh.is_file():
        raise ConfigError(f"no mesh file at {mesh_path}", key="world.object")
    require_mass(mesh_path, mass_kg)
    try:
        pieces = (_stl_pieces if mesh.suffix.lower() == ".stl" else _obj_pieces)(mesh)
    except (ValueError, IndexError) as exc:
        raise ConfigError(f"{mesh_path}: not a mesh this reads ({exc})", key="world.object")
    if not pieces or not all(np.isfinite(t).all() for t in pieces):
        raise ConfigError(f"{mesh_path}: no faces, or vertices that are not numbers",
                          key="world.object")
    gaps = sum(open_edges(t) for t in pieces)
    solids = [mesh_centroid_m(t) for t in pieces]
    volume = sum(vol for _, vol in solids)
    if gaps or min(vol for _, vol in solids) <= 0.0:
        why = (f"{gaps} edge{'s' if gaps > 1 else ''} border{'' if gaps > 1 else 's'} one face "
               f"or more than two" if gaps else
               "they enclose no volume: a flat or degenerate surface")
        raise ConfigError(f"{mesh_path}: the faces do not bound a solid ({why}), so it has no "
                          f"centre of mass; close the mesh, or write a URDF with its inertial",
                          key="world.object")
    com = sum(c * vol for c, vol in solids) / volume      # the pieces' union, at one density
    name = "".join(ch if ch.isalnum() else "_" for ch in mesh.stem) or "mesh"
    if mesh.suffix.lower() == ".stl" and not stl_is_binary(mesh):
        mesh = Path(directory) / f"{name}.stl"            # the engines read binary STL only
        write_binary_stl(pieces[0], mesh)
    out = Path(directory) / f"{name}.urdf"
    out.write_text(MESH_URDF.format(name=name, x=float(com[0]), y=float(com[1]),
                                    z=float(com[2]), mass=float(mass_kg), mesh=mesh.as_posix()))
    return str(out)


def object_urdf(name: str, mass_kg: float | None):
    """The URDF file ``world.object`` loads from, and the folder to remove once the world closes
    (None): ``name`` itself, or for a bare mesh (.obj, .stl) the one-link URDF :func:`mesh_urdf`
    writes into a temporary folder. A leading ``~`` is the user's home, as for a mesh."""
    if name.lower().endswith(".urdf"):
        return str(Path(name).expanduser()), None
    files = tempfile.TemporaryDirectory(prefix="tacframe-object-")
    try:
        return mesh_urdf(name, mass_kg, files.name), files
    except Exception:
        files.cleanup()                 # a mesh refused leaves no folder behind
        raise
