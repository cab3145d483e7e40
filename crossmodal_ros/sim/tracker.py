"""Noisy multi-object tracker model: turns exact agent states into published tracks.

Per frame and agent within ``max_range_m`` of the ego: detection with probability falling
with range (misses), Gaussian position / heading / size noise, track ids that persist while
the agent is seen, a new id after ``max_missed_frames`` consecutive misses, and occasional
identity switches (a new id for the same agent). Outputs are in ``odom``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrackerConfig:
    max_range_m: float = 60.0
    detect_prob_near: float = 0.97
    detect_prob_far: float = 0.8
    position_noise_m: float = 0.15
    heading_noise_rad: float = 0.04
    size_noise_frac: float = 0.03
    max_missed_frames: int = 4
    id_switch_prob: float = 0.003


@dataclass
class TrackerOutput:
    """One tracker output: arrays (N,) / (N, 3) in odom."""

    track_id: np.ndarray
    agent_id: np.ndarray
    class_id: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    extent_m: np.ndarray


class Tracker:
    def __init__(self, rng: np.random.Generator, config: TrackerConfig = TrackerConfig()):
        self.rng = rng
        self.config = config
        self.next_track_id = 1
        self.track_of_agent: dict[int, int] = {}
        self.missed: dict[int, int] = {}

    def update(self, states: dict[str, np.ndarray], ego_xy_m: np.ndarray) -> TrackerOutput:
        cfg = self.config
        rng = self.rng
        n = len(states["agent_id"])
        dist = np.hypot(states["x_m"] - ego_xy_m[0], states["y_m"] - ego_xy_m[1])
        u = rng.random(n)
        p_det = cfg.detect_prob_near + (cfg.detect_prob_far - cfg.detect_prob_near) * np.clip(dist / cfg.max_range_m, 0, 1)
        seen = (dist <= cfg.max_range_m) & (u < p_det)
        switch_u = rng.random(n)
        noise = rng.normal(0.0, 1.0, size=(n, 6))
        out_idx, out_tid = [], []
        for i in range(n):
            aid = int(states["agent_id"][i])
            if not seen[i]:
                if aid in self.track_of_agent:
                    self.missed[aid] = self.missed.get(aid, 0) + 1
                    if self.missed[aid] > cfg.max_missed_frames:
                        del self.track_of_agent[aid]
                        del self.missed[aid]
                continue
            if aid not in self.track_of_agent or switch_u[i] < cfg.id_switch_prob:
                self.track_of_agent[aid] = self.next_track_id
                self.next_track_id += 1
            self.missed[aid] = 0
            out_idx.append(i)
            out_tid.append(self.track_of_agent[aid])
        # forget agents that disappeared from the world
        alive = set(int(a) for a in states["agent_id"])
        for aid in [a for a in self.track_of_agent if a not in alive]:
            del self.track_of_agent[aid]
            self.missed.pop(aid, None)
        idx = np.array(out_idx, dtype=np.int64)
        nz = noise[idx] if len(idx) else np.zeros((0, 6))
        ext = np.stack([states["length_m"], states["width_m"], states["height_m"]], axis=1)[idx]
        return TrackerOutput(
            track_id=np.array(out_tid, dtype=np.int64),
            agent_id=states["agent_id"][idx].copy(),
            class_id=states["class_id"][idx].copy(),
            x_m=states["x_m"][idx] + cfg.position_noise_m * nz[:, 0],
            y_m=states["y_m"][idx] + cfg.position_noise_m * nz[:, 1],
            yaw_rad=np.angle(np.exp(1j * (states["yaw_rad"][idx] + cfg.heading_noise_rad * nz[:, 2]))),
            extent_m=ext * (1.0 + cfg.size_noise_frac * nz[:, 3:6]),
        )
