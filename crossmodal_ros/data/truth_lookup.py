"""Score predictions against a synthetic recording's ``ground_truth.npz`` via the tracker association."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from crossmodal_ros.core.stamps import NS_PER_S


class TruthLookup:
    """``future(track_id, stamp_ns)`` -> (steps, 2) true positions in odom at stamp + i*dt_s
    (i = 1..steps) of the agent the tracker's ``track_id`` followed at ``stamp_ns``; None when
    the track was not associated or the future leaves the recording."""

    def __init__(self, path: str | Path, steps: int = 10, dt_s: float = 0.4, tolerance_s: float = 0.02):
        gt = np.load(path)
        self.steps, self.dt_ns, self.tol_ns = steps, int(round(dt_s * NS_PER_S)), int(tolerance_s * NS_PER_S)
        self._assoc = {(int(t), int(k)): int(a) for t, k, a in
                       zip(gt["assoc_stamp_ns"], gt["assoc_track_id"], gt["assoc_agent_id"])}
        order = np.lexsort((gt["stamp_ns"], gt["agent_id"]))
        agents, stamps = gt["agent_id"][order], gt["stamp_ns"][order]
        xy = np.stack([gt["x_m"][order], gt["y_m"][order]], axis=1)
        self._agents: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        bounds = np.flatnonzero(np.diff(agents)) + 1
        for lo, hi in zip(np.r_[0, bounds], np.r_[bounds, len(agents)]):
            if hi > lo:
                self._agents[int(agents[lo])] = (stamps[lo:hi], xy[lo:hi])

    def agent_of(self, track_id: int, stamp_ns: int) -> int | None:
        return self._assoc.get((int(stamp_ns), int(track_id)))

    def __call__(self, track_id: int, stamp_ns: int) -> np.ndarray | None:
        agent = self.agent_of(track_id, stamp_ns)
        if agent is None or agent not in self._agents:
            return None
        stamps, xy = self._agents[agent]
        want = stamp_ns + self.dt_ns * np.arange(1, self.steps + 1)
        idx = np.clip(np.searchsorted(stamps, want), 0, len(stamps) - 1)
        lower = np.clip(idx - 1, 0, len(stamps) - 1)
        idx = np.where(np.abs(stamps[lower] - want) < np.abs(stamps[idx] - want), lower, idx)
        if np.any(np.abs(stamps[idx] - want) > self.tol_ns):
            return None
        return xy[idx]
