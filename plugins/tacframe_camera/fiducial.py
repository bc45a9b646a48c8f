"""Body orientation from ArUco markers (OpenCV 5: ``cv2.aruco.ArucoDetector``, ``cv2.solvePnP``).

A *body* (the hand, the object) carries one or more square markers at known places. Its pose in
the camera frame comes from every detected corner of its markers:

- one marker: ``solvePnPGeneric(SOLVEPNP_IPPE_SQUARE)``, which returns both solutions of the
  planar ambiguity with their reprojection errors;
- several coplanar markers: ``SOLVEPNP_IPPE`` (the same two-solution view of the plane);
- markers on several planes: ``SOLVEPNP_SQPNP``, which has no such ambiguity.

A planar target's two solutions mirror its tilt about the line of sight and reproject almost
equally well when the view is near-frontal. The estimate is *ambiguous* when the best is not
clearly better (error ratio above ``ambiguity_ratio``) or, for a single marker, whenever it is
seen within ``near_frontal_deg`` of face-on: on generated views of a 30 mm marker at 0.3-0.6 m
with 3 grey levels of noise, the error ratio alone let 2-10 % of near-frontal views through
with the wrong solution (benchmarks/bench_camera.py). An ambiguous estimate takes the solution
nearer the body's previous reliable orientation (temporal consistency); with none, the sample is
reported unreliable. Boards, oblique views and markers on several planes avoid the ambiguity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from tacframe.geometry import angle_deg, rpy_world


@dataclass(frozen=True)
class MarkerPlacement:
    marker_id: int
    size_m: float
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)   # world-style RPY of the marker in the body

    def corners_body(self) -> np.ndarray:
        """(4, 3) corners TL, TR, BR, BL (ArUco's order): marker x right, y up, z out of its face."""
        h = 0.5 * self.size_m
        local = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], float)
        R = rpy_world(np.radians(self.rpy_deg))
        return local @ R.T + np.asarray(self.position_m, float)


@dataclass
class BodyEstimate:
    R_CB: np.ndarray          # body rotation in the camera frame
    t_CB_m: np.ndarray
    markers: int
    reprojection_px: float
    ambiguous: bool
    reliable: bool


def parse_markers(items: list, key: str) -> list[MarkerPlacement]:
    """From config: [{id, size_m, position_m?, rpy_deg?}, ...]. ValueError names the item."""
    out = []
    for k, m in enumerate(items):
        if not isinstance(m, dict) or "id" not in m or "size_m" not in m:
            raise ValueError(f"{key}[{k}]: needs id and size_m (and optionally position_m, rpy_deg)")
        unknown = set(m) - {"id", "size_m", "position_m", "rpy_deg"}
        if unknown:
            raise ValueError(f"{key}[{k}]: unknown keys {sorted(unknown)}")
        out.append(MarkerPlacement(int(m["id"]), float(m["size_m"]),
                                   tuple(float(v) for v in m.get("position_m", (0, 0, 0))),
                                   tuple(float(v) for v in m.get("rpy_deg", (0, 0, 0)))))
    ids = [m.marker_id for m in out]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{key}: a marker id appears twice")
    return out


def make_detector(dictionary: str) -> cv2.aruco.ArucoDetector:
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(d, params)


class BodyTracker:
    """Estimates one body's pose from the markers it carries, with temporal consistency."""

    def __init__(self, markers: list[MarkerPlacement], ambiguity_ratio: float = 0.6,
                 near_frontal_deg: float = 25.0):
        self.markers = {m.marker_id: m.corners_body() for m in markers}
        self.ambiguity_ratio = ambiguity_ratio
        self.near_frontal_deg = near_frontal_deg
        self.previous: np.ndarray | None = None
        all_pts = np.concatenate(list(self.markers.values()))
        self.coplanar = _coplanar(all_pts)

    def estimate(self, corners: tuple, ids: np.ndarray | None, K: np.ndarray,
                 dist: np.ndarray) -> BodyEstimate | None:
        if ids is None:
            return None
        obj, img = [], []
        for c, i in zip(corners, ids.ravel()):
            if int(i) in self.markers:
                obj.append(self.markers[int(i)])
                img.append(c.reshape(4, 2))
        if not obj:
            return None
        obj_pts = np.concatenate(obj).astype(np.float64)
        img_pts = np.concatenate(img).astype(np.float64)
        if len(obj) == 1:
            flag = cv2.SOLVEPNP_IPPE_SQUARE
        elif self.coplanar:
            flag = cv2.SOLVEPNP_IPPE
        else:
            flag = cv2.SOLVEPNP_SQPNP
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj_pts, img_pts, K, dist, flags=flag)
        if n == 0:
            return None
        errs = np.asarray(errs, float).ravel() if errs is not None else np.zeros(n)
        sols = [(float(errs[k]), cv2.Rodrigues(rvecs[k])[0], np.asarray(tvecs[k]).ravel())
                for k in range(n)]
        sols.sort(key=lambda s: s[0])
        ambiguous = len(sols) > 1 and (sols[0][0] > self.ambiguity_ratio * sols[1][0] or (
            len(obj) == 1 and _view_angle_deg(sols[0][1], sols[0][2]) < self.near_frontal_deg))
        chosen = sols[0]
        reliable = True
        if ambiguous:
            if self.previous is None:
                reliable = False
            else:
                chosen = min(sols[:2], key=lambda s: angle_deg(s[1], self.previous))
        if reliable:
            self.previous = chosen[1]
        return BodyEstimate(chosen[1], chosen[2], len(obj), chosen[0], ambiguous, reliable)


def _view_angle_deg(R_CB: np.ndarray, t_CB: np.ndarray) -> float:
    """Angle between the marker's face normal (its z, toward the camera) and the line of sight."""
    cos = float(-R_CB[:, 2] @ t_CB) / max(float(np.linalg.norm(t_CB)), 1e-12)
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def _coplanar(pts: np.ndarray, tol_m: float = 1e-6) -> bool:
    centred = pts - pts.mean(axis=0)
    return bool(np.linalg.svd(centred, compute_uv=False)[-1] < tol_m * math.sqrt(len(pts)))
