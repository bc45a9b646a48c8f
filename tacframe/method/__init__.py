"""The reorientation method of Huang, Li and Jiang, as restated in shared/METHOD.md.

Pure and hardware-free: it sees tactile frames, gripper and arm state, and returns commands.
The object's pose never enters it.
"""
from tacframe.method.controller import Command, Controller, Observation
from tacframe.method.features import Features, hand_features, sensor_features
from tacframe.method.outcome import OutcomeTracker

__all__ = ["Command", "Controller", "Observation", "Features", "hand_features",
           "sensor_features", "OutcomeTracker"]
