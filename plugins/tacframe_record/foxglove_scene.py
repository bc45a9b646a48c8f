"""Foxglove's well-known messages for a recording (the ``viz`` extra, the foxglove-sdk package),
so that a recording opens in Foxglove's 3D panel with no set-up.

Per cycle, beside tacframe's own JSON channels (which replay needs, unchanged):

- ``/tf`` (foxglove.FrameTransforms): ``world`` → ``hand`` (the arm's pose), ``hand`` → each
  tactile sensor's frame (its calibration R_HC, at half the gripper's opening from the grasp
  centre against the sensor's +z, which points toward the object) and ``hand`` → ``object``
  (the pose source's R_HO, at the grasp centre);
- ``/markers/<role>`` (foxglove.PointCloud, in the sensor's frame): every marker at its position,
  coloured from blue (still) to red by its tangential displacement, full red at
  ``FULL_SCALE_MM``;
- ``/s1/<role>`` (foxglove.SceneUpdate): an arrow for the sensor's S1 at its patch centroid,
  ``ARROW_PER_MM`` long per mm of |S1|;
- ``/log`` (foxglove.Log): the host's events.

Units are Foxglove's: metres, seconds. Messages are protobuf, encoded by the SDK.
"""
from __future__ import annotations

import math

import numpy as np

from tacframe.geometry import quaternion_xyzw

FULL_SCALE_MM = 0.3          # a marker displaced this far in its face is drawn full red
ARROW_PER_MM = 0.05          # an S1 of 1 mm draws a 50 mm arrow (the patch is 24 mm across)


def available() -> bool:
    try:
        import foxglove.messages  # noqa: F401
    except ImportError:
        return False
    return True


def _quat(R: np.ndarray):
    from foxglove.messages import Quaternion
    x, y, z, w = quaternion_xyzw(np.asarray(R, dtype=float))
    return Quaternion(x=x, y=y, z=z, w=w)


def _stamp(t_s: float):
    from foxglove.messages import Timestamp
    sec = int(math.floor(t_s))
    return Timestamp(sec, int(round((t_s - sec) * 1e9)) % 1_000_000_000)


def roles_of(info: dict) -> list[tuple[str, np.ndarray]]:
    """The tactile roles of an episode's config (``info`` as the host starts it), in the host's
    order, each with its R_HC (identity where the config gives none)."""
    tactile = (info.get("config") or {}).get("tactile") or {}
    return [(f"tactile.{role}", np.asarray(spec.get("R_HC") or np.eye(3), dtype=float))
            for role, spec in tactile.items()]


class Scene:
    """Builds one cycle's messages. ``roles``: the tactile roles in the host's order, with their
    R_HC (identity where the config gives none)."""

    def __init__(self, roles: list[tuple[str, np.ndarray]]):
        self.roles = roles

    @staticmethod
    def schemas() -> dict[str, object]:
        """topic family -> the SDK's message class."""
        from foxglove import messages as M
        return {"/tf": M.FrameTransforms, "/markers": M.PointCloud, "/s1": M.SceneUpdate,
                "/log": M.Log}

    def cycle(self, record) -> list[tuple[str, object]]:
        from foxglove import messages as M
        t = _stamp(record.t_s)
        a, g = record.arm, record.grip
        vec = lambda v: M.Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))
        transforms = [M.FrameTransform(timestamp=t, parent_frame_id="world", child_frame_id="hand",
                                       translation=vec(a.position_m), rotation=_quat(a.rotation))]
        half_m = max(float(g.opening_mm), 0.0) / 2000.0
        for role, R_HC in self.roles:
            transforms.append(M.FrameTransform(
                timestamp=t, parent_frame_id="hand", child_frame_id=role,
                translation=vec(-R_HC[:, 2] * half_m), rotation=_quat(R_HC)))
        if record.pose is not None:
            transforms.append(M.FrameTransform(timestamp=t, parent_frame_id="hand",
                                               child_frame_id="object", translation=vec((0, 0, 0)),
                                               rotation=_quat(record.pose.rotation)))
        out = [("/tf", M.FrameTransforms(transforms=transforms))]
        features = record.command.features.per_sensor if record.command is not None else None
        for k, ((role, _), frame) in enumerate(zip(self.roles, record.frames)):
            if frame is None:
                continue
            out.append((f"/markers/{role}", _cloud(M, t, role, frame)))
            if features is not None and k < len(features):
                out.append((f"/s1/{role}", _arrow(M, t, role, features[k])))
        return out

    @staticmethod
    def log(event: dict):
        from foxglove import messages as M
        level = M.LogLevel.Warning if event["kind"] in ("fault", "watchdog", "refused") else \
            M.LogLevel.Info
        return M.Log(timestamp=_stamp(event["t_s"]), level=level, name="tacframe",
                     message=f"{event['kind']}: {event['detail']}")


