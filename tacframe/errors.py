"""The exception tree, and the one place that maps it to exit codes.

::

    TacframeError
    ├── UsageError              bad command line                     exit 2
    ├── ConfigError             bad YAML, key or value (file + key)  exit 2
    │   └── ObjectRefused       the rig cannot pivot this object (the physics why)
    ├── PluginError             a plugin failed to load or register  exit 2
    │   └── PluginAPIMismatch   it targets another plugin-API version
    ├── UnknownDriver           no driver of that kind and name      exit 2
    └── DriverError             a driver could not do what it was asked   exit 3
        ├── SensorTimeout       no fresh data within the allowed age
        ├── DeviceFault         the device reports a fault, or the link is lost
        └── GraspFailed         the pads do not hold the object at the commanded force

``interrupted`` (SIGINT, SIGTERM) is not an error: the host turns it into an outcome, exit 130.
"""
from __future__ import annotations


class TacframeError(Exception):
    """Base of every error tacframe raises on purpose."""


class UsageError(TacframeError):
    """The command line does not make sense."""


class ConfigError(TacframeError):
    """A config that cannot be used. Names the file, the dotted key and, where known, the line."""

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 line: int | None = None):
        self.file, self.key, self.line, self.detail = file, key, line, message
        super().__init__(self._render())

    def _render(self) -> str:
        where = self.file or "<config>"
        if self.line is not None:
            where += f":{self.line}"
        if self.key:
            where += f": {self.key}"
        return f"{where}: {self.detail}"

    def __reduce__(self):
        """Pickled whole (a bench's worker process or Ray task raises it in another process):
        by default only the rendered message would travel, and be located again."""
        return (_rebuild_config_error, (type(self), self.detail, self.file, self.key, self.line))

    def located(self, *, file: str | None = None, line: int | None = None) -> "ConfigError":
        """A copy, of the same class, with the file and line filled in where they were unknown."""
        return type(self)(self.detail, file=self.file or file, key=self.key,
                           line=self.line if self.line is not None else line)


def world_needed(world: str, key: str) -> ConfigError:
    """A driver given another world than the one it runs on (``DriverSpec.world``)."""
    return ConfigError(f"needs the {world} world: add `world: {{driver: {world}}}`", key=key)


def _rebuild_config_error(cls, message, file, key, line) -> ConfigError:
    return cls(message, file=file, key=key, line=line)


class ObjectRefused(ConfigError):
    """The configured object is outside what the rig can do (too wide for the opening, too
    heavy for the grip, a lever too short): checked before the episode, reported as the outcome
    ``refused`` with the reason."""


class PluginError(TacframeError):
    """A plugin could not be loaded or registered. Names the plugin and its distribution."""


class PluginAPIMismatch(PluginError):
    """A plugin targets a plugin-API version this tacframe does not provide."""


class UnknownDriver(ConfigError):
    """No driver of that kind is registered under that name."""


class DriverError(TacframeError):
    """A driver failed at run time. Names the driver and, where it has one, the device address."""


class SensorTimeout(DriverError):
    """No fresh data arrived within the allowed age."""


class DeviceFault(DriverError):
    """The device reports a fault, or the link to it is lost."""


class GraspFailed(DriverError):
    """After the initial grasp, a pad or the gripper does not carry the commanded force: the
    object is not in the hand, and the method must not run."""


EXIT_SUCCESS = 0
EXIT_FAILED = 1          # the episode ended slipped or stopped
EXIT_USAGE = 2           # config or usage error
EXIT_ABORTED = 3         # aborted on a fault
EXIT_INTERRUPTED = 130   # SIGINT / SIGTERM

_EXIT_BY_ERROR: tuple[tuple[type[BaseException], int], ...] = (
    (UsageError, EXIT_USAGE),
    (ConfigError, EXIT_USAGE),
    (PluginError, EXIT_USAGE),
    (DriverError, EXIT_ABORTED),
    (KeyboardInterrupt, EXIT_INTERRUPTED),
)

EXIT_BY_OUTCOME = {
    "success": EXIT_SUCCESS,
    "slipped": EXIT_FAILED,
    "stopped": EXIT_FAILED,
    "refused": EXIT_USAGE,
    "aborted": EXIT_ABORTED,
    "interrupted": EXIT_INTERRUPTED,
}


def exit_code_for(exc: BaseException) -> int:
    """The exit code for an exception; anything unexpected is an abort (3)."""
    for kind, code in _EXIT_BY_ERROR:
        if isinstance(exc, kind):
            return code
    return EXIT_ABORTED
