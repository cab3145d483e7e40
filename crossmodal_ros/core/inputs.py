"""The single code path from a ``Window`` to the model's ``ModelInputs`` (online and offline).

``build_model_inputs`` renders, for each requested modality:
- ``bev``: S from the LiDAR sweep of the first observed step (earliest available step when
  step 0 has none), moved into the window frame with the ego pose at the sweep's stamp, with semantic
  labels from the label image of the same step projected onto the points; O = DIS/TV-L1 flow
  between the per-step BEV box rasters; past positions in window-frame metres.
- ``frontal`` (no LiDAR): S from the step-0 label image (or RGB image), O = flow between the
  per-step projected box images, past pixel positions of the box bottom centres, all with the
  step-0 camera at the frontal resolution.

``fill_targets`` adds the training/evaluation targets (window-frame metres and frontal pixels).
"""

from __future__ import annotations

import dataclasses
import logging
import time

import numpy as np

from crossmodal_ros.core.bev import (
    bev_num_channels, lidar_points_in_window, point_labels_from_camera, render_bev_static,
)
from crossmodal_ros.core.box_raster import render_bev_boxes, render_frontal_boxes
from crossmodal_ros.core.flow import flow_sequence
from crossmodal_ros.core.frontal import (
    frontal_camera, frontal_num_channels, frontal_px_from_xy, render_frontal_static,
)
from crossmodal_ros.core.helper_thread import beside
from crossmodal_ros.core.model_inputs import InputsConfig, ModelInputs
from crossmodal_ros.core.types import Window

LOG = logging.getLogger(__name__)

MODALITIES: tuple[str, ...] = ("bev", "frontal")


def agents_z_bottom_m(window: Window) -> np.ndarray:
    """(K,) box bottom height (m) of each agent in the window frame (flat ground assumed over
    the window: the last step's centre height minus half the box height)."""
    a = window.agents
    return (np.asarray(a.z_m, dtype=np.float64) - np.asarray(a.extent_m, dtype=np.float64)[:, 2] / 2.0) \
        if a.num_agents else np.zeros(0)


def _timed(timings, key, t0):
    _add_ms(timings, key, (time.perf_counter() - t0) * 1e3)


def _add_ms(timings, key, ms):
    if timings is not None:
        timings[key] = timings.get(key, 0.0) + ms


def build_bev_static(window: Window, config: InputsConfig) -> np.ndarray:
    """BEV S (C, H, W) float32 (see ``core.bev``); zeros when the window has no sweep."""
    step = next((i for i, c in enumerate(window.clouds) if c is not None), None)
    if step is None:
        n = config.bev.size_px
        return np.zeros((bev_num_channels(config.bev), n, n), np.float32)
    if step:
        LOG.debug("no LiDAR sweep at step 0; BEV S from step %d", step)
    cloud = window.clouds[step]
    T_ego_from_lidar = np.asarray(window.T_ego_from_lidar, dtype=np.float64)
    poses = window.cloud_ego_xyyaw_in_window if window.cloud_ego_xyyaw_in_window is not None \
        else window.ego_xyyaw_in_window
    points_in_window = lidar_points_in_window(cloud.points_in_lidar, T_ego_from_lidar, poses[step])
    labels = None
    label_image = window.labels[step] if step < len(window.labels) else None
    if config.bev.semantic_channels and label_image is not None and window.camera is not None:
        if not np.any(poses[step]):
            points_in_ego = points_in_window  # the ego frame at the sweep is the window frame
        else:
            points_in_ego = lidar_points_in_window(cloud.points_in_lidar, T_ego_from_lidar, np.zeros(3))
        labels = point_labels_from_camera(points_in_ego, window.camera, label_image.pixels)
    return render_bev_static(points_in_window, config.bev, labels)


