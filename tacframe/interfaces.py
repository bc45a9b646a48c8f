"""Driver interfaces: small capability protocols, one verb group each.

Units and frames (the contract every driver keeps):

- Tactile data is in the **sensor frame C**, in **mm** and **N**, with **+z the surface normal
  pointing out of the gel toward the object**. Row ``i`` of every per-marker array is the same
  marker in every frame of one sensor (a fixed order).
- Arm poses are the gripper (hand frame H) in the **world frame G**: position in **m**, rotation as
  a 3x3 matrix ``R_GH`` (columns are H's axes in G).
- Rotation commands are world-frame roll-pitch-yaw in **rad**, composed as
  ``R(Z_G, θ1) R(Y_G, θ2) R(X_G, θ3)`` (METHOD.md, air scenario) and applied on the left.
- Times are **s**. ``timestamp_s`` never goes backwards within one driver instance.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class TactileFrame:
    """One frame from one tactile sensor, in the sensor frame (mm, N)."""

    sensor_id: str
    frame_index: int
    timestamp_s: float
    positions_mm: np.ndarray            # (N, 3) marker positions
    displacements_mm: np.ndarray        # (N, 3) displacement from the unloaded reference
    valid: np.ndarray                   # (N,) bool: False for lost, inferred or out-of-range markers
    forces_n: np.ndarray | None = None  # (N, 3) distributed force per marker, when measured
    normals: np.ndarray | None = None   # (N, 3) unit surface normals, when measured
    extras: dict = field(default_factory=dict)  # driver-specific diagnostics (counts, flags)
    # (N,) bool, for sensors with no indentation channel (z = 0, e.g. a camera on a 2D marker
    # gel): the markers in contact, by the driver's own test. None: contact is indentation.
    contact: np.ndarray | None = None

    @property
    def marker_count(self) -> int:
        return int(self.positions_mm.shape[0])


@dataclass(frozen=True)
class GripperState:
    """What the gripper reports: opening in mm, measured grip force in N, and any fault."""

    opening_mm: float
    force_n: float
    timestamp_s: float
    fault: str | None = None   # None when healthy; otherwise a readable reason


@dataclass(frozen=True)
class ArmPose:
    """The gripper's pose in the world: position in m, rotation R_GH."""

    position_m: np.ndarray     # (3,)
    rotation: np.ndarray       # (3, 3) R_GH
    timestamp_s: float
    fault: str | None = None


@dataclass(frozen=True)
class PoseSample:
    """The object's orientation relative to the gripper (R_HO), for stopping and scoring only.

    ``slip_mm`` is the accumulated macroscopic slip between object and fingers, when the source
    can measure it (ground truth in simulation, an external tracker on a rig); ``None`` otherwise.
    ``position_m``, the object's position in the world, scores an insertion.
    """

    rotation: np.ndarray       # (3, 3) R_HO
    timestamp_s: float
    slip_mm: float | None = None
    reliable: bool = True
    position_m: np.ndarray | None = None   # (3,) the object in the world, when measured (insert)


@runtime_checkable
class TactileSensor(Protocol):
    """A tactile sensor: reads frames and can be zeroed."""

    def open(self) -> None: ...
    def close(self) -> None: ...

    def read(self) -> TactileFrame | None:
        """The newest complete frame, or None if none has arrived yet. Never blocks for long."""

    def zero(self) -> None:
        """Make the current deformation the unloaded reference (calibrate). Nothing may touch it."""


@runtime_checkable
class Gripper(Protocol):
    """A force-controlled two-fingered gripper."""

    def open(self) -> None: ...

    def close(self) -> None:
        """Release the driver. The grip is **kept**: closing a driver never opens the fingers."""

    def set_force(self, force_n: float) -> None:
        """Command a grip force in N (already clamped by the host to the safe range)."""

    def state(self) -> GripperState: ...

    def release(self) -> None:
        """Open the fingers. The only call that may let go of the object."""


@runtime_checkable
class Arm(Protocol):
    """Moves the gripper in the world frame and reports its pose."""

    def open(self) -> None: ...
    def close(self) -> None: ...
    def pose(self) -> ArmPose: ...

    def translate(self, delta_m: np.ndarray, speed_m_s: float) -> None:
        """Move the gripper by a world-frame vector (m) at a speed (m/s). Does not block."""

    def rotate(self, rpy_rad: np.ndarray) -> None:
        """Rotate the gripper by world-frame roll-pitch-yaw (rad) about its own origin."""

    def stop(self) -> None:
        """Stop moving, decelerating. The pose is held."""


@runtime_checkable
class PoseSource(Protocol):
    """The object's orientation relative to the gripper. Never used by the control law."""

    def open(self) -> None: ...
    def close(self) -> None: ...
    def read(self) -> PoseSample | None: ...


@runtime_checkable
class World(Protocol):
    """A shared resource several drivers of one config use (a simulation, a CAN bus)."""

    def open(self) -> None: ...
    def close(self) -> None: ...


@runtime_checkable
class SteppedWorld(World, Protocol):
    """A world that owns simulated time: the host runs it in lock-step, as fast as it can."""

    time_s: float

    def advance(self, dt_s: float) -> None:
        """Advance simulated time by dt_s, stepping physics and every device's emulation."""


@runtime_checkable
class ExplainsGrasp(Protocol):
    """A world that knows the physics of its grasp (a simulation): why a grasp that failed could
    not hold, for the abort's reason."""

    def explain_grasp(self, force_n: float) -> str | None:
        """The physical reason the pads cannot hold the object at ``force_n`` (N), or None."""


@runtime_checkable
class ExplainsDrop(Protocol):
    """A world that knows whether its pads still hold the object (a simulation): so that a
    phase the tactile sensors call dropped is not reported as a drop while the object is in the
    hand."""

    def explain_drop(self, floor_n: float) -> str | None:
        """Where each pad still carries at least ``floor_n`` (N) of the object, that, with the
        loads; else None (it has left them)."""


@runtime_checkable
class PlansGrasp(Protocol):
    """A world that planned its grasp from the object's geometry (a simulation with a URDF or
    mesh object): where that grasp meets the environment the object rests on."""

    def table_offset_m(self) -> np.ndarray | None:
        """The planned offset from the grasp centre to the object's lowest point, world frame,
        m: where a table beneath pushes back. None where no grasp was planned."""


@runtime_checkable
class ReportsGrasp(Protocol):
    """A world that can say which grasp it planned (a simulation with a URDF or mesh object),
    for the run's record."""

    def grasp_report(self) -> dict | None:
        """The planned section, in mm and degrees, or None where no grasp was planned."""


KINDS = ("world", "tactile", "gripper", "arm", "pose")

PROTOCOL_BY_KIND = {
    "world": World,
    "tactile": TactileSensor,
    "gripper": Gripper,
    "arm": Arm,
    "pose": PoseSource,
}
