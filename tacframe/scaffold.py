"""``tacframe new-plugin NAME [--kind KIND]``: a distribution skeleton for a third-party driver.

It writes pyproject.toml (the ``tacframe`` entry point), a plugin module, a driver skeleton with
the interface's methods, a conformance test and a README. The skeleton's methods raise
NotImplementedError naming what to fill in, so its tests fail until the author does.
"""
from __future__ import annotations

import re
from pathlib import Path

from tacframe.errors import UsageError

CONTRACTS = {"tactile": "TactileSensorContract", "gripper": "GripperContract",
             "arm": "ArmContract", "pose": "PoseSourceContract"}

METHODS = {
    "tactile": '''    def read(self):
        """The newest TactileFrame (mm, N, sensor frame with +z toward the object), or None."""
        raise NotImplementedError("{cls}.read(): return the newest tacframe.TactileFrame")

    def zero(self):
        raise NotImplementedError("{cls}.zero(): make the current deformation the reference")
''',
    "gripper": '''    def set_force(self, force_n):
        raise NotImplementedError("{cls}.set_force(): command a grip force in N")

    def state(self):
        raise NotImplementedError("{cls}.state(): return tacframe.GripperState(opening_mm, "
                                  "force_n, timestamp_s, fault)")

    def release(self):
        raise NotImplementedError("{cls}.release(): open the fingers (the only call that may)")
''',
    "arm": '''    def pose(self):
        raise NotImplementedError("{cls}.pose(): return tacframe.ArmPose(position_m, R_GH, t)")

    def translate(self, delta_m, speed_m_s):
        raise NotImplementedError("{cls}.translate(): move by a world-frame vector in m")

    def rotate(self, rpy_rad):
        raise NotImplementedError("{cls}.rotate(): rotate by world-frame RPY in rad")

    def stop(self):
        raise NotImplementedError("{cls}.stop(): stop and hold the pose")
''',
    "pose": '''    def read(self):
        raise NotImplementedError("{cls}.read(): return tacframe.PoseSample(R_HO, timestamp_s)")
''',
}


def _files(name: str, kind: str) -> dict[str, str]:
    pkg = re.sub(r"\W", "_", name.lower())
    cls = "".join(p.capitalize() for p in re.split(r"[\W_]+", name) if p) or "Driver"
    driver_name = pkg.replace("tacframe_", "")
    return {
        "pyproject.toml": f'''[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "{name}"
version = "0.1.0"
description = "A tacframe {kind} driver"
requires-python = ">=3.11"
dependencies = ["tacframe"]

[project.entry-points.tacframe]
{driver_name} = "{pkg}.plugin"

[tool.setuptools]
packages = ["{pkg}"]
''',
        f"{pkg}/__init__.py": f'"""{name}: a tacframe {kind} driver."""\n',
        f"{pkg}/plugin.py": f'''"""Entry point of {name} (group ``tacframe``)."""
import tacframe
from tacframe import DriverSpec, Param

TACFRAME_PLUGIN_API = 1


@tacframe.hookimpl
def tacframe_drivers():
    from {pkg}.driver import {cls}
    return [DriverSpec("{kind}", "{driver_name}", {cls}, (
        Param("example", float, 1.0, "an example parameter: replace it", "unit"),
    ), "describe your driver here")]
''',
        f"{pkg}/driver.py": f'''"""The driver: fill in each method (docs/plugins.md of tacframe has the contract)."""


class {cls}:
    def __init__(self, params, ctx):
        self.params, self.ctx = params, ctx

    def open(self):
        pass

    def close(self):
        pass

''' + METHODS[kind].format(cls=cls),
        "tests/test_conformance.py": f'''"""The tacframe conformance suite for a {kind} driver: it fails until the driver is filled in."""
from tacframe.registry import DriverContext
from tacframe.testing import Harness, {CONTRACTS[kind]}

from {pkg}.driver import {cls}


class Test{cls}({CONTRACTS[kind]}):
    def make(self):
        driver = {cls}({{"example": 1.0}}, DriverContext(role="{kind}"))
        return Harness(driver, advance=lambda: None)
''',
        "README.md": f'''# {name}

A tacframe {kind} driver. `pip install -e .` and it appears in `tacframe plugins` as
`{kind}:{driver_name}`; use it in a config as `driver: {driver_name}`.

Fill in `{pkg}/driver.py`, then run `pytest`: the conformance suite says what is missing.
''',
    }


def configure(p) -> None:
    p.add_argument("name", help="the distribution's name, e.g. tacframe-mysensor")
    p.add_argument("--kind", default="tactile", choices=sorted(CONTRACTS),
                   help="the kind of driver it provides, with that kind's conformance suite "
                        "(default tactile)")
    p.add_argument("--dir", default=None, help="where to create it (default: ./NAME)")


def run(args) -> int:
    if not re.fullmatch(r"[A-Za-z][\w\-]*", args.name):
        raise UsageError(f"{args.name!r} is not a distribution name (letters, digits, - and _)")
    root = Path(args.dir or args.name)
    if root.exists() and any(root.iterdir()):
        raise UsageError(f"{root} exists and is not empty")
    for rel, text in _files(args.name, args.kind).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    print(f"created {root}: fill in the driver, then `pip install -e {root}` and `pytest {root}`")
    return 0
