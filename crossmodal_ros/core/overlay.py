"""The camera overlay: every agent's modes drawn on the camera image, coloured by probability.

- ``rgb`` branch: the frontal-view pixel modes as the model made them (``Predictions.frontal_px``,
  pixels of the frontal resolution in the first observed step's image, scaled to the image
  size); agents the frontal model did not serve fall back to the projection below.
- ``lidar`` / ``motion_only``: the top-down modes (output frame, metres, on the ground) moved into
  the ego frame at the image's stamp and projected through the camera model (CameraInfo K +
  the extrinsics parameters); points behind the camera are skipped (a polyline is split there).

Colour = a bright hue ramp of the mode probability (cyan ~0 -> green -> yellow -> red 1, full
saturation and value, so it stands out on asphalt and sky alike); line width grows with the
probability as the markers' does. Drawn with OpenCV (already a dependency) on a copy.
Nothing here runs inside a cycle: the node draws from the last cycle's result in its own timer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from crossmodal_ros.core.camera import PinholeCamera
from crossmodal_ros.core.markers import probability_width_scale
from crossmodal_ros.core.types import BRANCH_RGB, Predictions

#: Pixel coordinates are clipped to this range before drawing (OpenCV takes int32; a point just
#: in front of the camera projects far outside the image).
MAX_ABS_PX = 30_000
# hue 90 (OpenCV's half-degrees: cyan, 180 deg) at p = 0 down to 0 (red) at p = 1; S = V = 255
_RAMP = cv2.cvtColor(np.stack([np.round(np.linspace(90, 0, 256)).astype(np.uint8), np.full(256, 255, np.uint8),
                               np.full(256, 255, np.uint8)], axis=1)[None], cv2.COLOR_HSV2RGB)[0]
_RAMP_RGB = [tuple(int(c) for c in rgb) for rgb in _RAMP]


@dataclass(frozen=True)
class Stroke:
    """One polyline: ``points_px`` (P, 2) float (u right, v down), ``rgb`` 0-255, ``thickness_px``."""

    points_px: np.ndarray
    rgb: tuple[int, int, int]
    thickness_px: int


def probability_rgb(probability: float) -> tuple[int, int, int]:
    """RGB colour of a probability in [0, 1]: cyan at 0, green, yellow, red at 1."""
    p = round(min(max(float(probability), 0.0), 1.0), 6)  # float32 0.3 and float 0.3 give one colour
    return _RAMP_RGB[math.floor(p * 255 + 0.5)]


def project_ground_paths(paths_xy: np.ndarray, camera: PinholeCamera, T_ego_from_output: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """(..., P, 2) ground positions in the output frame -> pixels (..., P, 2) and ``in_front``
    (..., P) through ``T_ego_from_output`` (3, 3 SE(2)) and the camera (ground = z 0 of the ego)."""
    xy = np.asarray(paths_xy, dtype=np.float64)
    flat = xy.reshape(-1, 2)
    T = np.asarray(T_ego_from_output, dtype=np.float64)
    ego = flat @ T[:2, :2].T + T[:2, 2]
    pts = np.concatenate([ego, np.zeros((len(ego), 1))], axis=1)
    uv, _, front = camera.project(pts)
    front &= np.isfinite(uv).all(axis=1)
    return uv.reshape(xy.shape), front.reshape(xy.shape[:-1])


def overlay_strokes(predictions: Predictions, camera: PinholeCamera, T_ego_from_output: np.ndarray,
                    max_modes: int = 6, line_width_px: int = 3, frontal_size: tuple[int, int] = (414, 125)
                    ) -> list[Stroke]:
    """The strokes of every agent's ``max_modes`` most probable modes (probability-0 modes skipped),
    least probable first (so the likely ones are drawn on top). ``camera`` has the image's size."""
    A = predictions.num_agents
    if A == 0:
        return []
    traj = np.asarray(predictions.trajectories, dtype=np.float64)
    probs = np.asarray(predictions.probabilities, dtype=np.float64).reshape(A, -1)
    K = min(traj.shape[1], probs.shape[1])
    paths = traj[:, :K]
    if predictions.current_xy is not None:
        start = np.broadcast_to(np.asarray(predictions.current_xy, np.float64)[:, None, None, :], (A, K, 1, 2))
        paths = np.concatenate([start, paths], axis=2)
    uv, front = project_ground_paths(paths, camera, T_ego_from_output)
    if predictions.branch == BRANCH_RGB and predictions.frontal_px is not None:
        fx = camera.width / float(frontal_size[0])
        fy = camera.height / float(frontal_size[1])
        px = np.asarray(predictions.frontal_px, dtype=np.float64)[:, :K] * np.array([fx, fy])
        served = np.isfinite(px).all(axis=(1, 2, 3))
        if predictions.current_xy is not None:  # the frontal modes start where they start: no ground point
            uv[served] = np.concatenate([px[served, :, :1], px[served]], axis=2)
        else:
            uv[served] = px[served]
        front[served] = True
    order = np.argsort(-probs[:, :K], axis=1, kind="stable")[:, :max_modes]
    agent = np.repeat(np.arange(A), order.shape[1])
    mode = order.reshape(-1)
    p = probs[agent, mode]
    keep = p > 0.0
    # least probable first; ties keep agent-then-rank order (the likely ones are drawn on top)
    drawn = np.argsort(p[keep], kind="stable")
    agent, mode, p = agent[keep][drawn], mode[keep][drawn], p[keep][drawn]
    colours = [probability_rgb(q) for q in p.tolist()]
    thickness = [max(1, int(round(line_width_px * w))) for w in probability_width_scale(p).tolist()]
    # the runs of in-front points of every drawn mode at once: row-major nonzero keeps each row's
    # starts and stops in order, so they pair up
    visible = front[agent, mode].astype(np.int8)
    edges = np.diff(np.pad(visible, ((0, 0), (1, 1))), axis=1)
    row, start = np.nonzero(edges == 1)
    _, stop = np.nonzero(edges == -1)
    uv_clipped = np.clip(uv, -MAX_ABS_PX, MAX_ABS_PX)
    return [Stroke(points_px=uv_clipped[agent[r], mode[r], s:e], rgb=colours[r], thickness_px=thickness[r])
            for r, s, e in zip(row.tolist(), start.tolist(), stop.tolist()) if e - s >= 2]


