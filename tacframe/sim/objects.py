"""The built-in objects, one description for every physics engine.

Each object is laid out in its own frame O with its longest dimension along x, its smallest along
y (the fingers close across it) and the middle one along z. An engine builds the collision shape
from :func:`parts` (boxes and convex hulls, in O, metres) and gives it the spec's mass, centre of
mass, friction and, for a compliant object, its contact stiffness; what only one engine needs (a
visual shape, how it models anisotropic friction) lives with that engine. ``docs/objects.md``
has the table.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    size_m: tuple[float, float, float]      # bounding box, x (long) > z (middle) > y (grasped)
    mass_kg: float
    friction: float
    property: str                           # the class property it stands for
    shape: str = "box"                      # box, cylinder_x, ellipsoid, stapler
    com_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    contact_stiffness_n_m: float | None = None   # compliant contact (soft objects)
    contact_damping: float | None = None         # N s/m
    anisotropic_friction: tuple[float, float, float] | None = None   # scales μ along x, y, z of O
    inner_mass_kg: float = 0.0              # the bottle's liquid, on a damped prismatic joint
    inner_travel_m: float = 0.0
    extra: dict = field(default_factory=dict)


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

# The bottle's liquid: damping of its joint (N s/m) and the friction that holds it still at rest
# (N), both small: it sloshes along the bottle as the bottle tilts.
INNER_DAMPING_N_S_M = 0.05
INNER_FRICTION_N = 0.002
INNER_RADIUS_M = 0.004


@dataclass(frozen=True)
class Part:
    """One convex piece of a collision shape in O: a box (``half_m``) or a hull (``vertices_m``)
    at ``position_m``."""

    kind: str                                        # "box" or "hull"
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    half_m: tuple[float, float, float] | None = None
    vertices_m: np.ndarray | None = None             # (K, 3)


def scaled(spec: ObjectSpec, size: float = 1.0, mass: float = 1.0, friction: float = 1.0,
           stiffness: float = 1.0) -> ObjectSpec:
    """The same object, resized, reweighted, with its friction scaled and, if its contact is
    compliant, its contact stiffness (robustness sweeps). A rigid object stays rigid: the gel,
    about 40 N/mm over the pad, is then the only compliance in the contact."""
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


def prism_vertices(length_m: float, diameter_m: float, sides: int = 16) -> list[list[float]]:
    """A cylinder along x as a ``sides``-gon prism. An engine's cylinder meets a flat pad at one
    or two points with almost no torsional grip; a real cylinder on a gel makes a strip along its
    length. Each face of the 16-gon is a 6 mm strip (for a 32 mm diameter), which the gel model
    then widens."""
    L, W = length_m, diameter_m
    return [[sx * L / 2, W / 2 * math.cos(2 * math.pi * (k + 0.5) / sides),
             W / 2 * math.sin(2 * math.pi * (k + 0.5) / sides)]
            for k in range(sides) for sx in (-1, 1)]


def ellipsoid_vertices(a: float, b: float, c: float, n: int = 10) -> list[list[float]]:
    """Points on an ellipsoid with semi-axes a, b, c, for its convex hull."""
    pts = []
    for i in range(n + 1):
        t = math.pi * i / n
        for j in range(2 * n):
            u = 2 * math.pi * j / (2 * n)
            pts.append([a * math.sin(t) * math.cos(u), b * math.sin(t) * math.sin(u), c * math.cos(t)])
    return pts


def stapler_boxes(spec: ObjectSpec) -> tuple[list[list[float]], list[list[float]]]:
    """(half extents, centres) of the stapler's base plate and upper arm. The arm's flanks are
    flush with the base's, as on a desk stapler, so pads closing at mid-height grip both (with an
    arm 0.9 W wide the pads would hold only the top 5 mm of the base plate, at the pad's edge)."""
    L, W, H = spec.size_m
    base_h, arm_h = 0.018, 0.026
    halves = [[L / 2, W / 2, base_h / 2], [0.42 * L, W / 2, arm_h / 2]]
    frames = [[0, 0, -H / 2 + base_h / 2], [0.06 * L, 0, H / 2 - arm_h / 2]]
    return halves, frames


def _box(spec):
    L, W, H = spec.size_m
    return [Part("box", half_m=(L / 2, W / 2, H / 2))]


def _prism(spec):
    return [Part("hull", vertices_m=np.array(prism_vertices(spec.size_m[0], spec.size_m[1])))]


def _ellipsoid(spec):
    L, W, H = spec.size_m
    return [Part("hull", vertices_m=np.array(ellipsoid_vertices(L / 2, W / 2, H / 2)))]


def _stapler(spec):
    halves, frames = stapler_boxes(spec)
    return [Part("box", tuple(f), tuple(h)) for h, f in zip(halves, frames)]


SHAPES = {"box": _box, "cylinder_x": _prism, "ellipsoid": _ellipsoid, "stapler": _stapler}


def parts(spec: ObjectSpec) -> list[Part]:
    """The collision shape of a built-in object, in its frame O."""
    return SHAPES[spec.shape](spec)


