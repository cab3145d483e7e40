"""Rigid transforms in 2D and 3D (REP 103 frames). Matrices are named ``T_<to>_from_<from>``."""

from __future__ import annotations

import numpy as np


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rad, about +z) of a quaternion; the quaternion is normalised first.

    Returns NaN for a zero-length or non-finite quaternion.
    """
    norm = float(np.sqrt(x * x + y * y + z * z + w * w))
    if not np.isfinite(norm) or norm < 1e-9:
        return float("nan")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def quaternion_from_yaw(yaw_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw_rad`` about +z."""
    return 0.0, 0.0, float(np.sin(yaw_rad / 2.0)), float(np.cos(yaw_rad / 2.0))


def rotation_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """3x3 rotation R = Rz(yaw) @ Ry(pitch) @ Rx(roll) (fixed-axis roll, pitch, yaw)."""
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def se3_from_xyz_rpy(xyz_m, rpy_rad) -> np.ndarray:
    """4x4 homogeneous transform from a translation (m) and roll/pitch/yaw (rad)."""
    T = np.eye(4)
    T[:3, :3] = rotation_from_rpy(*rpy_rad)
    T[:3, 3] = np.asarray(xyz_m, dtype=np.float64)
    return T


def invert_se3(T: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transform."""
    R, t = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to (N, 3) points; keeps the input dtype."""
    pts = np.asarray(points)
    return (pts @ T[:3, :3].T.astype(pts.dtype)) + T[:3, 3].astype(pts.dtype)


def se2_matrix(x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
    """3x3 homogeneous 2D pose matrix (the pose of a frame in its parent)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, x_m], [s, c, y_m], [0.0, 0.0, 1.0]])


def invert_se2(T: np.ndarray) -> np.ndarray:
    """Inverse of a 3x3 2D rigid transform."""
    R, t = T[:2, :2], T[:2, 2]
    out = np.eye(3)
    out[:2, :2] = R.T
    out[:2, 2] = -R.T @ t
    return out


def transform_points_2d(T: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """Apply a 3x3 2D transform to (..., 2) points."""
    pts = np.asarray(points_xy, dtype=np.float64)
    return pts @ T[:2, :2].T + T[:2, 2]


def wrap_angle(angle_rad):
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


#: Rotation from a camera body frame (x forward, y left, z up) to its optical frame
#: (z forward, x right, y down): p_optical = R_OPTICAL_FROM_BODY @ p_body.
R_OPTICAL_FROM_BODY = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
