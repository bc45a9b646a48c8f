"""Config: YAML loaded safely, ``--set`` overrides, validation with located errors.

Layout (top-level sections)::

    world:    {driver: NAME, ...}           # the shared resource (simulation, CAN bus); optional
    tactile:  {left: {driver: NAME, R_HC: 3x3, ...}, right: {...}}
    gripper:  {driver: NAME, ...}
    arm:      {driver: NAME, ...}
    pose:     {driver: NAME, ...}
    task:     {scenario, ablation, target_deg, ...method parameters, phases: [...]}
    safety:   {grip_force_n: [min, max], max_speed_m_s, max_rotation_deg_per_cycle, workspace_m}
    host:     {mode, rate_hz, watchdog_periods, hold_timeout_s}

Every error is a :class:`ConfigError` with the file, the dotted key and, where the key is in the
file, its line.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from tacframe.errors import ConfigError, world_needed
from tacframe.params import Param, did_you_mean, validate_params
from tacframe.registry import Registry

import re

_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # the C loader where libyaml is built in


class _Loader(_Base):  # type: ignore[misc, valid-type]
    """Safe loading, plus YAML 1.2 floats: ``1e-3`` is a number, not the string PyYAML makes it."""


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in _Base.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))

SINGLE_ROLES = ("world", "gripper", "arm", "pose")
SECTIONS = ("world", "tactile", "gripper", "arm", "pose", "task", "safety", "host")


def _rotation_check(value: Any) -> None:
    m = np.asarray(value, dtype=float)
    if not np.allclose(m @ m.T, np.eye(3), atol=1e-3) or np.linalg.det(m) < 0:
        raise ValueError("is not a rotation matrix (orthonormal, det +1)")


#: Keys the core reads from every tactile sensor's section, beside the driver's own.
TACTILE_CORE_PARAMS = (
    Param("R_HC", list, shape=(3, 3), check=_rotation_check,
          doc="sensor-to-hand rotation, from the mounting calibration (calibration/README.md)"),
)

SAFETY_PARAMS = (
    Param("grip_force_n", list, [0.5, 20.0], "safe grip-force range [min, max]", "N", shape=(2,)),
    Param("max_speed_m_s", float, 0.05, "translation speed limit", "m/s", min=0.0),
    Param("max_rotation_deg_per_cycle", float, 3.0, "per-axis RPY limit per cycle", "deg",
          min=0.0, max=10.0),
    Param("workspace_m", dict, {"min": [-1.0, -1.0, -0.05], "max": [1.0, 1.0, 1.5]},
          "box the gripper origin must stay in, world frame", "m"),
)

HOST_PARAMS = (
    Param("mode", str, "auto", "lockstep (simulated clock), paced (by the sensors) or auto",
          choices=("auto", "lockstep", "paced")),
    Param("rate_hz", float, 30.0, "control rate; in paced mode the sensors' frame rate",
          "Hz", min=1.0, max=2000.0),
    Param("watchdog_periods", float, 3.0, "a sensor frame older than this many periods is stale",
          min=1.0),
    Param("hold_timeout_s", float, 1.0, "a safe hold that lasts longer aborts the episode", "s",
          min=0.0),
    Param("settle_s", float, 0.5, "time to settle after the initial grasp, before control", "s",
          min=0.0),
    # An object whose weight turns it in the grip as it is let go would start the method
    # already swinging, often away from the target (docs/results.md, "Settling").
    Param("settle_max_rate_deg_s", (float, type(None)), 5.0, "while settling, an object turning "
          "in the grip at this rate or faster (the pose source) raises the grip by "
          "settle_force_gain each cycle, up to the safety maximum, and the method starts from the "
          "force reached (null: the grip stays at the phase's force)", "deg/s", min=0.0),
    Param("settle_force_gain", float, 1.25, "the grip's factor per cycle while the object turns "
          "during settling", min=1.0, max=4.0),
    # The grasp and drop checks (tacframe/method/grasp_monitor.py) read each pad's normal load
    # and the gripper's measured force against the command.
    Param("grasp_min_force_fraction", float, 0.7, "after settling, the gripper must measure this "
          "share of the commanded force and each pad carry drop_force_fraction of it, else the "
          "episode aborts: grasp failed", min=0.0, max=1.0),
    Param("grasp_timeout_s", float, 1.0, "how long after settle_s the grasp may take to reach "
          "the commanded force before the episode aborts", "s", min=0.0),
    Param("drop_force_fraction", float, 0.25, "a pad or the gripper carrying less than this "
          "share of the commanded force for drop_cycles cycles means the object was dropped",
          min=0.0, max=1.0),
    Param("drop_cycles", int, 3, "consecutive cycles of too little load before a drop is "
          "declared (one frame of a stick-slip release is not a drop)", min=1),
)


@dataclass
class RoleConfig:
    """One driver instance: its role, driver name and validated parameters."""

    role: str
    kind: str
    driver: str
    params: dict
    R_HC: np.ndarray | None = None


@dataclass
class Config:
    source: str
    raw: dict                                  # the YAML with --set applied
    roles: dict[str, RoleConfig] = field(default_factory=dict)   # "gripper", "tactile.left", ...
    task: dict = field(default_factory=dict)
    safety: dict = field(default_factory=dict)
    host: dict = field(default_factory=dict)

    def of_kind(self, kind: str) -> list[RoleConfig]:
        return [r for r in self.roles.values() if r.kind == kind]


# -- reading and overrides --------------------------------------------------------------------

def read_yaml(path: str | Path) -> tuple[dict, str]:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", file=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read: {exc}", file=str(path)) from None
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(f"not valid YAML: {problem}", file=str(path), line=line) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"the top level must be a mapping, got {type(data).__name__}",
                          file=str(path), line=1)
    return data, text


def parse_override(item: str) -> tuple[str, Any]:
    """``"a.b.c=VALUE"`` -> ``("a.b.c", value)``, the value parsed as a YAML scalar."""
    if "=" not in item:
        raise ConfigError(f"--set {item!r}: expected KEY=VALUE", key=item)
    key, _, text = item.partition("=")
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {item!r}: the key must be dotted names like task.target_deg",
                          key=key or item)
    try:
        value = yaml.load(text, Loader=_Loader) if text.strip() else None
    except yaml.YAMLError as exc:
        raise ConfigError(f"--set {item!r}: the value is not a YAML value ({exc})", key=key) from None
    return key, value


def apply_overrides(data: dict, overrides: Iterable[str]) -> dict:
    out = copy.deepcopy(data)
    for item in overrides:
        key, value = parse_override(item)
        node: Any = out
        parts = key.split(".")
        for depth, part in enumerate(parts[:-1]):
            here = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                node = node[_list_index(node, part, here)]
                continue
            if not isinstance(node, dict):
                raise ConfigError(f"--set: {'.'.join(parts[:depth])} is not a mapping", key=key)
            if node.get(part) is None:
                node[part] = {}
            node = node[part]
        last = parts[-1]
        if isinstance(node, list):
            node[_list_index(node, last, key)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise ConfigError(f"--set: {'.'.join(parts[:-1])} is not a mapping", key=key)
    return out


def _list_index(node: list, part: str, key: str) -> int:
    try:
        i = int(part)
        node[i]
        return i
    except (ValueError, IndexError):
        raise ConfigError(f"--set: {part!r} is not an index of a list of {len(node)}", key=key) from None


def line_of(text: str, dotted: str) -> int | None:
    """The 1-based line of a dotted key in YAML text, or of its nearest existing parent."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    best = node.start_mark.line + 1 if node is not None else None
    for part in dotted.split("."):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == part:
                    best, node = k.start_mark.line + 1, v
                    break
            else:
                return best
        elif isinstance(node, yaml.SequenceNode) and part.isdigit() and int(part) < len(node.value):
            node = node.value[int(part)]
            best = node.start_mark.line + 1
        else:
            return best
    return best


