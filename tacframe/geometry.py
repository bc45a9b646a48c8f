"""Rotations used by the method and the drivers. Angles in rad unless a name says deg."""
from __future__ import annotations

import math

import numpy as np


def norm(v: np.ndarray) -> float:
    """|v| for a short vector; several times faster than np.linalg.norm on the hot path."""
    return math.sqrt(float(np.dot(v, v)))


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_world(theta: np.ndarray) -> np.ndarray:
    """R(θ1, θ2, θ3) = R(Z_G, θ1) R(Y_G, θ2) R(X_G, θ3): the air scenario's coordinating rotation
    (METHOD.md, "Actions, air scenario"; paper Eq. (A3)). ``theta = [θ1, θ2, θ3]`` in rad."""
    return rot_z(theta[0]) @ rot_y(theta[1]) @ rot_x(theta[2])


def rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rpy_world`: [θ1, θ2, θ3] with θ2 in [-π/2, π/2]."""
    (r00, r01, _), (r10, r11, _), (r20, r21, r22) = R.tolist()
    sy = min(1.0, max(-1.0, -r20))
    t2 = math.asin(sy)
    if abs(sy) < 1.0 - 1e-12:
        t1 = math.atan2(r10, r00)
        t3 = math.atan2(r21, r22)
    else:  # gimbal lock: put everything in θ1
        t1 = math.atan2(-r01, r11)
        t3 = 0.0
    return np.array([t1, t2, t3])


def rotvec_from_matrix(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (rad) of a rotation matrix."""
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])   # 2 sin(a) axis
    sin2 = math.sqrt(float(np.dot(w, w)))
    angle = math.atan2(0.5 * sin2, (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0)  # exact near 0
    if angle < 1e-15:
        return np.zeros(3)
    if math.pi - angle < 1e-6:  # near π the antisymmetric part vanishes: axis = eigenvector of 1
        vals, vecs = np.linalg.eigh((R + R.T) / 2.0)
        axis = vecs[:, int(np.argmax(vals))]
        if np.dot(axis, w) < 0:
            axis = -axis
        return axis * angle
    return w * (angle / sin2)


def angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle of the rotation from orientation Ra to Rb (degrees), exact near 0."""
    return math.degrees(norm(rotvec_from_matrix(Ra.T @ Rb)))


_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def matrix_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: I + sin(a) K + (1 - cos(a)) K², K = [v / a]_x, a = |v| (rad)."""
    v = np.asarray(v, dtype=float)
    angle = norm(v)
    if angle < 1e-12:
        return np.eye(3)
    kx, ky, kz = (v / angle).tolist()
    K = np.array([[0.0, -kz, ky], [kz, 0.0, -kx], [-ky, kx, 0.0]])
    return _EYE3 + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def quaternion_xyzw(R: np.ndarray) -> list[float]:
    """A rotation matrix as a unit quaternion [x, y, z, w] (PyBullet's and Foxglove's order),
    from the trace, or from the largest diagonal element near a half turn."""
    m = R
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    if w > 1e-6:
        return [(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
                (m[1, 0] - m[0, 1]) / (4 * w), w]
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(max(0.0, 1.0 + m[i, i] - m[j, j] - m[k, k])) * 2.0
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = s / 4.0
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return q
