"""Top-down (bird's-eye-view) static raster S from a LiDAR sweep (paper supplementary B).

Grid (``BevConfig``): ``size_px`` x ``size_px`` cells of ``resolution_m`` in the *window frame*
(ego frame at the first observed step, REP 103). Row 0 is the far front (x = ``x_max_m``),
column 0 the left edge (y = +``y_extent_m``). Cell (row, col) covers
x in (x_max - (row + 1) res, x_max - row res] and y in (y_max - (col + 1) res, y_max - col res].

Pixel coordinates used for drawing (``bev_px_from_xy``) follow OpenCV: the centre of cell
(row, col) is at (u, v) = (col, row); u grows to the right (-y), v downwards (-x).

Channels of S (``bev_channel_names``):
- ``occupancy``: 1 where at least one point (any height below ``max_height_m``) fell in the cell;
- ``max_height``: max point height above the window-frame ground plane (z = 0), divided by
  ``max_height_m``, clipped to [0, 1] and quantised to 1/255 (so uint8 storage is lossless);
- ``ground``: 1 where a point lies within ``ground_z_tolerance_m`` of z = 0;
- one channel per ``STATIC_LABELS`` entry when ``semantic_channels`` is set: 1 where a point
  carrying that Cityscapes label (from the camera label image) fell in the cell; all zeros
  when no label source exists (the channel count never changes).
"""

from __future__ import annotations

import logging

import cv2
import numpy as np

from crossmodal_ros.core.model_inputs import BevConfig
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS, STATIC_LABELS, UNLABELLED_ID

LOG = logging.getLogger(__name__)

BASE_CHANNELS: tuple[str, ...] = ("occupancy", "max_height", "ground")
#: Lookup table Cityscapes train id -> semantic channel index (-1 = not a static label).
_TRAIN_ID_TO_STATIC = np.full(256, -1, np.int64)
for _i, _name in enumerate(STATIC_LABELS):
    _TRAIN_ID_TO_STATIC[CITYSCAPES_TRAIN_IDS[_name]] = _i
#: The same as a cv2.LUT table (255 = not a static label).
_TRAIN_ID_TO_STATIC_U8 = np.where(_TRAIN_ID_TO_STATIC >= 0, _TRAIN_ID_TO_STATIC, 255).astype(np.uint8)


def bev_channel_names(config: BevConfig) -> tuple[str, ...]:
    """Names of the channels of S, in order."""
    if config.semantic_channels:
        return BASE_CHANNELS + tuple(f"label_{n}" for n in STATIC_LABELS)
    return BASE_CHANNELS


def bev_num_channels(config: BevConfig) -> int:
    return len(bev_channel_names(config))


def bev_extent(config: BevConfig) -> tuple[float, float, float]:
    """(x_min_m, x_max_m, y_max_m) of the raster in the window frame; y spans [-y_max, y_max]."""
    span = config.size_px * config.resolution_m
    return config.x_min_m, config.x_min_m + span, span / 2.0


def bev_px_from_xy(xy_m: np.ndarray, config: BevConfig) -> np.ndarray:
    """Window-frame metres (..., 2) -> continuous OpenCV pixel coords (..., 2) as (u=col, v=row)."""
    _, x_max, y_max = bev_extent(config)
    xy = np.asarray(xy_m, dtype=np.float64)
    u = (y_max - xy[..., 1]) / config.resolution_m - 0.5
    v = (x_max - xy[..., 0]) / config.resolution_m - 0.5
    return np.stack([u, v], axis=-1)


def bev_xy_from_px(uv_px: np.ndarray, config: BevConfig) -> np.ndarray:
    """Inverse of ``bev_px_from_xy``: OpenCV pixel coords (..., 2) -> window-frame metres."""
    _, x_max, y_max = bev_extent(config)
    uv = np.asarray(uv_px, dtype=np.float64)
    y = y_max - (uv[..., 0] + 0.5) * config.resolution_m
    x = x_max - (uv[..., 1] + 0.5) * config.resolution_m
    return np.stack([x, y], axis=-1)


