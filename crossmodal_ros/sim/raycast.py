"""Ray casting a grid of rays against the ground plane (z = 0) and a BoxSet, with per-box
culling to the sub-grid of rays that can hit the box. Shared by the LiDAR and the camera."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.sim.boxes import BoxSet, intersect_box


@dataclass
class RayHits:
    """Nearest hit per ray of an (R, C) grid: ``t`` ray parameter (inf: none), ``box`` index
    into the BoxSet (-1: ground or none), ``ground`` bool."""

    t: np.ndarray
    box: np.ndarray
    ground: np.ndarray


def cast_ground(origin_m: np.ndarray, dirs: np.ndarray, max_t: float) -> RayHits:
    """Hits of rays (R, C, 3) in odom with the plane z = 0."""
    dz = dirs[..., 2]
    down = dz < -1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(down, float(-origin_m[2]) / np.where(down, dz, -1.0), np.inf)
    t = np.where(t <= max_t, t, np.inf)
    return RayHits(t=t, box=np.full(t.shape, -1, np.int32), ground=np.isfinite(t))


def cast_box_into(hits: RayHits, origin_m: np.ndarray, dirs: np.ndarray, boxes: BoxSet, b: int,
                  rows, cols) -> None:
    """Intersect box ``b`` with the rays ``dirs[rows][:, cols]`` and keep nearer hits.

    ``rows`` is a slice, ``cols`` a slice or an index array.
    """
    if isinstance(cols, slice):
        sub = dirs[rows, cols]
        t = intersect_box(origin_m, sub, boxes.centre_m[b], float(boxes.yaw_rad[b]), boxes.half_extent_m[b])
        view_t = hits.t[rows, cols]
        nearer = t < view_t
        view_t[nearer] = t[nearer]
        hits.box[rows, cols][nearer] = b
        hits.ground[rows, cols][nearer] = False
        return
    sub = dirs[rows][:, cols]
    t = intersect_box(origin_m, sub, boxes.centre_m[b], float(boxes.yaw_rad[b]), boxes.half_extent_m[b])
    nearer = t < hits.t[rows][:, cols]
    if not np.any(nearer):
        return
    rr, cc = np.nonzero(nearer)
    R = np.arange(hits.t.shape[0])[rows][rr]
    C = np.asarray(cols)[cc]
    hits.t[R, C] = t[rr, cc]
    hits.box[R, C] = b
    hits.ground[R, C] = False


def hit_normals(hits: RayHits, origin_m: np.ndarray, dirs: np.ndarray, boxes: BoxSet, mask: np.ndarray) -> np.ndarray:
    """Outward normals (M, 3) in odom of the box hits selected by ``mask`` (hits.box >= 0 there)."""
    bi = hits.box[mask]
    pts = origin_m[None, :] + dirs[mask].astype(np.float64) * hits.t[mask][:, None]
    c, s = np.cos(boxes.yaw_rad[bi]), np.sin(boxes.yaw_rad[bi])
    rel = pts - boxes.centre_m[bi]
    local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]], axis=1)
    axis = np.argmax(np.abs(local) / np.maximum(boxes.half_extent_m[bi], 1e-6), axis=1)
    n = len(bi)
    sign = np.sign(local[np.arange(n), axis])
    nl = np.zeros((n, 3))
    nl[np.arange(n), axis] = sign
    return np.stack([c * nl[:, 0] - s * nl[:, 1], s * nl[:, 0] + c * nl[:, 1], nl[:, 2]], axis=1)