# -- validation --------------------------------------------------------------------------------

def _mapping(value: Any, key: str) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"expected a mapping, got {type(value).__name__} {value!r}", key=key)
    return value


def _role(kind: str, role: str, section: Any, registry: Registry, extra: tuple[Param, ...] = ()
          ) -> RoleConfig:
    section = _mapping(section, role)
    name = section.get("driver")
    if not isinstance(name, str):
        raise ConfigError("required: the driver's name (see `tacframe plugins`)", key=f"{role}.driver")
    try:
        spec = registry.get(kind, name)
    except ConfigError as exc:
        raise ConfigError(exc.detail, key=f"{role}.driver") from None
    own = {k: v for k, v in section.items() if k not in {p.name for p in extra}}
    params = validate_params(spec.params, own, role, extra_known=("driver",))
    if spec.check is not None:
        spec.check(params)
    core = validate_params(extra, {k: v for k, v in section.items() if k in {p.name for p in extra}},
                           role)
    rc = RoleConfig(role, kind, name, params)
    if "R_HC" in core:
        rc.R_HC = np.asarray(core["R_HC"], dtype=float)
    return rc


def validate(data: dict, registry: Registry, *, source: str = "<config>",
             require: Iterable[str] = (), task_params: tuple[Param, ...] = (),
             phase_params: tuple[Param, ...] = ()) -> Config:
    """Validate a config mapping. ``require`` lists roles that must be present (kinds, or
    ``"task"``). ``task_params`` are the method's declared parameters."""
    for key in data:
        if key not in SECTIONS:
            raise ConfigError(f"unknown section{did_you_mean(str(key), SECTIONS)}; sections are "
                              f"{', '.join(SECTIONS)}", key=str(key))
    cfg = Config(source=source, raw=data)
    for kind in SINGLE_ROLES:
        if data.get(kind) is not None:
            cfg.roles[kind] = _role(kind, kind, data[kind], registry)
    tactile = data.get("tactile")
    if tactile is not None:
        for name, section in _mapping(tactile, "tactile").items():
            role = f"tactile.{name}"
            cfg.roles[role] = _role("tactile", role, section, registry, TACTILE_CORE_PARAMS)
    _check_worlds(cfg, registry)
    cfg.safety = validate_params(SAFETY_PARAMS, _mapping(data.get("safety") or {}, "safety"),
                                 "safety")
    _check_safety(cfg.safety)
    cfg.host = validate_params(HOST_PARAMS, _mapping(data.get("host") or {}, "host"), "host")
    if data.get("task") is not None or "task" in require:
        cfg.task = validate_task(_mapping(data.get("task") or {}, "task"), task_params, phase_params)
    for need in require:
        if need == "task":
            continue
        if need == "tactile":
            if not cfg.of_kind("tactile"):
                raise ConfigError("required: at least one tactile sensor", key="tactile")
        elif need not in cfg.roles:
            raise ConfigError(f"required for this command: a {need} driver", key=need)
    return cfg


