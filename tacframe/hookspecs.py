"""Hook specifications: each stub's docstring is the contract.

A plugin is a module (named by an entry point in the group ``tacframe``) that sets
``TACFRAME_PLUGIN_API = 1`` and implements any of these hooks with ``@tacframe.hookimpl``.
Observers (recorders, live displays) may also be objects registered for one run.
"""
from __future__ import annotations

from typing import Any

import pluggy

PROJECT = "tacframe"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def tacframe_drivers() -> list[Any]:
    """Return the drivers this plugin provides, as a list of :class:`tacframe.DriverSpec`.

    Called once, when the plugin is loaded. Each spec gives the kind (``tactile``, ``gripper``,
    ``arm``, ``pose`` or ``world``), a name unique within its kind, a factory
    ``factory(params: dict, ctx: DriverContext) -> driver`` and the declared parameters.
    All results are collected; two plugins claiming one (kind, name) is an error.
    """


@hookspec
def tacframe_engines() -> list[Any]:
    """Return the simulation engines this plugin provides, as a list of
    :class:`tacframe.registry.EngineSpec`: a name (``--engine NAME`` on every bench) and, per
    scenario (``air``, ``contact``), the path of a config the plugin ships as package data.

    Called once, when the plugin is loaded. Two plugins claiming one name is an error.
    """


@hookspec
def tacframe_commands() -> list[Any]:
    """Return extra CLI commands as a list of :class:`tacframe.registry.CommandSpec`.

    Called once when the CLI builds its parser. ``configure(parser)`` adds arguments to an
    ``argparse`` sub-parser; ``run(args) -> int`` returns the exit code.
    """


@hookspec
def tacframe_observers(options: dict) -> list[Any]:
    """Return observer objects for one run, given the run's options (e.g. ``{"record": path}``).

    Each object implements any of ``tacframe_episode_start``, ``tacframe_cycle``,
    ``tacframe_event`` and ``tacframe_episode_end`` and is registered for the run only.
    Return an empty list when the options do not ask for you.
    """


@hookspec
def tacframe_episode_start(info: dict) -> None:
    """An episode starts. ``info`` has the resolved config, the seed and the plugin versions."""


@hookspec
def tacframe_cycle(record: Any) -> None:
    """One control cycle finished. ``record`` is a :class:`tacframe.records.CycleRecord`.

    Called on the control loop: keep it fast, copy what you keep, never raise. An observer that
    raises is unregistered for the rest of the run and the error is reported as an event.
    """


@hookspec
def tacframe_event(event: dict) -> None:
    """Something happened: ``{"t_s", "kind", "detail"}``, kind one of ``phase``, ``watchdog``,
    ``fault``, ``hold``, ``outcome``, ``observer_error``, ``probe`` or ``update``."""


@hookspec
def tacframe_episode_end(result: dict) -> None:
    """The episode ended; ``result`` is the ``tacframe run --json`` object. Flush here."""
