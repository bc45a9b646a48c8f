"""The driver registry: (kind, name) -> factory, filled by plugins through ``tacframe_drivers``,
and the simulation engines the benches run on, through ``tacframe_engines``."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from tacframe.errors import PluginError, UnknownDriver, UsageError
from tacframe.interfaces import KINDS
from tacframe.params import Param, did_you_mean


@dataclass
class DriverContext:
    """What a factory gets besides its parameters."""

    role: str                    # e.g. "tactile.left", "gripper"
    world: Any = None            # the shared resource, when the config names one
    seed: int = 0
    config: dict = field(default_factory=dict)   # the whole resolved config, read-only


@dataclass(frozen=True)
class DriverSpec:
    """A driver a plugin provides."""

    kind: str
    name: str
    factory: Callable[[dict, DriverContext], Any]
    params: Sequence[Param] = ()
    description: str = ""
    plugin: str = ""             # filled in by the plugin manager
    # Checks of parameters that depend on each other, run with the config (so `tacframe check`
    # catches them) on the validated parameters; raises ConfigError naming the dotted key.
    check: Callable[[dict], None] | None = None
    # The world driver this one runs on (its ctx.world), if it needs one: checked with the config.
    world: str | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise PluginError(f"driver {self.name!r} has kind {self.kind!r}; kinds are {KINDS}")


@dataclass(frozen=True)
class CommandSpec:
    """A CLI command a plugin adds (``tacframe NAME ...``)."""

    name: str
    help: str
    configure: Callable[[Any], None]
    run: Callable[[Any], int]


@dataclass(frozen=True)
class EngineSpec:
    """A physics engine the benches can run on (``--engine NAME``): the config each scenario
    runs, a file the plugin ships, so that a bench runs from any folder."""

    name: str
    configs: Mapping[str, str]   # scenario ("air", "contact") -> the config's path
    description: str = ""
    plugin: str = ""             # filled in by the plugin manager


class Registry:
    """Name -> spec per kind. Lookup of an unknown name lists the known ones."""

    def __init__(self) -> None:
        self._specs: dict[tuple[str, str], DriverSpec] = {}
        # (kind, name) -> why it cannot be used: its plugin's extra is not installed
        self.unavailable: dict[tuple[str, str], str] = {}
        self.engines: dict[str, EngineSpec] = {}
        self.unavailable_engines: dict[str, str] = {}   # name -> why: its extra is missing

    def add(self, spec: DriverSpec) -> None:
        key = (spec.kind, spec.name)
        if key in self._specs:
            other = self._specs[key].plugin
            raise PluginError(f"plugin {spec.plugin!r} registers {spec.kind} driver {spec.name!r}, "
                              f"which plugin {other!r} already provides")
        self._specs[key] = spec

    def names(self, kind: str) -> list[str]:
        return sorted(name for k, name in self._specs if k == kind)

    def get(self, kind: str, name: str) -> DriverSpec:
        try:
            return self._specs[(kind, name)]
        except KeyError:
            if (kind, name) in self.unavailable:
                raise UnknownDriver(self.unavailable[(kind, name)]) from None
            known = self.names(kind)
            hint = did_you_mean(name, known)
            raise UnknownDriver(f"no {kind} driver named {name!r}{hint}; known {kind} drivers: "
                                f"{', '.join(known) or 'none (is its plugin installed?)'}") from None

    def __iter__(self):
        return iter(self._specs.values())

    def add_engine(self, spec: EngineSpec) -> None:
        if spec.name in self.engines:
            raise PluginError(f"plugin {spec.plugin!r} registers engine {spec.name!r}, which "
                              f"plugin {self.engines[spec.name].plugin!r} already provides")
        self.engines[spec.name] = spec

    def engine(self, name: str) -> EngineSpec:
        """The engine named ``name``; a UsageError names the installed ones, or what to install
        when its plugin's extra is missing."""
        try:
            return self.engines[name]
        except KeyError:
            if name in self.unavailable_engines:
                raise UsageError(self.unavailable_engines[name]) from None
            known = sorted(self.engines)
            raise UsageError(f"no engine named {name!r}{did_you_mean(name, known)}; "
                                f"installed engines: {', '.join(known) or 'none'}") from None
