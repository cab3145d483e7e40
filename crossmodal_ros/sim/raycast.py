"""Ray casting a grid of rays against the ground plane (z = 0) and a BoxSet, with per-box
culling to the sub-grid of rays that can hit the box. Shared by the LiDAR and the camera."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.sim.boxes import BoxSet, box_normals, intersect_box


@dataclass
class RayHits:
    """Nearest hit per ray of an (R, C) grid: ``t`` ray parameter (inf: none), ``box`` index
    into the BoxSet (-1: ground or none), ``normal`` (R, C, 3) odom, ``ground`` bool."""

    t: np.ndarray
    box: np.ndarray
    normal: np.ndarray
    ground: np.ndarray


def cast_ground(origin_m: np.ndarray, dirs: np.ndarray, max_t: float) -> RayHits:
    """Hits of rays (R, C, 3) in odom with the plane z = 0."""
    dz = dirs[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < -1e-9, -origin_m[2] / np.where(dz < -1e-9, dz, -1.0), np.inf)
    t = np.where(t <= max_t, t, np.inf)
    ground = np.isfinite(t)
    normal = np.zeros(dirs.shape)
    normal[..., 2] = 1.0
    return RayHits(t=t, box=np.full(t.shape, -1, np.int32), normal=normal, ground=ground)


def cast_box_into(hits: RayHits, origin_m: np.ndarray, dirs: np.ndarray, boxes: BoxSet, b: int,
                  rows, cols) -> None:
    """Intersect box ``b`` with the rays ``dirs[rows][:, cols]`` and keep nearer hits.

    ``rows`` is a slice, ``cols`` a slice or an index array.
    """
    sub = dirs[rows, cols] if isinstance(cols, slice) else dirs[rows][:, cols]
    t = intersect_box(origin_m, sub, boxes.centre_m[b], float(boxes.yaw_rad[b]), boxes.half_extent_m[b])
    cur_t = hits.t[rows, cols] if isinstance(cols, slice) else hits.t[rows][:, cols]
    nearer = t < cur_t
    if not np.any(nearer):
        return
    rr, cc = np.nonzero(nearer)
    r_idx = np.arange(hits.t.shape[0])[rows]
    c_idx = np.arange(hits.t.shape[1])[cols]
    R, C = r_idx[rr], c_idx[cc]
    tv = t[rr, cc]
    hits.t[R, C] = tv
    hits.box[R, C] = b
    hits.ground[R, C] = False
    pts = origin_m[None, :] + dirs[R, C].astype(np.float64) * tv[:, None]
    hits.normal[R, C] = box_normals(pts, boxes.centre_m[b], float(boxes.yaw_rad[b]), boxes.half_extent_m[b])