def build_model_inputs(window: Window, config: InputsConfig, modalities=MODALITIES,
                       timings: dict | None = None, rasters: bool = True) -> ModelInputs:
    """``ModelInputs`` of ``window`` for ``modalities`` (subset of ``("bev", "frontal")``).

    ``timings``, when given, receives per-stage wall times in ms (``bev_static``, ``bev_flow``,
    ``frontal_static``, ``frontal_flow``, ``frontal_px``). Fields of modalities not built stay
    ``None``; targets stay ``None`` (see ``fill_targets``). ``rasters=False`` builds the top-down
    tracks only (``bev_past_m``, no static map or flow): what a tracks-only model needs.
    """
    unknown = set(modalities) - set(MODALITIES)
    if unknown:
        raise ValueError(f"unknown modalities {sorted(unknown)}; known: {MODALITIES}")
    a = window.agents
    k, t_obs = a.num_agents, window.num_steps
    past_valid = np.asarray(a.past_valid, dtype=bool).reshape(k, t_obs)
    out = ModelInputs(
        past_valid=past_valid,
        class_ids=np.asarray(a.class_ids, dtype=np.int64).reshape(k),
        track_ids=np.asarray(a.track_ids, dtype=np.int64).reshape(k),
        neighbor_idx=np.asarray(a.neighbor_idx, dtype=np.int64).reshape(k, -1) if k
        else np.asarray(a.neighbor_idx, dtype=np.int64).reshape(0, config.num_neighbors),
    )
    past_xy = np.asarray(a.past_xy_m, dtype=np.float64).reshape(k, t_obs, 2)
    past_yaw = np.asarray(a.past_yaw_rad, dtype=np.float64).reshape(k, t_obs)
    extent = np.asarray(a.extent_m, dtype=np.float64).reshape(k, 3)

    if "bev" in modalities and not rasters:
        out.bev_past_m = past_xy.astype(np.float32)
    elif "bev" in modalities:
        def static() -> tuple[np.ndarray, float]:  # (S, ms)
            t0 = time.perf_counter()
            raster = build_bev_static(window, config)
            return raster, (time.perf_counter() - t0) * 1e3

        def flow() -> tuple[np.ndarray, float]:  # (O, ms)
            t0 = time.perf_counter()
            boxes = render_bev_boxes(past_xy, past_yaw, past_valid, extent, out.class_ids, config.bev)
            return flow_sequence(boxes, config.flow_method)[0], (time.perf_counter() - t0) * 1e3

        # O needs the tracks only: it is drawn beside S (core.helper_thread), so the two stage
        # times overlap
        (out.bev_static, static_ms), (out.bev_flow, flow_ms) = beside(static, flow)
        _add_ms(timings, "bev_static", static_ms)
        _add_ms(timings, "bev_flow", flow_ms)
        out.bev_past_m = past_xy.astype(np.float32)

    if "frontal" in modalities:
        fc = config.frontal
        t0 = time.perf_counter()
        out.frontal_static = render_frontal_static(window.labels, window.images, fc)
        _timed(timings, "frontal_static", t0)
        t0 = time.perf_counter()
        if window.camera is None:
            LOG.debug("no camera model in window; frontal trajectories and flow are zeros")
            out.frontal_past_px = np.zeros((k, t_obs, 2), np.float32)
            out.frontal_valid = np.zeros(k, bool)
            out.frontal_flow = np.zeros((t_obs - 1, 2, fc.height_px, fc.width_px), np.float32)
            _timed(timings, "frontal_flow", t0)
        else:
            cam = frontal_camera(window.camera, fc)
            z_bottom = agents_z_bottom_m(window)
            uv, visible = frontal_px_from_xy(past_xy, z_bottom[:, None], cam)
            out.frontal_past_px = uv
            out.frontal_valid = (visible | ~past_valid).all(axis=1) & past_valid.any(axis=1)
            _timed(timings, "frontal_px", t0)
            t0 = time.perf_counter()
            boxes = render_frontal_boxes(past_xy, past_yaw, past_valid, extent, z_bottom, out.class_ids, cam)
            out.frontal_flow, _ = flow_sequence(boxes, config.flow_method)
            _timed(timings, "frontal_flow", t0)
        assert out.frontal_static.shape[0] == frontal_num_channels(fc)
    return out


def frontal_future_px(window: Window, future_xy_m: np.ndarray, config: InputsConfig):
    """Project window-frame futures (K, T_pred, 2) to frontal pixels of the step-0 camera.

    Returns ``uv_px`` (K, T_pred, 2) float32 (0 where behind the camera or without a camera)
    and ``in_front`` (K, T_pred) bool (the pixel target is meaningful; it may lie outside the
    image)."""
    fut = np.asarray(future_xy_m, dtype=np.float64)
    if window.camera is None or fut.shape[0] == 0:
        return np.zeros(fut.shape, np.float32), np.zeros(fut.shape[:-1], bool)
    cam = frontal_camera(window.camera, config.frontal)
    z = agents_z_bottom_m(window)
    pts = np.concatenate([fut.reshape(-1, 2), np.repeat(z, fut.shape[1])[:, None]], axis=1)
    uv, _, front = cam.project(pts)
    uv = np.where(front[:, None], uv, 0.0)
    return uv.reshape(fut.shape).astype(np.float32), front.reshape(fut.shape[:-1])


def fill_targets(inputs: ModelInputs, window: Window, future_xy_m: np.ndarray,
                 future_valid: np.ndarray, config: InputsConfig) -> ModelInputs:
    """A copy of ``inputs`` with ``bev_future_m`` (K, T_pred, 2) window-frame metres,
    ``frontal_future_px`` (K, T_pred, 2) step-0 frontal pixels and ``future_valid`` (K, T_pred)."""
    fut = np.asarray(future_xy_m, dtype=np.float32)
    uv, _ = frontal_future_px(window, fut, config)
    return dataclasses.replace(inputs, bev_future_m=fut, frontal_future_px=uv,
                               future_valid=np.asarray(future_valid, dtype=bool))
