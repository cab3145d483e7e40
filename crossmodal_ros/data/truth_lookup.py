"""Score predictions against a recording's ``ground_truth.npz``: the track -> true future lookup of
the run summaries (``crossmodal-predict-bag``, the demo) and ``av2-score``.

A thin view of ``data.ground_truth.GroundTruth``: the same association rule and interpolation
as the training targets and ``crossmodal-eval`` (there is no second rule).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from crossmodal_ros.data.ground_truth import GroundTruth


class TruthLookup:
    """``future(track_id, stamp_ns)`` -> (steps, 2) true positions in odom at stamp + i*dt_s
    (i = 1..steps) of the agent the tracker's ``track_id`` followed at ``stamp_ns``; None when
    the track was not associated or any of those positions is unknown (the future leaves the
    recording or the agent's life)."""

    def __init__(self, path: str | Path | GroundTruth, steps: int = 10, dt_s: float = 0.4):
        self.gt = path if isinstance(path, GroundTruth) else GroundTruth.load(path)
        self.steps, self.dt_s = steps, dt_s

    def agent_of(self, track_id: int, stamp_ns: int) -> int | None:
        agent = self.gt.agent_for_track(int(track_id), int(stamp_ns))
        return None if agent < 0 else agent

    def class_of(self, track_id: int, stamp_ns: int) -> int:
        """Class id of the associated ground-truth agent, -1 when none."""
        agent = self.agent_of(track_id, stamp_ns)
        return -1 if agent is None else self.gt.class_of(agent)

    def position_now(self, track_id: int, stamp_ns: int) -> np.ndarray | None:
        """True odom position (2,) of the associated agent at ``stamp_ns``, or None."""
        agent = self.agent_of(track_id, stamp_ns)
        if agent is None:
            return None
        xy, ok = self.gt.agent_xy_at(agent, np.array([int(stamp_ns)], np.int64))
        return xy[0] if ok[0] else None

    def __call__(self, track_id: int, stamp_ns: int) -> np.ndarray | None:
        xy, ok, agent = self.gt.future_in_odom(track_id, stamp_ns, self.steps, self.dt_s)
        if agent < 0 or not ok.all():
            return None
        return xy
