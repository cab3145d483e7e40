"""Tracked boxes rendered per observed step: the images optical flow is computed on.

Both views draw every agent valid at a step, in the *first step's* frame (ego-future
elimination): BEV as oriented rectangles in the window frame, frontal as the axis-aligned
image rectangle enclosing the 8 projected box corners, using the camera pose of step 0.
Boxes are filled with a per-class grey level (``CLASS_FILL``) so that touching boxes of
different classes keep an edge for the flow solver; frontal boxes are drawn far to near.
"""

from __future__ import annotations

import cv2
import numpy as np

from crossmodal_ros.core.bev import bev_px_from_xy
from crossmodal_ros.core.model_inputs import BevConfig
from crossmodal_ros.core.types import AGENT_CLASSES

#: Fill grey level per class id (index into AGENT_CLASSES); never 0 (background).
CLASS_FILL = np.array([255, 230, 205, 180, 155, 130], np.uint8)
assert len(CLASS_FILL) == len(AGENT_CLASSES)
_SHIFT = 4  # sub-pixel bits for cv2.fillPoly
_SCALE = float(1 << _SHIFT)


def class_fill(class_ids: np.ndarray) -> np.ndarray:
    ids = np.clip(np.asarray(class_ids, dtype=np.int64), 0, len(CLASS_FILL) - 1)
    return CLASS_FILL[ids]


def box_corners_xy(xy_m: np.ndarray, yaw_rad: np.ndarray, length_m: np.ndarray, width_m: np.ndarray) -> np.ndarray:
    """Footprint corners (..., 4, 2) metres of oriented boxes centred at ``xy_m`` (..., 2)."""
    xy = np.asarray(xy_m, dtype=np.float64)
    c, s = np.cos(yaw_rad)[..., None], np.sin(yaw_rad)[..., None]
    hl = (np.asarray(length_m, dtype=np.float64) / 2.0)[..., None]
    hw = (np.asarray(width_m, dtype=np.float64) / 2.0)[..., None]
    lx = np.array([1.0, 1.0, -1.0, -1.0]) * hl
    ly = np.array([1.0, -1.0, -1.0, 1.0]) * hw
    x = xy[..., 0:1] + c * lx - s * ly
    y = xy[..., 1:2] + s * lx + c * ly
    return np.stack([x, y], axis=-1)


def box_corners_3d(xy_m: np.ndarray, z_bottom_m: np.ndarray, yaw_rad: np.ndarray, extent_m: np.ndarray) -> np.ndarray:
    """The 8 corners (..., 8, 3) metres of boxes with footprint centre ``xy_m`` (..., 2), bottom
    at ``z_bottom_m`` (...), heading ``yaw_rad`` (...) and ``extent_m`` (..., 3) = l, w, h."""
    ext = np.asarray(extent_m, dtype=np.float64)
    foot = box_corners_xy(xy_m, yaw_rad, ext[..., 0], ext[..., 1])  # (..., 4, 2)
    zb = np.broadcast_to(np.asarray(z_bottom_m, dtype=np.float64)[..., None], foot.shape[:-1])
    zt = zb + ext[..., 2:3]
    bottom = np.concatenate([foot, zb[..., None]], axis=-1)
    top = np.concatenate([foot, zt[..., None]], axis=-1)
    return np.concatenate([bottom, top], axis=-2)


