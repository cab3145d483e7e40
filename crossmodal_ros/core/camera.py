"""Pinhole camera model: projection of ego-frame points to pixels and ground back-projection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.geometry import R_OPTICAL_FROM_BODY, invert_se3, se3_from_xyz_rpy


def camera_extrinsics(xyz_m, rpy_rad) -> np.ndarray:
    """``T_ego_from_camera_optical`` from the camera *body* pose in the ego frame.

    The body frame is REP 103 (x forward, y left, z up), mounted at ``xyz_m`` with
    ``rpy_rad``; the optical frame is z forward, x right, y down.
    """
    T_ego_from_body = se3_from_xyz_rpy(xyz_m, rpy_rad)
    T_body_from_optical = np.eye(4)
    T_body_from_optical[:3, :3] = R_OPTICAL_FROM_BODY.T
    return T_ego_from_body @ T_body_from_optical


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics ``K`` (3x3, px) of a ``width`` x ``height`` image and ``T_ego_from_camera``
    (4x4, camera optical frame to ego frame)."""

    K: np.ndarray
    width: int
    height: int
    T_ego_from_camera: np.ndarray

    @property
    def T_camera_from_ego(self) -> np.ndarray:
        return invert_se3(self.T_ego_from_camera)

    def scaled(self, width: int, height: int) -> "PinholeCamera":
        """The same camera for an image resized to ``width`` x ``height``."""
        sx, sy = width / self.width, height / self.height
        K = self.K.copy().astype(np.float64)
        K[0, :] *= sx
        K[1, :] *= sy
        return PinholeCamera(K=K, width=width, height=height, T_ego_from_camera=self.T_ego_from_camera)

    def project(self, points_in_ego: np.ndarray, min_depth_m: float = 0.1):
        """Project (N, 3) ego-frame points. Returns ``uv_px`` (N, 2), ``depth_m`` (N,) and
        ``in_front`` (N,) bool (depth > ``min_depth_m``); ``uv`` is meaningless where not in front."""
        T = self.T_camera_from_ego
        pts = np.asarray(points_in_ego, dtype=np.float64)
        pc = pts @ T[:3, :3].T + T[:3, 3]
        depth = pc[:, 2]
        in_front = depth > min_depth_m
        safe = np.where(in_front, depth, 1.0)
        uvw = pc @ self.K.T
        uv = uvw[:, :2] / safe[:, None]
        return uv, depth, in_front

    def in_image(self, uv_px: np.ndarray) -> np.ndarray:
        """True where a pixel lies inside the image."""
        return (uv_px[:, 0] >= 0) & (uv_px[:, 0] < self.width) & (uv_px[:, 1] >= 0) & (uv_px[:, 1] < self.height)

    def backproject_to_ground(self, uv_px: np.ndarray, ground_z_m: float = 0.0):
        """Intersect pixel rays with the plane z = ``ground_z_m`` in the ego frame.

        Returns ``points_in_ego`` (N, 3) and ``valid`` (N,) — False where the ray points at or
        above the horizon (no intersection in front of the camera).
        """
        uv = np.asarray(uv_px, dtype=np.float64).reshape(-1, 2)
        rays_cam = np.linalg.solve(self.K, np.concatenate([uv, np.ones((len(uv), 1))], axis=1).T).T
        R, t = self.T_ego_from_camera[:3, :3], self.T_ego_from_camera[:3, 3]
        rays_ego = rays_cam @ R.T
        dz = rays_ego[:, 2]
        valid = dz < -1e-9
        s = np.where(valid, (ground_z_m - t[2]) / np.where(valid, dz, -1.0), 0.0)
        valid &= s > 0
        points = t + rays_ego * s[:, None]
        return points, valid
