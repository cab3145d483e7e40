"""Simulator ground truth (``ground_truth.npz`` beside a recording) and training targets.

The sidecar holds, in the odometry frame at 10 Hz, one row per (stamp, agent):
``stamp_ns, agent_id, class_id, x_m, y_m, yaw_rad, vx_mps, vy_mps, length_m, width_m,
height_m``; the tracker association ``assoc_stamp_ns, assoc_track_id, assoc_agent_id`` (which
ground-truth agent a track id followed at each stamp); and the ego path
``ego_stamp_ns, ego_x_m, ego_y_m, ego_yaw_rad``.

The one association rule of the project (training targets, ``crossmodal-eval``, the
``crossmodal-predict-bag`` and demo summaries, ``av2-score``): the future of a track at a stamp
is the *true* path of the agent the track followed at that stamp (the association row of that
track nearest in time, within ``assoc_tolerance_s``), sampled at ``stamp + (j + 1) dt``
(j < T_pred), linearly interpolated between ground-truth samples at most ``max_gap_s`` apart.
``future_in_odom`` gives it in the odometry frame; ``future_targets`` in a window's frame (ego
frame at the first observed step). Samples past the end of the recording or of the agent's
life are invalid.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from crossmodal_ros.core.geometry import invert_se2, transform_points_2d
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import Window

LOG = logging.getLogger(__name__)


class GroundTruth:
    """Random access to a recording's ground truth; see the module docstring."""

    def __init__(self, arrays: dict[str, np.ndarray], assoc_tolerance_s: float = 0.05, max_gap_s: float = 0.15):
        self.assoc_tolerance_ns = int(assoc_tolerance_s * NS_PER_S)
        self.max_gap_ns = int(max_gap_s * NS_PER_S)
        stamp = np.asarray(arrays["stamp_ns"], dtype=np.int64)
        agent = np.asarray(arrays["agent_id"], dtype=np.int64)
        order = np.lexsort((stamp, agent))
        self._agent = agent[order]
        self._stamp = stamp[order]
        self._x = np.asarray(arrays["x_m"], dtype=np.float64)[order]
        self._y = np.asarray(arrays["y_m"], dtype=np.float64)[order]
        ids, starts = np.unique(self._agent, return_index=True)
        ends = np.append(starts[1:], len(self._agent))
        self._span = {int(i): (int(s), int(e)) for i, s, e in zip(ids, starts, ends)}
        a_stamp = np.asarray(arrays.get("assoc_stamp_ns", np.zeros(0)), dtype=np.int64)
        a_track = np.asarray(arrays.get("assoc_track_id", np.zeros(0)), dtype=np.int64)
        a_agent = np.asarray(arrays.get("assoc_agent_id", np.zeros(0)), dtype=np.int64)
        order = np.lexsort((a_stamp, a_track))
        self._a_track, self._a_stamp, self._a_agent = a_track[order], a_stamp[order], a_agent[order]
        self._class = {}
        if "class_id" in arrays:
            cls = np.asarray(arrays["class_id"], dtype=np.int64)
            self._class = {int(a): int(c) for a, c in zip(agent, cls)}
        e_stamp = np.asarray(arrays.get("ego_stamp_ns", np.zeros(0)), dtype=np.int64)
        e_order = np.argsort(e_stamp, kind="stable")
        self._ego_stamp = e_stamp[e_order]
        self._ego = np.column_stack([np.asarray(arrays.get(k, np.zeros(0)), dtype=np.float64)[e_order]
                                     for k in ("ego_x_m", "ego_y_m", "ego_yaw_rad")]) if len(e_stamp) else np.zeros((0, 3))

    @staticmethod
    def load(path: str | Path, **kwargs) -> "GroundTruth":
        with np.load(path) as data:
            return GroundTruth({k: data[k] for k in data.files}, **kwargs)

    def agent_for_track(self, track_id: int, stamp_ns: int) -> int:
        """Ground-truth agent id that ``track_id`` followed at ``stamp_ns`` (nearest association
        within tolerance), or -1."""
        lo = np.searchsorted(self._a_track, track_id, side="left")
        hi = np.searchsorted(self._a_track, track_id, side="right")
        if lo == hi:
            return -1
        stamps = self._a_stamp[lo:hi]
        i = int(np.searchsorted(stamps, stamp_ns))
        best, best_d = -1, self.assoc_tolerance_ns + 1
        for j in (i - 1, i):
            if 0 <= j < len(stamps):
                d = abs(int(stamps[j]) - int(stamp_ns))
                if d < best_d:
                    best, best_d = lo + j, d
        return int(self._a_agent[best]) if best >= 0 else -1

    def agent_xy_at(self, agent_id: int, stamps_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Odom-frame position (T, 2) of an agent at ``stamps_ns`` (T,) and validity (T,)."""
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        out = np.zeros((len(stamps), 2))
        valid = np.zeros(len(stamps), bool)
        span = self._span.get(int(agent_id))
        if span is None:
            return out, valid
        s, e = span
        ts = self._stamp[s:e]
        j = np.searchsorted(ts, stamps, side="left")
        exact = (j < len(ts)) & (ts[np.minimum(j, len(ts) - 1)] == stamps)
        lo = np.clip(j - 1, 0, len(ts) - 1)
        hi = np.clip(j, 0, len(ts) - 1)
        inside = (j > 0) & (j < len(ts))
        gap_ok = inside & ((ts[hi] - ts[lo]) <= self.max_gap_ns)
        denom = np.maximum(ts[hi] - ts[lo], 1)
        a = np.where(gap_ok, (stamps - ts[lo]) / denom, 0.0)
        x = self._x[s:e]
        y = self._y[s:e]
        out[:, 0] = (1 - a) * x[lo] + a * x[hi]
        out[:, 1] = (1 - a) * y[lo] + a * y[hi]
        ex = np.minimum(j, len(ts) - 1)
        out[exact] = np.column_stack([x[ex], y[ex]])[exact]
        valid = exact | gap_ok
        return out, valid

    def class_of(self, agent_id: int) -> int:
        """Class id (``AGENT_CLASSES`` index) of a ground-truth agent, -1 when unknown."""
        return self._class.get(int(agent_id), -1)

    def future_in_odom(self, track_id: int, stamp_ns: int, steps: int, dt_s: float
                       ) -> tuple[np.ndarray, np.ndarray, int]:
        """The association rule (module docstring) for one track: ``(xy (steps, 2) odom metres,
        valid (steps,) bool, agent id or -1)`` at ``stamp + (j + 1) dt_s``."""
        agent = self.agent_for_track(int(track_id), int(stamp_ns))
        if agent < 0:
            return np.zeros((steps, 2)), np.zeros(steps, bool), -1
        dt_ns = int(round(dt_s * NS_PER_S))
        xy, ok = self.agent_xy_at(agent, int(stamp_ns) + dt_ns * np.arange(1, steps + 1, dtype=np.int64))
        return xy, ok, agent

    def ego_pose_at(self, stamp_ns: int) -> np.ndarray | None:
        """(x, y, yaw) of the ego in odom at ``stamp_ns`` (a logged sample within ``max_gap_s`` /
        2, the nearest one), or None."""
        if self._ego_stamp.size == 0:
            return None
        i = int(np.searchsorted(self._ego_stamp, stamp_ns))
        near = [j for j in (i - 1, i) if 0 <= j < len(self._ego_stamp)]
        j = min(near, key=lambda j: abs(int(self._ego_stamp[j]) - int(stamp_ns)))
        if abs(int(self._ego_stamp[j]) - int(stamp_ns)) > self.max_gap_ns // 2:
            return None
        return self._ego[j].copy()


def future_targets(gt: GroundTruth, window: Window, predicted_steps: int,
                   track_ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Targets of a window: ``future_xy_m`` (K, T_pred, 2) window-frame metres, ``future_valid``
    (K, T_pred) bool and ``agent_ids`` (K,) (-1 where the track had no association)."""
    ids = window.agents.track_ids if track_ids is None else np.asarray(track_ids)
    k = len(ids)
    T_window_from_odom = invert_se2(np.asarray(window.T_odom_from_window, dtype=np.float64))
    fut = np.zeros((k, predicted_steps, 2), np.float32)
    valid = np.zeros((k, predicted_steps), bool)
    agents = np.full(k, -1, np.int64)
    for i, tid in enumerate(ids):
        xy, ok, agents[i] = gt.future_in_odom(int(tid), window.stamp_ns, predicted_steps, window.dt_s)
        if agents[i] < 0:
            continue
        fut[i] = transform_points_2d(T_window_from_odom, xy)
        valid[i] = ok
    return fut, valid, agents
