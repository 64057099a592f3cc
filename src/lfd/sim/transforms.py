"""Small rigid-transform helpers (numpy only). Quaternions are MuJoCo's (w, x, y, z)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about x by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about y by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Fixed-axis roll-pitch-yaw (ROS/MoveIt convention): ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_rpy(rot: npt.ArrayLike) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix`; returns (roll, pitch, yaw) [rad]."""
    r = np.asarray(rot, dtype=float)
    pitch = np.arcsin(np.clip(-r[2, 0], -1.0, 1.0))
    roll = np.arctan2(r[2, 1], r[2, 2])
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def quat_to_matrix(quat: npt.ArrayLike) -> np.ndarray:
    """(w, x, y, z) unit quaternion to a (3, 3) rotation matrix."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(rot: npt.ArrayLike) -> np.ndarray:
    """(3, 3) rotation matrix to a (w, x, y, z) quaternion with w >= 0."""
    r = np.asarray(rot, dtype=float)
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.empty(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def yaw_to_quat(yaw: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` [rad] about the world z axis."""
    return np.array([np.cos(yaw / 2.0), 0.0, 0.0, np.sin(yaw / 2.0)])


def quat_to_yaw(quat: npt.ArrayLike) -> float:
    """Heading [rad] of a body: the angle of its x axis projected on the world xy plane."""
    r = quat_to_matrix(quat)
    return float(np.arctan2(r[1, 0], r[0, 0]))


def rotation_angle(rot_a: npt.ArrayLike, rot_b: npt.ArrayLike) -> float:
    """Geodesic angle [rad] between two rotation matrices."""
    r = np.asarray(rot_a, dtype=float).T @ np.asarray(rot_b, dtype=float)
    return float(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)))


def make_transform(rot: npt.ArrayLike, pos: npt.ArrayLike) -> np.ndarray:
    """Homogeneous (4, 4) transform from a rotation (3, 3) and a translation (3,)."""
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = pos
    return t


def invert_transform(t: npt.ArrayLike) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform."""
    t = np.asarray(t, dtype=float)
    inv = np.eye(4)
    inv[:3, :3] = t[:3, :3].T
    inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return inv


def transform_points(t: npt.ArrayLike, points: npt.ArrayLike) -> np.ndarray:
    """Apply a (4, 4) transform to points (N, 3); returns (N, 3)."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(points, dtype=float)
    return p @ t[:3, :3].T + t[:3, 3]


__all__ = [
    "invert_transform",
    "make_transform",
    "matrix_to_quat",
    "matrix_to_rpy",
    "quat_to_matrix",
    "quat_to_yaw",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_angle",
    "rpy_to_matrix",
    "transform_points",
    "yaw_to_quat",
]