def draw_strokes(pixels_rgb: np.ndarray, strokes: list[Stroke]) -> np.ndarray:
    """A copy of the (H, W, 3) uint8 RGB image with the strokes drawn (8-connected, no anti-aliasing,
    so a test can name the pixels)."""
    out = np.ascontiguousarray(pixels_rgb, dtype=np.uint8).copy()
    for s in strokes:
        pts = np.round(s.points_px).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], isClosed=False, color=tuple(int(c) for c in s.rgb), thickness=int(s.thickness_px),
                      lineType=cv2.LINE_8)
    return out


def render_overlay(pixels_rgb: np.ndarray, predictions: Predictions, camera: PinholeCamera,
                   T_ego_from_output: np.ndarray, max_modes: int = 6, line_width_px: int = 3,
                   frontal_size: tuple[int, int] = (414, 125)) -> np.ndarray:
    """The overlay image: ``pixels_rgb`` with every agent's modes drawn. ``camera`` is scaled to
    the image's size here when CameraInfo gave another one."""
    h, w = pixels_rgb.shape[:2]
    if (camera.width, camera.height) != (w, h):
        camera = camera.scaled(w, h)
    strokes = overlay_strokes(predictions, camera, T_ego_from_output, max_modes, line_width_px, frontal_size)
    return draw_strokes(pixels_rgb, strokes)


def encode_jpeg(pixels_rgb: np.ndarray, quality: int = 80) -> bytes:
    """JPEG bytes of an RGB image (for sensor_msgs/CompressedImage, format 'rgb8; jpeg compressed bgr8')."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(pixels_rgb[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def T_ego_from_output(ego_xyyaw: np.ndarray | None) -> np.ndarray:
    """SE(2) ego-from-output of the ego pose (x, y, yaw) in the output frame; identity when unknown
    (no odometry: the output frame is the tracks' frame)."""
    if ego_xyyaw is None:
        return np.eye(3)
    x, y, yaw = (float(v) for v in ego_xyyaw)
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s, -(c * x + s * y)], [-s, c, s * x - c * y], [0.0, 0.0, 1.0]])


def overlay_inputs(pipeline, predictions: Predictions):
    """(image, camera, T_ego_from_output, frontal size) for the overlay of one cycle's predictions:
    the newest camera image (``pipeline``: a ``core.windows.InputPipeline``), its CameraInfo and
    the extrinsics, and the ego pose at the image's stamp (identity without odometry); None
    without an image or a CameraInfo. Fast: the node calls it under its intake lock."""
    camera = pipeline.camera
    image = pipeline.images.latest()
    if camera is None or image is None:
        return None
    odom = pipeline.odometry.latest()
    ego = pipeline.ego_pose_at(int(image.stamp_ns)) if odom is not None and odom.frame_id == predictions.frame_id \
        else None
    f = pipeline.inputs.frontal
    return image, camera, T_ego_from_output(ego), (f.width_px, f.height_px)


def draw_cycle_overlay(inputs, predictions: Predictions, max_modes: int = 6, line_width_px: int = 3
                       ) -> tuple[int, str, np.ndarray]:
    """(stamp_ns, camera frame id, RGB pixels) from ``overlay_inputs``' result."""
    image, camera, T, frontal_size = inputs
    pixels = render_overlay(image.pixels, predictions, camera, T, max_modes, line_width_px, frontal_size)
    return int(image.stamp_ns), str(image.frame_id), pixels


def cycle_overlay(pipeline, predictions: Predictions, max_modes: int = 6, line_width_px: int = 3
                  ) -> tuple[int, str, np.ndarray] | None:
    """``overlay_inputs`` then ``draw_cycle_overlay``; None without an image or a CameraInfo."""
    inputs = overlay_inputs(pipeline, predictions)
    return None if inputs is None else draw_cycle_overlay(inputs, predictions, max_modes, line_width_px)
