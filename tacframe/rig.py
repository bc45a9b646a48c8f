"""A rig: the drivers a config names, built through the registry and opened in dependency order.

The world (shared resource) opens first and closes last; then the gripper, the arm, the tactile
sensors and the pose source. Closing goes in reverse and never opens the gripper.
"""
from __future__ import annotations

import sys
from typing import Any

from tacframe.config import Config
from tacframe.errors import ConfigError, DriverError, PluginError, TacframeError
from tacframe.interfaces import PROTOCOL_BY_KIND
from tacframe.registry import DriverContext, Registry

OPEN_ORDER = ("world", "gripper", "arm", "tactile", "pose")


class Rig:
    def __init__(self, cfg: Config, registry: Registry, seed: int = 0):
        self.cfg, self.registry, self.seed = cfg, registry, seed
        self.drivers: dict[str, Any] = {}
        self.opened: list[str] = []
        self.world: Any = None

    def build(self) -> None:
        for kind in OPEN_ORDER:
            for rc in self.cfg.of_kind(kind):
                spec = self.registry.get(kind, rc.driver)
                ctx = DriverContext(role=rc.role, world=self.world, seed=self.seed,
                                    config=self.cfg.raw)
                try:
                    driver = spec.factory(dict(rc.params), ctx)
                except ConfigError as exc:
                    raise exc.located(file=self.cfg.source) from None
                except TacframeError:
                    raise
                except Exception as exc:
                    raise DriverError(f"{rc.role}: driver {rc.driver!r} (plugin {spec.plugin}) "
                                      f"failed to build: {type(exc).__name__}: {exc}") from exc
                proto = PROTOCOL_BY_KIND[kind]
                if not isinstance(driver, proto):
                    raise PluginError(f"{rc.role}: driver {rc.driver!r} from plugin {spec.plugin} "
                                      f"does not implement {proto.__name__}")
                self.drivers[rc.role] = driver
                if kind == "world":
                    self.world = driver

    def open(self, keep_going: bool = False) -> dict[str, TacframeError]:
        """Open every driver in OPEN_ORDER. The first failure raises, unless ``keep_going``
        (``tacframe probe``): then each failure is returned by role and the rest still open,
        except that drivers are not opened on a world that did not open (they would fail on
        what it never built)."""
        failed: dict[str, TacframeError] = {}
        for role in self.drivers:            # insertion order is OPEN_ORDER
            if "world" in failed:
                failed[role] = DriverError(f"{role}: not opened: the world did not open")
                continue
            try:
                self.drivers[role].open()
            except Exception as exc:
                self._close_failed(role)
                if isinstance(exc, ConfigError):
                    err: TacframeError = exc.located(file=self.cfg.source)
                elif isinstance(exc, TacframeError):
                    err = exc
                else:
                    err = DriverError(f"{role}: failed to open: {type(exc).__name__}: {exc}")
                if not keep_going:
                    if err is exc:
                        raise
                    raise err from (None if isinstance(exc, ConfigError) else exc)
                failed[role] = err
                continue
            self.opened.append(role)
        return failed

    def _close_failed(self, role: str) -> None:
        """A driver whose open failed half-way may hold resources (a socket, a physics client)."""
        try:
            self.drivers[role].close()
        except Exception:
            pass

    def close(self, log=sys.stderr) -> list[str]:
        """Close in reverse order; an error in one close does not skip the others."""
        closed = []
        for role in reversed(self.opened):
            try:
                self.drivers[role].close()
            except Exception as exc:  # keep closing the rest
                print(f"tacframe: {role}: error while closing: {exc}", file=log)
            closed.append(role)
        self.opened = []
        return closed

    def get(self, kind: str) -> Any:
        rcs = self.cfg.of_kind(kind)
        return self.drivers[rcs[0].role] if rcs else None

    def tactile(self) -> list[tuple[str, Any]]:
        return [(rc.role, self.drivers[rc.role]) for rc in self.cfg.of_kind("tactile")]
