"""Spinning LiDAR model: 360 degree ray cast against the ground and boxes.

Returns points in the ``lidar`` frame (m) with intensity (0..1) and ring (beam index, 0 =
lowest), ordered by azimuth then ring; range noise is Gaussian, dropouts are random.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import invert_se3, transform_points, wrap_angle
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.raycast import cast_box_into, cast_ground, hit_normals
from crossmodal_ros.data.sensor_rig import SensorRig
from crossmodal_ros.sim.world import GroundRaster


class Lidar:
    """Ray pattern of ``rig`` (beams x azimuths)."""

    def __init__(self, rig: SensorRig):
        self.rig = rig
        self.elevation_rad = np.deg2rad(np.linspace(rig.lidar_min_elevation_deg, rig.lidar_max_elevation_deg, rig.lidar_beams))
        A = rig.lidar_azimuths
        self.azimuth_step_rad = 2.0 * np.pi / A
        self.azimuth_rad = -np.pi + (np.arange(A) + 0.5) * self.azimuth_step_rad
        ce, se = np.cos(self.elevation_rad)[:, None], np.sin(self.elevation_rad)[:, None]
        self.dirs_lidar = np.stack([ce * np.cos(self.azimuth_rad)[None, :], ce * np.sin(self.azimuth_rad)[None, :],
                                    np.broadcast_to(se, (rig.lidar_beams, A))], axis=-1)

    def scan(self, T_odom_from_lidar: np.ndarray, boxes: BoxSet, raster: GroundRaster, rng: np.random.Generator):
        """One sweep. Returns ``points_in_lidar`` (N, 3) float32, ``intensity`` (N,) float32,
        ``ring`` (N,) uint16."""
        rig = self.rig
        R = T_odom_from_lidar[:3, :3]
        origin = T_odom_from_lidar[:3, 3]
        dirs = (self.dirs_lidar @ R.T).astype(np.float32)
        hits = cast_ground(origin, dirs, rig.lidar_max_range_m)
        T_lidar_from_odom = invert_se3(T_odom_from_lidar)
        if boxes.count:
            corners = boxes.corners()  # (B, 8, 3)
            rel_c = boxes.centre_m - origin
            radius = np.linalg.norm(boxes.half_extent_m, axis=1)
            dist_c = np.linalg.norm(rel_c[:, :2], axis=1)
            cand = np.nonzero(dist_c - radius < rig.lidar_max_range_m)[0]
            A = rig.lidar_azimuths
            cand = cand[np.argsort(dist_c[cand] - radius[cand], kind="stable")]  # near to far
            for b in cand:
                cl = transform_points(T_lidar_from_odom, corners[b])
                # distance from the sensor to the footprint, in the box frame
                c, s = np.cos(boxes.yaw_rad[b]), np.sin(boxes.yaw_rad[b])
                ox = c * (origin[0] - boxes.centre_m[b, 0]) + s * (origin[1] - boxes.centre_m[b, 1])
                oy = -s * (origin[0] - boxes.centre_m[b, 0]) + c * (origin[1] - boxes.centre_m[b, 1])
                hl, hw = boxes.half_extent_m[b, 0], boxes.half_extent_m[b, 1]
                inside = abs(ox) <= hl and abs(oy) <= hw
                dmin = float(np.hypot(max(abs(ox) - hl, 0.0), max(abs(oy) - hw, 0.0)))
                horiz = np.linalg.norm(cl[:, :2], axis=1)
                dmax = float(horiz.max())
                zmin, zmax = float(cl[:, 2].min()), float(cl[:, 2].max())
                el_hi = np.arctan2(zmax, max(dmin, 1e-3)) if zmax > 0 else np.arctan2(zmax, dmax)
                el_lo = np.arctan2(zmin, max(dmin, 1e-3)) if zmin < 0 else np.arctan2(zmin, dmax)
                b0 = int(np.searchsorted(self.elevation_rad, el_lo - 1e-6))
                b1 = int(np.searchsorted(self.elevation_rad, el_hi + 1e-6))
                if b1 <= b0:
                    continue
                if inside or dmin < 0.05:
                    cols = slice(0, A)
                else:
                    az = np.arctan2(cl[:4, 1], cl[:4, 0])
                    a_c = float(np.arctan2(np.mean(cl[:4, 1]), np.mean(cl[:4, 0])))
                    rel = wrap_angle(az - a_c)
                    i0 = int(np.floor((a_c + rel.min() + np.pi) / self.azimuth_step_rad)) - 1
                    i1 = int(np.ceil((a_c + rel.max() + np.pi) / self.azimuth_step_rad)) + 1
                    if i1 - i0 >= A:
                        cols = slice(0, A)
                    elif i0 >= 0 and i1 <= A:
                        cols = slice(i0, i1)
                    else:
                        cols = np.arange(i0, i1) % A
                if isinstance(cols, slice) and dmin > float(hits.t[b0:b1, cols].max()):
                    continue  # hidden behind nearer geometry
                cast_box_into(hits, origin, dirs, boxes, int(b), slice(b0, b1), cols)
        t = hits.t
        valid = np.isfinite(t) & (t >= rig.lidar_min_range_m) & (t <= rig.lidar_max_range_m)
        valid &= rng.random(t.shape) >= rig.lidar_dropout_prob
        # intensity: material reflectivity times incidence cosine
        cos_inc = np.abs(dirs[..., 2]).astype(np.float64)  # ground normal is +z
        refl = np.full(t.shape, 0.1)
        bi = hits.box
        box_hit = (bi >= 0) & valid
        if boxes.count and np.any(box_hit):
            refl[box_hit] = boxes.reflectivity[bi[box_hit]]
            normals = hit_normals(hits, origin, dirs, boxes, box_hit)
            cos_inc[box_hit] = np.abs(np.sum(normals * dirs[box_hit], axis=-1))
        g = hits.ground & valid
        if np.any(g):
            pts = origin[None, :2] + dirs[g][:, :2] * t[g][:, None]
            r, c, inside = raster.cells(pts)
            refl[g] = np.where(inside, raster.colour[r, c].mean(axis=1) / 255.0 * 0.6, 0.1)
        noise = rng.normal(0.0, rig.lidar_range_noise_m, size=t.shape)
        intensity = np.clip(refl * (0.3 + 0.7 * cos_inc) + rng.normal(0.0, 0.02, size=t.shape), 0.0, 1.0)
        # order by azimuth, then ring
        valid_t = valid.T
        rng_m = (t + noise).T[valid_t]
        d = self.dirs_lidar.transpose(1, 0, 2)[valid_t]
        ring = np.broadcast_to(np.arange(rig.lidar_beams, dtype=np.uint16)[None, :], valid_t.shape)[valid_t]
        pts = (d * rng_m[:, None]).astype(np.float32)
        return pts, intensity.T[valid_t].astype(np.float32), ring.astype(np.uint16)
