"""Marker specifications for predicted trajectories, independent of any message library.

``ros/conversions.py`` turns these into messages (CDR bytes); the offline bag writer into
``rosbags`` messages. One LINE_STRIP per agent and mode; namespace ``<branch>/mode_<rank>``
(so the namespace tells which branch produced it; rank 0 = the most probable mode), id = track
id folded into int32; alpha and line width grow with the mode's probability (not its rank), so
a 0.9 mode is drawn solid and wide, a 0.05 one faint and thin. Optionally one TEXT_VIEW_FACING
marker per agent (ns ``<branch>/label``: track id, class, top probability).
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
    """One trajectory to draw: ``points_xyz_m`` (T, 3) in ``frame_id``; ``rgba`` in [0, 1];
    ``width_scale`` multiplies ``markers.line_width_m``."""

    ns: str
    marker_id: int
    points_xyz_m: np.ndarray
    rgba: tuple[float, float, float, float]
    width_scale: float = 1.0


@dataclass(frozen=True)
class TextLabel:
    """A TEXT_VIEW_FACING marker: ``text`` at ``position_xyz_m`` in ``frame_id``, ``height_m`` tall."""

    ns: str
    marker_id: int
    position_xyz_m: tuple[float, float, float]
    text: str
    rgba: tuple[float, float, float, float]
    height_m: float = 0.8


#: Lowest alpha / width share drawn (a mode of probability 0+).
MIN_ALPHA = 0.15
MIN_WIDTH_SCALE = 0.5


def probability_alpha(probability):
    """Alpha of a mode of ``probability`` (a float, or an array of them): 0.15 + 0.85 sqrt(p) (1 at
    p = 1, 0.62 at 0.3, 0.34 at 0.05; the square root keeps the many small modes of a spread-out
    agent visible)."""
    out = MIN_ALPHA + (1.0 - MIN_ALPHA) * np.sqrt(np.clip(probability, 0.0, 1.0))
    return float(out) if np.ndim(out) == 0 else out


def probability_width_scale(probability):
    """Line width share of a mode of ``probability`` (a float, or an array of them): 0.5 + 0.5 sqrt(p)."""
    out = MIN_WIDTH_SCALE + (1.0 - MIN_WIDTH_SCALE) * np.sqrt(np.clip(probability, 0.0, 1.0))
    return float(out) if np.ndim(out) == 0 else out


def marker_id(track_id: int) -> int:
    """Track id folded into the non-negative int32 range of Marker.id (stable)."""
    return int(track_id) & 0x7FFFFFFF


def rank_alpha(rank: int, num_modes: int) -> float:
    """Alpha for the mode of ``rank`` (0 = best): 1.0 down to 0.25."""
    if num_modes <= 1:
        return 1.0
    return float(1.0 - 0.75 * rank / (num_modes - 1))


def _order_and_probabilities(predictions: Predictions) -> tuple[np.ndarray, np.ndarray]:
    """(A, K) mode order (most probable first) and the probabilities in that order."""
    p = np.asarray(predictions.probabilities, dtype=np.float64)
    A = predictions.num_agents
    p = p.reshape(A, -1) if p.size else np.zeros((A, 1))
    order = np.argsort(-p, axis=1, kind="stable")
    return order, np.take_along_axis(p, order, axis=1)


def line_strips(predictions: Predictions, max_modes: int, height_m: float) -> list[LineStrip]:
    """LINE_STRIPs for every agent and its ``max_modes`` most probable modes; modes of
    probability 0 (empty clusters) are not drawn.

    Vectorised: the selected modes of all agents are gathered and the points (start + T steps,
    float64 x/y/z) built in one array; only the ``LineStrip`` objects are made per strip."""
    traj = np.asarray(predictions.trajectories)
    A = predictions.num_agents
    if A == 0:
        return []
    if traj.ndim == 3:
        traj = traj[:, None]
    order, probs = _order_and_probabilities(predictions)
    shown = min(max_modes, order.shape[1], traj.shape[1])
    sel = order[:, :shown]
    xy = traj[np.arange(A)[:, None], sel]  # (A, shown, T, 2)
    if predictions.current_xy is not None:
        start = np.broadcast_to(np.asarray(predictions.current_xy)[:, None, None, :], (A, shown, 1, 2))
        xy = np.concatenate([start.astype(xy.dtype, copy=False), xy], axis=2)
    pts = np.empty(xy.shape[:-1] + (3,), np.float64)
    pts[..., :2] = xy
    pts[..., 2] = height_m
    names = [f"{predictions.branch}/mode_{rank}" for rank in range(shown)]
    shown_probs = probs[:, :shown]
    # per-strip numpy scalar calls cost ~10 us each on a slow core: one array op for all strips
    drawn = (shown_probs > 0.0).tolist()
    alphas = probability_alpha(shown_probs).tolist()
    widths = probability_width_scale(shown_probs).tolist()
    strips = []
    for k in range(A):
        c = int(predictions.class_ids[k])
        r, g, b = CLASS_COLORS[AGENT_CLASSES[c] if 0 <= c < len(AGENT_CLASSES) else "unknown"]
        mid = marker_id(predictions.track_ids[k])
        pk = pts[k]
        for rank in range(shown):
            if drawn[k][rank]:
                strips.append(LineStrip(ns=names[rank], marker_id=mid, points_xyz_m=pk[rank],
                                        rgba=(r, g, b, alphas[k][rank]), width_scale=widths[k][rank]))
    return strips


def text_labels(predictions: Predictions, height_m: float, above_m: float = 2.0) -> list[TextLabel]:
    """One label per agent at its current position, ``above_m`` over the strips: ``"<track id>
    <class> <top probability>"`` (e.g. ``"17 car 0.62"``); white, ns ``<branch>/label``."""
    if predictions.num_agents == 0 or predictions.current_xy is None:
        return []
    _, probs = _order_and_probabilities(predictions)
    xy = np.asarray(predictions.current_xy, dtype=np.float64)
    out = []
    for k in range(predictions.num_agents):
        c = int(predictions.class_ids[k])
        name = AGENT_CLASSES[c] if 0 <= c < len(AGENT_CLASSES) else "unknown"
        out.append(TextLabel(ns=f"{predictions.branch}/label", marker_id=marker_id(predictions.track_ids[k]),
                             position_xyz_m=(float(xy[k, 0]), float(xy[k, 1]), float(height_m + above_m)),
                             text=f"{int(predictions.track_ids[k])} {name} {probs[k, 0]:.2f}",
                             rgba=(1.0, 1.0, 1.0, 1.0)))
    return out
