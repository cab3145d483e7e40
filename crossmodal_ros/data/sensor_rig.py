"""Default sensor rig of the synthetic world (mirrored into the node's config defaults).

Frames (REP 103): ``base_link`` origin on the ground under the ego rear axle, z = 0 ground.
``lidar`` is mounted at ``lidar_xyz_m`` / ``lidar_rpy_rad`` in ``base_link``. The camera *body*
frame (x forward, y left, z up) is mounted at ``camera_xyz_m`` / ``camera_rpy_rad``; images are in
``camera_front_optical`` (z forward, x right, y down), see ``core.camera.camera_extrinsics``.
Intrinsics are KITTI's scaled to half resolution (621 x 188 px).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.geometry import se3_from_xyz_rpy

LIDAR_FRAME = "lidar"
CAMERA_FRAME = "camera_front_optical"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"


@dataclass(frozen=True)
class SensorRig:
    """Extrinsics (m, rad, in ``base_link``), intrinsics (px) and LiDAR pattern."""

    lidar_xyz_m: tuple[float, float, float] = (1.0, 0.0, 1.8)
    lidar_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    camera_xyz_m: tuple[float, float, float] = (1.6, 0.0, 1.5)
    camera_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    image_width_px: int = 621
    image_height_px: int = 188
    fx_px: float = 360.8
    fy_px: float = 360.8
    cx_px: float = 304.8
    cy_px: float = 86.5
    lidar_beams: int = 32
    lidar_azimuths: int = 1024
    lidar_min_elevation_deg: float = -25.0
    lidar_max_elevation_deg: float = 15.0
    lidar_max_range_m: float = 100.0
    lidar_min_range_m: float = 0.5
    lidar_range_noise_m: float = 0.02
    lidar_dropout_prob: float = 0.03

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix (px)."""
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    @property
    def T_ego_from_lidar(self) -> np.ndarray:
        """4x4 transform of the LiDAR frame in ``base_link``."""
        return se3_from_xyz_rpy(self.lidar_xyz_m, self.lidar_rpy_rad)

    @property
    def T_ego_from_camera(self) -> np.ndarray:
        """4x4 transform of ``camera_front_optical`` in ``base_link``."""
        return camera_extrinsics(self.camera_xyz_m, self.camera_rpy_rad)

    def camera(self) -> PinholeCamera:
        """The front camera as the node models it."""
        return PinholeCamera(K=self.K, width=self.image_width_px, height=self.image_height_px,
                             T_ego_from_camera=self.T_ego_from_camera)

    def with_beams(self, beams: int) -> "SensorRig":
        """The same rig with a different LiDAR beam count (azimuths scale for 64 beams)."""
        from dataclasses import replace
        return replace(self, lidar_beams=int(beams), lidar_azimuths=self.lidar_azimuths if beams <= 32 else 2048)

    def to_dict(self) -> dict:
        """Plain dict for ``extrinsics.yaml``."""
        return {
            "base_frame": BASE_FRAME,
            "lidar": {
                "frame_id": LIDAR_FRAME,
                "xyz_m": list(self.lidar_xyz_m), "rpy_rad": list(self.lidar_rpy_rad),
                "T_ego_from_lidar": self.T_ego_from_lidar.tolist(),
                "beams": self.lidar_beams, "azimuths": self.lidar_azimuths,
                "elevation_deg": [self.lidar_min_elevation_deg, self.lidar_max_elevation_deg],
                "max_range_m": self.lidar_max_range_m,
            },
            "camera_front": {
                "frame_id": CAMERA_FRAME,
                "body_xyz_m": list(self.camera_xyz_m), "body_rpy_rad": list(self.camera_rpy_rad),
                "T_ego_from_camera_optical": self.T_ego_from_camera.tolist(),
                "width": self.image_width_px, "height": self.image_height_px,
                "K": self.K.tolist(),
            },
        }