def builtin(params: dict, grasp_x_m) -> tuple[ObjectSpec, np.ndarray]:
    """The built-in object ``world.object`` names, scaled by the world's parameters, and where
    its true centre of mass lies from the model's (m, in O): moved along the long axis away from
    the grasp (``grasp_x_m(length)``, the grasp's side) by ``object_com_shift_fraction`` of the
    length, or toward it if negative. The grasp is still placed from the model's centre of mass,
    as a robot that estimates it from the shape would."""
    spec = scaled(BUILTIN[params["object"]], params["object_size_scale"],
                  params["object_mass_scale"], params["object_friction_scale"],
                  params["object_stiffness_scale"])
    away = -1.0 if grasp_x_m(spec.size_m[0]) > 0 else 1.0
    shift = np.array([away * params["object_com_shift_fraction"] * spec.size_m[0], 0.0, 0.0])
    return spec, shift


# World parameters that change a built-in object's model (their defaults change nothing).
BUILTIN_ONLY = ("object_size_scale", "object_mass_scale", "object_friction_scale",
                "object_stiffness_scale", "object_com_shift_fraction")


def check_file_object(params: dict) -> None:
    """A URDF object carries its own size, mass and friction: a ConfigError if ``params`` sets
    one of the built-ins' model parameters for it."""
    from tacframe.errors import ConfigError
    from tacframe.params import default_of
    from tacframe.sim.params import OBJECT_PARAMS
    for key in BUILTIN_ONLY:
        if params[key] != default_of(OBJECT_PARAMS, key):
            raise ConfigError(f"{key} applies to the built-in objects only; a URDF object "
                              f"carries its own", key=f"world.{key}")


# -- a bare mesh file as an object ---------------------------------------------------------------
MESH_SUFFIXES = (".obj", ".stl")


def _stl_pieces(path) -> list[np.ndarray]:
    """An STL file's triangles, binary or ASCII, as one piece: [(T, 3, 3)] (m, as written)."""
    data = path.read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if 84 + 50 * count == len(data):
            rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            return [np.frombuffer(data, rec, count, 84)["v"].astype(float)]
    verts = [line.split()[1:4] for line in data.decode(errors="replace").splitlines()
             if line.strip().startswith("vertex")]
    return [np.array(verts, dtype=float).reshape(-1, 3, 3)]


def _obj_pieces(path) -> list[np.ndarray]:
    """An OBJ file's faces as triangles (each polygon a fan), one (T, 3, 3) array for each of its
    objects or groups (m, as written): a V-HACD file's convex pieces, each a closed surface."""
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
            idx = [k - 1 if k > 0 else len(verts) + k for k in idx]
            pieces[-1] += [(idx[0], idx[i], idx[i + 1]) for i in range(1, len(idx) - 1)]
    v = np.array(verts, dtype=float).reshape(-1, 3)
    return [v[np.array(tris, dtype=int)] for tris in pieces if tris]


def open_edges(triangles: np.ndarray) -> int:
    """How many edges of a triangle surface (T, 3, 3) border one triangle only, or more than
    two: none on a closed surface (vertices are matched by position, to a nanometre, as an STL file repeats
    them per triangle)."""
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


def is_file_object(name: str) -> bool:
    """Whether ``world.object`` names a file: a URDF or a bare mesh."""
    return name.lower().endswith((".urdf",) + MESH_SUFFIXES)


def mesh_urdf(mesh_path: str, mass_kg: float | None, directory) -> str:
    """A bare mesh file (OBJ or STL, in metres) as a one-link URDF object written into
    ``directory``: the mesh as both its visual and its collision shape, ``mass_kg``
    (``world.object_mass_kg``, required: a mesh carries no mass) at the centre of mass of the
    solid it bounds (uniform density, :func:`mesh_centroid_m`), and a placeholder inertia that
    the engines replace with their own from the collision shape (``object_inertia_from_file``
    false, the default). The URDF's friction is the engines' default for a file that sets none.
    Errors name ``world.object`` or ``world.object_mass_kg``."""
    from pathlib import Path
    from tacframe.errors import ConfigError
    mesh = Path(mesh_path).expanduser().resolve()
    if not mesh.is_file():
        raise ConfigError(f"no mesh file at {mesh_path}", key="world.object")
    if mass_kg is None:
        raise ConfigError(f"{mesh_path}: a mesh carries no mass; set world.object_mass_kg",
                          key="world.object_mass_kg")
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
        raise ConfigError(f"{mesh_path}: the faces do not bound a solid ({gaps} edges border "
                          f"one face or more than two), so it has no centre of mass; close the "
                          f"mesh, or write a URDF with its inertial", key="world.object")
    com = sum(c * vol for c, vol in solids) / volume      # the pieces' union, at one density
    name = "".join(ch if ch.isalnum() else "_" for ch in mesh.stem) or "mesh"
    out = Path(directory) / f"{name}.urdf"
    out.write_text(MESH_URDF.format(name=name, x=float(com[0]), y=float(com[1]),
                                    z=float(com[2]), mass=float(mass_kg), mesh=mesh.as_posix()))
    return str(out)