def bev_cell_index(points_xy_m: np.ndarray, config: BevConfig):
    """Cell of each (N, >=2) window-frame point. Returns ``row`` (N,), ``col`` (N,) int64 and
    ``inside`` (N,) bool (False for points outside the raster or non-finite)."""
    _, x_max, y_max = bev_extent(config)
    pts = np.asarray(points_xy_m)
    inv = 1.0 / config.resolution_m
    with np.errstate(invalid="ignore"):
        row_f = np.floor((x_max - pts[:, 0]) * inv)
        col_f = np.floor((y_max - pts[:, 1]) * inv)
        inside = (row_f >= 0) & (row_f < config.size_px) & (col_f >= 0) & (col_f < config.size_px)
    row = np.where(inside, row_f, 0).astype(np.int64)
    col = np.where(inside, col_f, 0).astype(np.int64)
    return row, col, inside


def T_window_from_ego_step(ego_xyyaw_in_window: np.ndarray) -> np.ndarray:
    """4x4 pose of the ego frame at one step in the window frame (planar: z = 0)."""
    x, y, yaw = (float(v) for v in ego_xyyaw_in_window)
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def lidar_points_in_window(points_in_lidar: np.ndarray, T_ego_from_lidar: np.ndarray,
                           ego_xyyaw_in_window: np.ndarray) -> np.ndarray:
    """(N, 3) LiDAR-frame points -> (N, 3) float32 window-frame points, given the ego pose of the
    sweep's step in the window frame (``Window.ego_xyyaw_in_window[t]``)."""
    T = T_window_from_ego_step(ego_xyyaw_in_window) @ np.asarray(T_ego_from_lidar, dtype=np.float64)
    pts = np.ascontiguousarray(points_in_lidar, dtype=np.float32)
    if pts.shape[0] == 0:
        return np.zeros((0, 3), np.float32)
    return cv2.transform(pts.reshape(-1, 1, 3), T[:3].astype(np.float32)).reshape(-1, 3)


def _affine_rows(points: np.ndarray, M: np.ndarray) -> list[np.ndarray]:
    """Each row of the (R, 4) affine ``M`` applied to (N, 3) float32 points -> R contiguous (N,)
    float32 arrays (cv2.transform is several times faster than numpy for N x 3 @ 3 x 3)."""
    p = np.ascontiguousarray(points, dtype=np.float32).reshape(-1, 1, 3)
    return [cv2.transform(p, M[i:i + 1].astype(np.float32)).reshape(-1) for i in range(M.shape[0])]


_REMAP_COLS = 1024  # cv2.remap maps must stay below SHRT_MAX per side: lay points out 2D


