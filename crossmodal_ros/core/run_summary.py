"""The summary of a prediction run (predict-bag offline, or the demo over DDS).

Keys: ``cycles``, ``silent_cycles`` (tracks arrived but nothing was published),
``branch_timeline`` ([t_s, branch] at each change, t_s from bag start), ``failover_delay_s``
(last LiDAR message before a mute -> first non-lidar cycle), ``latency_ms``
(``core.percentiles``: p50_ms, p99_ms, max_ms, n),
``backends`` (cycles per backend) and ``metrics``: what ``metrics.run_scoring.score_runs``
made of the run against ground truth when the recording has one (the caller scores, with the
same metrics module and association rule as ``crossmodal-eval``; the core does not).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.muting import MuteWindow
from crossmodal_ros.core.percentiles import latency_summary_ms
from crossmodal_ros.core.stamps import NS_PER_S


@dataclass
class CycleRecord:
    """One cycle as observed: ``trajectories`` (A, K, T, 2) published modes in the output frame (may
    be None), ``probabilities`` (A, K) (None: equal), ``samples`` (A, N, T, 2) the model's raw
    draws when known, ``class_ids`` (A,) the tracker's classes, ``motion_only`` (A,) the agents the
    branch's own network did not serve (``Predictions.motion_only``; None: it served them all)."""

    stamp_ns: int
    branch: str
    backend: str
    latency_ms: float | None
    track_ids: np.ndarray | None = None
    trajectories: np.ndarray | None = None
    class_ids: np.ndarray | None = None
    probabilities: np.ndarray | None = None
    samples: np.ndarray | None = None
    motion_only: np.ndarray | None = None


def branch_timeline(cycles: list[CycleRecord], start_ns: int) -> list[list]:
    timeline, last = [], None
    for c in cycles:
        if c.branch != last:
            timeline.append([round((c.stamp_ns - start_ns) / NS_PER_S, 3), c.branch])
            last = c.branch
    return timeline


def failover_delays(cycles: list[CycleRecord], lidar_stamps_ns: list[int], mutes: list[MuteWindow],
                    lidar_topic: str, start_ns: int) -> list[float]:
    """For each mute of the LiDAR topic: seconds from the last LiDAR message before the mute to
    the first cycle not on the lidar branch."""
    delays = []
    lidar = np.sort(np.asarray(lidar_stamps_ns, dtype=np.int64))
    for m in mutes:
        if m.topic != lidar_topic:
            continue
        mute_start_ns = start_ns + int(m.start_s * NS_PER_S)
        before = lidar[lidar < mute_start_ns]
        if before.size == 0:
            continue
        last_lidar = int(before[-1])
        after = [c for c in cycles if c.stamp_ns > last_lidar and c.branch != "lidar"]
        if after:
            delays.append(round((after[0].stamp_ns - last_lidar) / NS_PER_S, 3))
    return delays


def summarize_run(cycles: list[CycleRecord], tracks_stamps_ns: list[int], lidar_stamps_ns: list[int],
                  mutes: list[MuteWindow], lidar_topic: str, start_ns: int, metrics: dict | None = None,
                  ) -> dict:
    """The run summary (see the module docstring). ``tracks_stamps_ns``: stamps of non-empty tracks
    messages that were delivered; a stamp with no cycle record is a silent cycle."""
    published = {c.stamp_ns for c in cycles}
    silent = sum(1 for t in tracks_stamps_ns if t not in published)
    delays = failover_delays(cycles, lidar_stamps_ns, mutes, lidar_topic, start_ns)
    return {
        "cycles": len(cycles),
        "silent_cycles": silent,
        "branch_timeline": branch_timeline(cycles, start_ns),
        "failover_delay_s": delays[0] if delays else None,
        "failover_delays_s": delays,
        "latency_ms": latency_summary_ms([c.latency_ms for c in cycles if c.latency_ms is not None]),
        "backends": dict(Counter(c.backend for c in cycles)),
        "metrics": metrics or {},
    }
