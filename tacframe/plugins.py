"""Plugin discovery and isolation.

Entry points in the group ``tacframe`` are loaded one by one. A plugin that fails to import, targets
another plugin-API version, or whose hooks fail is recorded as ``broken`` with its error, and the
others keep working. Only a run that needs a broken plugin's driver fails.
"""
from __future__ import annotations

import importlib.util
import traceback
from dataclasses import dataclass, field, replace
from importlib.metadata import EntryPoint, entry_points
from types import ModuleType
from typing import Any, Iterable

import pluggy

from tacframe import PLUGIN_API_VERSION, hookspecs
from tacframe.errors import PluginAPIMismatch, PluginError
from tacframe.registry import CommandSpec, DriverSpec, EngineSpec, Registry

ENTRY_POINT_GROUP = "tacframe"


@dataclass
class PluginInfo:
    name: str
    distribution: str
    version: str
    status: str = "ok"                 # "ok", "broken", or "not installed" (an extra is missing)
    error: str | None = None
    drivers: list[tuple[str, str]] = field(default_factory=list)
    engines: list[str] = field(default_factory=list)

    def as_json(self) -> dict:
        return {"name": self.name, "distribution": self.distribution, "version": self.version,
                "status": self.status, "error": self.error,
                "drivers": [{"kind": k, "name": n} for k, n in self.drivers],
                "engines": list(self.engines)}


def _check_api(module: ModuleType, name: str, dist: str) -> None:
    api = getattr(module, "TACFRAME_PLUGIN_API", None)
    if api is None:
        raise PluginAPIMismatch(f"plugin {name!r} ({dist}) does not declare TACFRAME_PLUGIN_API; "
                                f"this tacframe provides plugin API {PLUGIN_API_VERSION}")
    if api != PLUGIN_API_VERSION:
        raise PluginAPIMismatch(f"plugin {name!r} ({dist}) targets plugin API {api}, but this "
                                f"tacframe provides {PLUGIN_API_VERSION}; upgrade one of them")


class PluginManager:
    """Loads plugins, validates their hooks and fills the driver registry."""

    def __init__(self) -> None:
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.registry = Registry()
        self.infos: list[PluginInfo] = []
        self.commands: list[CommandSpec] = []

    # -- loading ---------------------------------------------------------------------------
    def load_entry_points(self, eps: Iterable[EntryPoint] | None = None) -> None:
        if eps is None:
            eps = entry_points(group=ENTRY_POINT_GROUP)
        for ep in sorted(eps, key=lambda e: e.name):
            dist = ep.dist.name if ep.dist is not None else "?"
            ver = ep.dist.version if ep.dist is not None else "?"
            info = PluginInfo(ep.name, dist, ver)
            try:
                module = ep.load()
                self.register_module(module, info)
            except Exception as exc:  # isolate: record and go on
                info.status, info.error = "broken", _describe(exc)
            self.infos.append(info)

    def register_module(self, module: Any, info: PluginInfo) -> None:
        """Register one plugin module (or object); raise PluginError on any problem.

        A plugin whose ``TACFRAME_REQUIRES`` ({importable module: what to install}) names a
        module that is not installed is recorded as ``not installed``: its hooks are not
        registered, and a config that names one of its drivers is told what to install."""
        _check_api(module, info.name, info.distribution)
        missing = {m: need for m, need in (getattr(module, "TACFRAME_REQUIRES", None) or {}).items()
                   if importlib.util.find_spec(m) is None}
        if missing:
            needs = sorted(set(missing.values()))
            info.status = "not installed"
            info.error = (f"needs {', '.join(sorted(missing))}: pip install "
                          f"{' '.join(repr(n) for n in needs)}")
            specs = self._call_own(module, "tacframe_drivers")
            info.drivers = [(spec.kind, spec.name) for spec in specs]
            for spec in specs:
                self.registry.unavailable[(spec.kind, spec.name)] = (
                    f"the {spec.kind} driver {spec.name!r} is in plugin {info.name!r}, which is "
                    f"not installed: it {info.error}")
            info.engines = [e.name for e in self._call_own(module, "tacframe_engines")]
            for name in info.engines:
                self.registry.unavailable_engines[name] = (
                    f"the engine {name!r} is in plugin {info.name!r}, which is not installed: "
                    f"it {info.error}")
            return
        try:
            self.pm.register(module, name=info.name)
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            self._unregister(info.name)
            raise PluginError(f"plugin {info.name!r} ({info.distribution}): {exc}") from None
        try:
            specs = self._call_own(module, "tacframe_drivers")
            commands = self._call_own(module, "tacframe_commands")
            engines = self._call_own(module, "tacframe_engines")
            added = []
            for spec in specs:
                if not isinstance(spec, DriverSpec):
                    raise PluginError(f"plugin {info.name!r}: tacframe_drivers returned "
                                      f"{type(spec).__name__}, expected DriverSpec")
                spec = replace(spec, params=tuple(spec.params), plugin=info.name)
                self.registry.add(spec)
                added.append(spec)
            for cmd in commands:
                if not isinstance(cmd, CommandSpec):
                    raise PluginError(f"plugin {info.name!r}: tacframe_commands returned "
                                      f"{type(cmd).__name__}, expected CommandSpec")
            for engine in engines:
                if not isinstance(engine, EngineSpec):
                    raise PluginError(f"plugin {info.name!r}: tacframe_engines returned "
                                      f"{type(engine).__name__}, expected EngineSpec")
            for engine in engines:
                self.registry.add_engine(replace(engine, configs=dict(engine.configs),
                                                 plugin=info.name))
            self.commands.extend(commands)
            info.drivers = [(s.kind, s.name) for s in added]
            info.engines = [e.name for e in engines]
        except Exception:
            self._unregister(info.name)
            raise

    def _call_own(self, module: Any, hook: str) -> list:
        fn = getattr(module, hook, None)
        if fn is None:
            return []
        result = fn()
        return list(result or [])

    def _unregister(self, name: str) -> None:
        plugin = self.pm.get_plugin(name)
        if plugin is not None:
            self.pm.unregister(plugin)

    # -- observers -------------------------------------------------------------------------
    def observers_for(self, options: dict) -> list[Any]:
        out: list[Any] = []
        for result in self.pm.hook.tacframe_observers(options=options):
            out.extend(result or [])
        return out

    def info(self, name: str) -> PluginInfo | None:
        return next((i for i in self.infos if i.name == name), None)


def _describe(exc: BaseException) -> str:
    if isinstance(exc, PluginError):
        return str(exc)
    frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    where = f" at {frame.filename}:{frame.lineno}" if frame else ""
    return f"{type(exc).__name__}: {exc}{where}"


_default: PluginManager | None = None


def default_manager() -> PluginManager:
    """The process-wide manager with every installed plugin loaded (once)."""
    global _default
    if _default is None:
        _default = PluginManager()
        _default.load_entry_points()
    return _default
