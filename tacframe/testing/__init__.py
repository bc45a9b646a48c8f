"""tacframe's kit for plugin authors: conformance suites per driver kind and pytest fixtures.

Registered through the ``pytest11`` entry point, so it loads wherever tacframe is installed.
Subclass a contract (``from tacframe.testing import TactileSensorContract``) and implement
``make()``; see docs/plugins.md.
"""
from tacframe.testing.conformance import (ArmContract, GripperContract, Harness,
                                          PoseSourceContract, TactileSensorContract)

__all__ = ["Harness", "TactileSensorContract", "GripperContract", "ArmContract",
           "PoseSourceContract"]
