"""Obstacles: fixed bodies in the world (``world.obstacles``), never told to the controller.

Each is a mapping with ``shape`` (default box), ``position_m``, ``rpy_deg`` (default 0),
``friction`` (default 0.6) and the shape's own keys (:data:`SHAPES`). :func:`parse` checks
them without an engine, so ``tacframe check`` catches a bad one, naming its dotted key; each
engine builds the bodies.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from tacframe.errors import ConfigError
from tacframe.sim.spec import choice, mapping, number, only, vec3


def _urdf_path(value, key: str) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigError("missing: the URDF file's path", key=key)
    path = Path(value).expanduser()            # ~ is the home folder, as for world.object
    if not path.is_file():
        raise ConfigError(f"no URDF file at {value}", key=key)
    return str(path)


_POSITIVE = lambda value, key: number(value, key, positive=True)          # noqa: E731
# Per shape, its own keys besides shape, position_m, rpy_deg and friction: (reader, default;
# None: required).
# A cylinder's axis is its local z (rpy_deg turns it); a URDF is loaded with a fixed base.
SHAPES = {
    "box": {"size_m": (lambda value, key: vec3(value, key, positive=True), None)},
    "cylinder": {"radius_m": (_POSITIVE, None), "length_m": (_POSITIVE, None)},
    "sphere": {"radius_m": (_POSITIVE, None)},
    "urdf": {"path": (_urdf_path, None), "scale": (_POSITIVE, 1.0)},
}
_COMMON = ("shape", "position_m", "rpy_deg", "friction")
GREY = [0.5, 0.5, 0.55, 1]


@dataclass(frozen=True)
class Obstacle:
    shape: str
    position_m: list[float]
    rpy_rad: list[float]
    friction: float
    dims: dict = field(default_factory=dict)   # the shape's own values, checked


def parse(items, prefix: str = "world.obstacles") -> list[Obstacle]:
    """The obstacles of a config, checked; a ConfigError names the first bad key."""
    out = []
    for i, ob in enumerate(items or []):
        key = f"{prefix}.{i}"
        mapping(ob, key, "an obstacle")
        shape = choice(ob.get("shape", "box"), tuple(SHAPES), f"{key}.shape", "shape")
        only(ob, (*_COMMON, *SHAPES[shape]), key, f"a {shape} obstacle")
        rpy = vec3(ob.get("rpy_deg", [0.0, 0.0, 0.0]), f"{key}.rpy_deg")
        out.append(Obstacle(shape, vec3(ob.get("position_m"), f"{key}.position_m"),
                            [math.radians(x) for x in rpy],
                            number(ob.get("friction", 0.6), f"{key}.friction", nonnegative=True),
                            {name: read(ob.get(name, default), f"{key}.{name}")
                             for name, (read, default) in SHAPES[shape].items()}))
    return out


def check(items) -> None:
    """The ``world.obstacles`` parameter's check."""
    parse(items)
