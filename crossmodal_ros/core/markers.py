"""Marker specifications for predicted trajectories, independent of any message library.

``ros/markers.py`` turns these into rclpy messages; the offline bag writer turns them into
``rosbags`` messages. One LINE_STRIP per agent and mode; namespace ``<branch>/mode_<rank>``
(so the namespace tells which branch produced it), id = track id folded into int32; alpha
falls with rank.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.types import AGENT_CLASSES, Predictions

#: RGB per class (car, truck, bus, pedestrian, cyclist, unknown).
CLASS_COLORS = {
    "car": (0.20, 0.55, 1.00), "truck": (0.10, 0.30, 0.85), "bus": (0.45, 0.25, 0.90),
    "pedestrian": (1.00, 0.45, 0.10), "cyclist": (0.15, 0.80, 0.35), "unknown": (0.70, 0.70, 0.70),
}


@dataclass(frozen=True)
class LineStrip:
    """One trajectory to draw: ``points_xyz_m`` (T, 3) in ``frame_id``; ``rgba`` in [0, 1]."""

    ns: str
    marker_id: int
    points_xyz_m: np.ndarray
    rgba: tuple[float, float, float, float]


def marker_id(track_id: int) -> int:
    """Track id folded into the non-negative int32 range of Marker.id (stable)."""
    return int(track_id) & 0x7FFFFFFF


def rank_alpha(rank: int, num_modes: int) -> float:
    """Alpha for the mode of ``rank`` (0 = best): 1.0 down to 0.25."""
    if num_modes <= 1:
        return 1.0
    return float(1.0 - 0.75 * rank / (num_modes - 1))


def line_strips(predictions: Predictions, max_modes: int, height_m: float) -> list[LineStrip]:
    """LINE_STRIPs for every agent and its ``max_modes`` best modes (by score).

    Vectorised: the selected modes of all agents are gathered and the points (start + T steps,
    float64 x/y/z) built in one array; only the ``LineStrip`` objects are made per strip."""
    K, N = predictions.scores.shape[:2] if predictions.scores.ndim == 2 else (predictions.num_agents, 1)
    if K == 0:
        return []
    order = np.argsort(-predictions.scores, axis=1, kind="stable") if predictions.scores.ndim == 2 \
        else np.zeros((K, N), int)
    shown = min(max_modes, N)
    sel = order[:, :shown]
    xy = np.asarray(predictions.trajectories)[np.arange(K)[:, None], sel]  # (K, shown, T, 2)
    if predictions.current_xy is not None:
        start = np.broadcast_to(np.asarray(predictions.current_xy)[:, None, None, :], (K, shown, 1, 2))
        xy = np.concatenate([start.astype(xy.dtype, copy=False), xy], axis=2)
    pts = np.empty(xy.shape[:-1] + (3,), np.float64)
    pts[..., :2] = xy
    pts[..., 2] = height_m
    names = [f"{predictions.branch}/mode_{rank}" for rank in range(shown)]
    alphas = [rank_alpha(rank, shown) for rank in range(shown)]
    strips = []
    for k in range(K):
        c = int(predictions.class_ids[k])
        r, g, b = CLASS_COLORS[AGENT_CLASSES[c] if 0 <= c < len(AGENT_CLASSES) else "unknown"]
        mid = marker_id(predictions.track_ids[k])
        pk = pts[k]
        strips.extend(LineStrip(ns=names[rank], marker_id=mid, points_xyz_m=pk[rank], rgba=(r, g, b, alphas[rank]))
                      for rank in range(shown))
    return strips