def render_bev_boxes(past_xy_m: np.ndarray, past_yaw_rad: np.ndarray, past_valid: np.ndarray,
                     extent_m: np.ndarray, class_ids: np.ndarray, config: BevConfig) -> np.ndarray:
    """(T, H, W) uint8: agents' oriented footprints at each step, window frame.

    ``past_xy_m`` (K, T, 2), ``past_yaw_rad`` (K, T), ``past_valid`` (K, T), ``extent_m`` (K, 3).
    """
    k, t = np.asarray(past_valid).shape
    out = np.zeros((t, config.size_px, config.size_px), np.uint8)
    if k == 0:
        return out
    ext = np.asarray(extent_m, dtype=np.float64)
    # fillPoly fills every pixel centre on or inside the polygon: inset by half a cell so a
    # box covers the cells whose centres it contains (a 4 m x 2 m car = 8 x 4 cells when aligned).
    inset = 2.0 * (0.5 - 1.0 / _SCALE) * config.resolution_m
    length = np.maximum(ext[:, None, 0] - inset, 0.0)
    width = np.maximum(ext[:, None, 1] - inset, 0.0)
    corners = box_corners_xy(past_xy_m, past_yaw_rad, length, width)  # K,T,4,2
    px = np.round(bev_px_from_xy(corners, config) * _SCALE)
    # Keep far-away agents from overflowing int32 coordinates.
    px = np.clip(px, -1e6, 1e6).astype(np.int32)
    fills = class_fill(class_ids)
    valid = np.asarray(past_valid, dtype=bool)
    for step in range(t):
        img = out[step]
        for fill in np.unique(fills[valid[:, step]]):
            sel = valid[:, step] & (fills == fill)
            cv2.fillPoly(img, list(px[sel, step]), int(fill), lineType=cv2.LINE_8, shift=_SHIFT)
    return out


def project_box_rects(corners_in_window: np.ndarray, camera):
    """Image rectangles of 3D boxes. ``corners_in_window`` (N, 8, 3) metres in the ego frame of
    ``camera``'s extrinsics. Returns ``rects_px`` (N, 4) as u0, v0, u1, v1 (unclipped),
    ``depth_m`` (N,) of the nearest corner and ``valid`` (N,) — all corners in front of the
    camera and the rectangle overlapping the image."""
    n = corners_in_window.shape[0]
    if n == 0:
        return np.zeros((0, 4)), np.zeros(0), np.zeros(0, bool)
    uv, depth, front = camera.project(corners_in_window.reshape(-1, 3))
    uv = uv.reshape(n, 8, 2)
    depth = depth.reshape(n, 8)
    front = front.reshape(n, 8).all(axis=1)
    rects = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
    overlap = (rects[:, 2] >= 0) & (rects[:, 0] < camera.width) & (rects[:, 3] >= 0) & (rects[:, 1] < camera.height)
    return rects, depth.min(axis=1), front & overlap


def render_frontal_boxes(past_xy_m: np.ndarray, past_yaw_rad: np.ndarray, past_valid: np.ndarray,
                         extent_m: np.ndarray, z_bottom_m: np.ndarray, class_ids: np.ndarray,
                         camera) -> np.ndarray:
    """(T, H, W) uint8 at ``camera``'s resolution: every valid agent's projected box per step,
    all projected with the step-0 camera (``camera`` extrinsics in the window frame)."""
    k, t = np.asarray(past_valid).shape
    out = np.zeros((t, camera.height, camera.width), np.uint8)
    if k == 0:
        return out
    ext = np.asarray(extent_m, dtype=np.float64)
    zb = np.broadcast_to(np.asarray(z_bottom_m, dtype=np.float64)[:, None], (k, t))
    corners = box_corners_3d(past_xy_m, zb, past_yaw_rad, np.broadcast_to(ext[:, None, :], (k, t, 3)))
    rects, depth, ok = project_box_rects(corners.reshape(k * t, 8, 3), camera)
    rects = rects.reshape(k, t, 4)
    depth = depth.reshape(k, t)
    ok = ok.reshape(k, t) & np.asarray(past_valid, dtype=bool)
    # Fill the pixels whose centres (OpenCV convention: integer coordinates) lie inside the
    # rectangle (numpy slices: ~10x cheaper than one cv2 call per box); at least one pixel.
    lim = np.array([camera.width, camera.height], np.float64)
    lo = np.clip(np.ceil(rects[..., :2] - 1e-9), 0, lim).astype(np.int64)
    hi = np.clip(np.floor(rects[..., 2:] + 1e-9) + 1.0, 0, lim).astype(np.int64)
    hi = np.maximum(hi, np.minimum(lo + 1, lim.astype(np.int64)))
    fills = class_fill(class_ids)
    for step in range(t):
        idx = np.nonzero(ok[:, step])[0]
        idx = idx[np.argsort(-depth[idx, step], kind="stable")]  # far to near
        img = out[step]
        for i in idx:
            (u0, v0), (u1, v1) = lo[i, step], hi[i, step]
            img[v0:v1, u0:u1] = fills[i]
    return out
