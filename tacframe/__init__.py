"""tacframe: tactile in-hand reorientation with two-fingered grippers.

The core never imports a plugin. Plugins import the public names re-exported here.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("tacframe")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

#: The plugin API a plugin declares as ``TACFRAME_PLUGIN_API`` in its entry-point module.
PLUGIN_API_VERSION = 1

from tacframe.errors import (  # noqa: E402
    ConfigError,
    DeviceFault,
    DriverError,
    GraspFailed,
    ObjectRefused,
    PluginError,
    SensorTimeout,
    TacframeError,
)
from tacframe.hookspecs import hookimpl  # noqa: E402
from tacframe.interfaces import (  # noqa: E402
    Arm,
    ArmPose,
    Gripper,
    GripperState,
    PoseSample,
    PoseSource,
    TactileFrame,
    TactileSensor,
    World,
)
from tacframe.params import Param  # noqa: E402
from tacframe.registry import DriverContext, DriverSpec, EngineSpec  # noqa: E402

__all__ = [
    "PLUGIN_API_VERSION", "__version__", "hookimpl",
    "TacframeError", "ConfigError", "PluginError", "DriverError", "SensorTimeout", "DeviceFault",
    "GraspFailed", "ObjectRefused",
    "TactileFrame", "TactileSensor", "Gripper", "GripperState", "Arm", "ArmPose",
    "PoseSource", "PoseSample", "World", "Param", "DriverSpec", "DriverContext", "EngineSpec",
]