def point_labels_from_camera(points_in_ego: np.ndarray, camera, label_image: np.ndarray) -> np.ndarray:
    """Cityscapes train id (N,) uint8 of each ego-frame point seen by ``camera`` in
    ``label_image`` (H, W) mono8; ``UNLABELLED_ID`` (255) for points outside the image or behind.

    ``camera`` is a ``PinholeCamera`` whose extrinsics are for the same ego frame as the points;
    it is rescaled when the label image size differs from the camera's. Pixel convention is
    OpenCV's (pixel (i, j) centred at u = i, v = j; nearest lookup). The lookup is a
    ``cv2.remap`` with a constant 255 border (4x faster than numpy gathers).
    """
    labels = np.ascontiguousarray(label_image, dtype=np.uint8)
    h, w = labels.shape[:2]
    n = np.asarray(points_in_ego).shape[0]
    if n == 0:
        return np.zeros(0, np.uint8)
    if camera.width != w or camera.height != h:
        camera = camera.scaled(w, h)
    P = (np.asarray(camera.K, dtype=np.float64) @ camera.T_camera_from_ego[:3]).astype(np.float32)
    rows = -(-n // _REMAP_COLS)
    padded = np.zeros((rows * _REMAP_COLS, 1, 3), np.float32)
    padded[:n, 0] = points_in_ego
    ud, vd, d = (cv2.transform(padded, P[i:i + 1]).reshape(rows, _REMAP_COLS) for i in range(3))
    with np.errstate(invalid="ignore", divide="ignore"):
        behind = d < 0.1
        dd = np.maximum(d, np.float32(1e-3))
        u = ud / dd
        u += behind * np.float32(1e7)  # behind the camera: far off the image (border value)
        v = vd / dd
    out = cv2.remap(labels, u, v, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=UNLABELLED_ID)
    return out.reshape(-1)[:n].copy()


def render_bev_static(points_in_window: np.ndarray, config: BevConfig,
                      point_labels: np.ndarray | None = None) -> np.ndarray:
    """Static raster S (C, H, W) float32 from (N, 3) window-frame points (metres).

    ``point_labels`` (N,) uint8 Cityscapes train ids (255 = unlabelled) or ``None``.
    Points at or above ``max_height_m`` (overhangs, tree crowns) and NaN points are ignored.
    Vectorised without compaction: points outside the raster go to a dummy cell.
    """
    size = config.size_px
    n_cells = size * size
    channels = bev_num_channels(config)
    pts = np.asarray(points_in_window, dtype=np.float32)
    if pts.shape[0] == 0:
        return np.zeros((channels, size, size), np.float32)
    _, x_max, y_max = bev_extent(config)
    inv = 1.0 / config.resolution_m
    M = np.array([[-inv, 0.0, 0.0, x_max * inv], [0.0, -inv, 0.0, y_max * inv], [0.0, 0.0, 1.0, 0.0]])
    row_f, col_f, z = _affine_rows(pts, M)
    # NaN -> out of range, then pure arithmetic (np.where with a random mask is ~15x slower than
    # a multiply on this CPU). Rejected points are sent to a dummy cell n_cells.
    cv2.patchNaNs(row_f.reshape(-1, 1), -1.0)
    cv2.patchNaNs(col_f.reshape(-1, 1), -1.0)
    cv2.patchNaNs(z.reshape(-1, 1), 1e9)
    ok = (row_f >= 0) & (row_f < size) & (col_f >= 0) & (col_f < size) & (z < config.max_height_m)
    ground = ok & (np.abs(z) <= config.ground_z_tolerance_m)
    row_i = np.clip(row_f, 0, size - 1).astype(np.int32)
    col_i = np.clip(col_f, 0, size - 1).astype(np.int32)
    cell = row_i * np.int32(size) + col_i
    # One flat buffer: plane p, cell c at p * n_cells + c; the last element is the dummy target
    # of rejected points for every plane, so the result is a view (no copy).
    buf = np.zeros(channels * n_cells + 1, np.float32)
    dummy = np.int32(channels * n_cells)
    height = np.full(n_cells + 1, -1.0, np.float32)
    flat = (cell - np.int32(n_cells)) * ok + np.int32(n_cells)  # ok ? cell : n_cells (height dummy)
    np.maximum.at(height, flat, np.clip(z * np.float32(1.0 / config.max_height_m), 0.0, 1.0))
    buf[0:n_cells] = height[:n_cells] >= 0.0
    buf[n_cells:2 * n_cells] = np.round(np.maximum(height[:n_cells], 0.0) * 255.0) / 255.0
    buf[(cell + np.int32(2 * n_cells) - dummy) * ground + dummy] = 1.0
    if config.semantic_channels and point_labels is not None:
        ch = cv2.LUT(np.ascontiguousarray(point_labels, dtype=np.uint8).reshape(-1, 1), _TRAIN_ID_TO_STATIC_U8).reshape(-1)
        labelled = ok & (ch < len(STATIC_LABELS))
        key = (ch.astype(np.int32) + np.int32(len(BASE_CHANNELS))) * np.int32(n_cells) + cell
        buf[(key - dummy) * labelled + dummy] = 1.0
    return buf[:-1].reshape(channels, size, size)