_FIELDS: list = []


def _fields(M) -> list:
    """x, y, z (float32, m) and red, green, blue, alpha (uint8): 16 bytes a point."""
    if not _FIELDS:
        F = M.PackedElementFieldNumericType
        _FIELDS.extend(M.PackedElementField(name=name, offset=off, type=kind)
                       for name, off, kind in (("x", 0, F.Float32), ("y", 4, F.Float32),
                                               ("z", 8, F.Float32), ("red", 12, F.Uint8),
                                               ("green", 13, F.Uint8), ("blue", 14, F.Uint8),
                                               ("alpha", 15, F.Uint8)))
    return _FIELDS


def _palette() -> np.ndarray:
    """(2, 256) RGBA packed as float32 words: [valid][level], blue (still) to red (level 255);
    an invalid marker faint."""
    level = np.arange(256)
    rgba = np.empty((2, 256, 4), dtype=np.uint8)
    rgba[:, :, 0] = level
    rgba[:, :, 1] = 40
    rgba[:, :, 2] = 255 - level
    rgba[0, :, 3], rgba[1, :, 3] = 60, 255
    return rgba.view(np.float32)[:, :, 0]


_PALETTE = _palette()


def _cloud(M, t, role: str, frame):
    """The markers, coloured by their displacement in the face (blue still, red at full scale);
    an invalid marker is drawn faint."""
    n = frame.positions_mm.shape[0]
    buf = np.empty((n, 4), dtype=np.float32)
    xyz = buf[:, :3]
    np.multiply(frame.positions_mm, 1e-3, out=xyz, casting="unsafe")
    bad = ~np.isfinite(xyz)
    if bad.any():                        # an invalid reading is drawn at the origin
        xyz[bad] = 0.0
    d = frame.displacements_mm
    level = np.hypot(d[:, 0], d[:, 1]) * (255.0 / FULL_SCALE_MM)    # >= 0, or NaN
    np.minimum(level, 255.0, out=level)
    level[np.isnan(level)] = 0.0
    buf[:, 3] = _PALETTE[frame.valid.astype(np.intp), level.astype(np.intp)]
    return M.PointCloud(timestamp=t, frame_id=role, point_stride=16, fields=_fields(M),
                        data=buf.tobytes())


def _arrow(M, t, role: str, feats):
    """S1's tangential part at the patch centroid, in the sensor's face."""
    s1 = np.asarray(feats.s1_mm, dtype=float)
    length = float(np.hypot(s1[0], s1[1])) * ARROW_PER_MM
    yaw = math.atan2(s1[1], s1[0])
    c = np.asarray(feats.centroid_mm, dtype=float) / 1000.0
    pose = M.Pose(position=M.Vector3(x=float(c[0]), y=float(c[1]), z=0.001),
                  orientation=M.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2),
                                           w=math.cos(yaw / 2)))
    arrow = M.ArrowPrimitive(pose=pose, shaft_length=length * 0.75, shaft_diameter=0.0008,
                             head_length=length * 0.25, head_diameter=0.002,
                             color=M.Color(r=1.0, g=0.8, b=0.1, a=1.0))
    return M.SceneUpdate(entities=[M.SceneEntity(timestamp=t, frame_id=role, id="s1",
                                                 frame_locked=True, arrows=[arrow])])
