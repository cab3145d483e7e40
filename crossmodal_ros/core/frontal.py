"""Frontal (camera) inputs built WITHOUT the LiDAR (it is the fallback when the LiDAR is gone).

All pixel quantities are at the frontal resolution (``FrontalConfig``, paper 414 x 125) in the
image of the *first observed step*: positions in the window frame (ego frame at step 0) are
projected with the camera pose of step 0 — the paper's ego-future elimination for the frontal
view, done with the tracks and odometry instead of re-projecting LiDAR points.

- ``frontal_px_from_xy``: agents' pixel positions = the projected bottom centre of their box.
- ``render_frontal_static``: S = one-hot of ``STATIC_LABELS`` from the step-0 label image
  (nearest resize) when ``static_source == "labels"``, else the step-0 RGB image (3 channels,
  ``uint8 / 255``) resized with area interpolation.
- ``frontal_xy_from_px``: ground-plane back-projection of pixel trajectories to window-frame
  metres (to publish frontal predictions as 3D markers).
"""

from __future__ import annotations

import logging

import cv2
import numpy as np

from crossmodal_ros.core.model_inputs import FrontalConfig
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS, STATIC_LABELS

LOG = logging.getLogger(__name__)

_TRAIN_ID_TO_STATIC = np.full(256, -1, np.int64)
for _i, _name in enumerate(STATIC_LABELS):
    _TRAIN_ID_TO_STATIC[CITYSCAPES_TRAIN_IDS[_name]] = _i


def frontal_num_channels(config: FrontalConfig) -> int:
    """Channels of frontal S: one per static label, or 3 for the RGB image."""
    if config.static_source == "labels":
        return len(STATIC_LABELS)
    if config.static_source == "image":
        return 3
    raise ValueError(f"frontal.static_source {config.static_source!r} is not 'labels' or 'image'")


def frontal_camera(camera, config: FrontalConfig):
    """The step-0 camera (``PinholeCamera``, extrinsics in the window frame) at frontal resolution."""
    if camera.width == config.width_px and camera.height == config.height_px:
        return camera
    return camera.scaled(config.width_px, config.height_px)


def frontal_px_from_xy(xy_m: np.ndarray, z_ground_m, camera):
    """Project window-frame ground points to pixels of ``camera``.

    ``xy_m`` (..., 2) metres, ``z_ground_m`` broadcastable to ``xy_m[..., 0]`` (the box bottom
    height). Returns ``uv_px`` (..., 2) float32 and ``visible`` (..., ) bool (in front and inside
    the image); ``uv`` is 0 where not in front.
    """
    xy = np.asarray(xy_m, dtype=np.float64)
    z = np.broadcast_to(np.asarray(z_ground_m, dtype=np.float64), xy.shape[:-1])
    pts = np.concatenate([xy.reshape(-1, 2), z.reshape(-1, 1)], axis=1)
    uv, _, front = camera.project(pts)
    uv = np.where(front[:, None], uv, 0.0)
    visible = front & camera.in_image(uv)
    return uv.reshape(xy.shape).astype(np.float32), visible.reshape(xy.shape[:-1])


def frontal_xy_from_px(uv_px: np.ndarray, camera, ground_z_m: float = 0.0):
    """Back-project pixels (..., 2) of ``camera`` onto the plane z = ``ground_z_m`` of the window
    frame. Returns ``xy_m`` (..., 2) float64 and ``valid`` (...) bool (False at/above the horizon)."""
    uv = np.asarray(uv_px, dtype=np.float64)
    pts, valid = camera.backproject_to_ground(uv.reshape(-1, 2), ground_z_m=ground_z_m)
    return pts[:, :2].reshape(uv.shape), valid.reshape(uv.shape[:-1])


def labels_one_hot(label_image: np.ndarray, config: FrontalConfig) -> np.ndarray:
    """(len(STATIC_LABELS), H, W) float32 one-hot of a mono8 Cityscapes train-id image, resized
    (nearest) to the frontal resolution; dynamic/unlabelled pixels are all-zero."""
    lab = np.asarray(label_image)
    if lab.shape[:2] != (config.height_px, config.width_px):
        lab = cv2.resize(lab, (config.width_px, config.height_px), interpolation=cv2.INTER_NEAREST)
    ch = _TRAIN_ID_TO_STATIC[lab]
    n = len(STATIC_LABELS)
    out = (ch[None, :, :] == np.arange(n)[:, None, None]).astype(np.float32)
    return out


def image_static(rgb: np.ndarray, config: FrontalConfig) -> np.ndarray:
    """(3, H, W) float32 in [0, 1] (``uint8 / 255``) of an RGB image resized with INTER_AREA."""
    img = np.asarray(rgb)
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    if img.shape[:2] != (config.height_px, config.width_px):
        img = cv2.resize(img, (config.width_px, config.height_px), interpolation=cv2.INTER_AREA)
    return img.transpose(2, 0, 1).astype(np.float32) / np.float32(255.0)


def _first_available(seq):
    for i, item in enumerate(seq):
        if item is not None:
            return i, item
    return None, None


def render_frontal_static(labels: tuple, images: tuple, config: FrontalConfig) -> np.ndarray:
    """Frontal S at the first observed step (or the earliest step that has the source; all zeros
    when the source is missing). ``labels``/``images`` are the window's per-step ``CameraImage``s."""
    channels = frontal_num_channels(config)
    source = labels if config.static_source == "labels" else images
    step, item = _first_available(source)
    if item is None:
        LOG.debug("frontal static source %r missing in window; zeros", config.static_source)
        return np.zeros((channels, config.height_px, config.width_px), np.float32)
    if step:
        LOG.debug("frontal static source missing at step 0; using step %d", step)
    if config.static_source == "labels":
        return labels_one_hot(item.pixels, config)
    return image_static(item.pixels, config)


#: Frontal target steps farther than this fraction of the image size outside the image are
#: not used as targets (training and evaluation): agents passing close to the camera project
#: to pixel coordinates of 10^4 px that no image-space model can (or should) fit.
FRONTAL_TARGET_MARGIN = 0.5


def frontal_target_in_range(future_px, width_px: int, height_px: int,
                            margin: float = FRONTAL_TARGET_MARGIN):
    """(..., T, 2) pixel targets (numpy array or torch tensor) -> (..., T) bool of the same kind:
    within the image grown by ``margin`` (a fraction of its size) on every side."""
    u, v = future_px[..., 0], future_px[..., 1]
    return ((u >= -margin * width_px) & (u <= (1 + margin) * width_px)
            & (v >= -margin * height_px) & (v <= (1 + margin) * height_px))