def _check_worlds(cfg: Config, registry: Registry) -> None:
    """A driver that runs on one world (its ``DriverSpec.world``) needs that world driver."""
    world = cfg.roles.get("world")
    for rc in cfg.roles.values():
        need = registry.get(rc.kind, rc.driver).world
        if need is not None and (world is None or world.driver != need):
            raise world_needed(need, f"{rc.role}.driver")


def _check_safety(safety: dict) -> None:
    lo, hi = safety["grip_force_n"]
    if not (0 <= lo < hi):
        raise ConfigError(f"must be [min, max] with 0 <= min < max, got {[lo, hi]}",
                          key="safety.grip_force_n")
    ws = safety["workspace_m"]
    for end in ("min", "max"):
        v = ws.get(end)
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) for x in v)):
            raise ConfigError("expected a list of 3 numbers", key=f"safety.workspace_m.{end}")
    extra = set(ws) - {"min", "max"}
    if extra:
        raise ConfigError("unknown key; known keys here: max, min",
                          key=f"safety.workspace_m.{sorted(extra)[0]}")
    if any(a >= b for a, b in zip(ws["min"], ws["max"])):
        raise ConfigError("min must be below max on every axis", key="safety.workspace_m")


def validate_task(section: dict, task_params: tuple[Param, ...], phase_params: tuple[Param, ...]) -> dict:
    phases_raw = section.get("phases")
    base = {k: v for k, v in section.items() if k != "phases"}
    if phases_raw is None:
        task = validate_params(task_params, base, "task")
        task["phases"] = [dict(task)]
        return task
    if not isinstance(phases_raw, list) or not phases_raw:
        raise ConfigError("expected a non-empty list of phases", key="task.phases")
    # Phase-level keys override the task-level ones; required keys may come from either level.
    lenient = tuple(Param(p.name, p.kind, None if p.required else p.default, p.doc, p.unit,
                          p.choices, p.min, p.max, p.shape, p.check) for p in task_params)
    task = validate_params(lenient, base, "task")
    phases = []
    for i, ph in enumerate(phases_raw):
        merged = {**{k: v for k, v in base.items()}, **_mapping(ph, f"task.phases.{i}")}
        phases.append(validate_params(task_params + phase_params, merged, f"task.phases.{i}"))
    task["phases"] = phases
    return task


def load(path: str | Path, registry: Registry, overrides: Iterable[str] = (), *,
         require: Iterable[str] = (), task_params: tuple[Param, ...] = (),
         phase_params: tuple[Param, ...] = ()) -> Config:
    """Read, override and validate; every error is located: at the ``--set`` that gave the key
    its value, or in the file."""
    data, text = read_yaml(path)
    overrides = list(overrides)
    try:
        data = apply_overrides(data, overrides)
        return validate(data, registry, source=str(path), require=require,
                        task_params=task_params, phase_params=phase_params)
    except ConfigError as exc:
        given = _override_of(overrides, exc.key)
        if given is not None:
            raise exc.located(file=f"{path} (--set {given})") from None
        line = line_of(text, exc.key) if exc.key else None
        raise exc.located(file=str(path), line=line) from None


def _override_of(overrides: list[str], key: str | None) -> str | None:
    """The last ``--set`` whose key is ``key`` or holds it, or None."""
    for item in reversed(overrides):
        name = item.split("=", 1)[0].strip()
        if key and (key == name or key.startswith(name + ".")):
            return item
    return None
