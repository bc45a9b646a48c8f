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
from pathlib import Path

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


def check_object_params(params: dict) -> None:
    """The world's object keys that depend on each other, checked with the config (a world
    driver's ``DriverSpec.check``): a URDF or mesh object carries its own size, mass and
    friction, so setting one of the built-ins' model parameters for it is a ConfigError; a bare
    mesh needs ``object_mass_kg``."""
    from tacframe.errors import ConfigError
    from tacframe.params import default_of
    from tacframe.sim.mesh import MESH_SUFFIXES, require_mass
    from tacframe.sim.params import OBJECT_PARAMS
    name = params["object"]
    if not is_file_object(name):
        return
    if name.lower().endswith(MESH_SUFFIXES):
        require_mass(name, params["object_mass_kg"])
    for key in BUILTIN_ONLY:
        if params[key] != default_of(OBJECT_PARAMS, key):
            raise ConfigError(f"{key} applies to the built-in objects only; a URDF object "
                              f"carries its own", key=f"world.{key}")


def is_file_object(name: str) -> bool:
    """Whether ``world.object`` names a file: a URDF, or a bare mesh (tacframe.sim.mesh)."""
    from tacframe.sim.mesh import MESH_SUFFIXES
    return name.lower().endswith((".urdf",) + MESH_SUFFIXES)


def check_object(name: str) -> None:
    """``world.object``, checked before any engine opens (so ``tacframe check`` catches it): a
    built-in object's name, or a URDF, OBJ or STL file that exists, a URDF one that both engines
    can build a rigid object from (:func:`tacframe.sim.shape.check_urdf`); else a ValueError."""
    if name in BUILTIN:
        return
    if is_file_object(name):
        path = Path(name).expanduser()
        if not path.is_file():
            kind = "URDF" if name.lower().endswith(".urdf") else "mesh"
            raise ValueError(f"no {kind} file at {name}")
        if name.lower().endswith(".urdf"):
            from tacframe.sim.shape import check_urdf
            check_urdf(path)
        return
    from tacframe.params import did_you_mean
    raise ValueError(f"{name!r} is neither a built-in object nor a .urdf, .obj or .stl path"
                     f"{did_you_mean(name, BUILTIN)}; built-ins: {', '.join(sorted(BUILTIN))}")
