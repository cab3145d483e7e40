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
    """LINE_STRIPs for every agent and its ``max_modes`` best modes (by score)."""
    strips = []
    K, N = predictions.scores.shape[:2] if predictions.scores.ndim == 2 else (predictions.num_agents, 1)
    order = np.argsort(-predictions.scores, axis=1, kind="stable") if K else np.zeros((0, N), int)
    shown = min(max_modes, N)
    for k in range(K):
        cls = AGENT_CLASSES[int(predictions.class_ids[k])] if 0 <= predictions.class_ids[k] < len(AGENT_CLASSES) else "unknown"
        r, g, b = CLASS_COLORS[cls]
        start = predictions.current_xy[k] if predictions.current_xy is not None else None
        for rank in range(shown):
            xy = predictions.trajectories[k, order[k, rank]]
            if start is not None:
                xy = np.vstack([start[None, :], xy])
            pts = np.column_stack([xy, np.full(len(xy), height_m)])
            strips.append(LineStrip(ns=f"{predictions.branch}/mode_{rank}", marker_id=marker_id(predictions.track_ids[k]),
                                    points_xyz_m=pts, rgba=(r, g, b, rank_alpha(rank, shown))))
    return strips
