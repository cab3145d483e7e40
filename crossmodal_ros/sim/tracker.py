"""Noisy multi-object tracker model: turns exact agent states into published tracks.

Per frame and agent within ``max_range_m`` of the ego: detection with probability falling
with range (misses), Gaussian position / heading / size noise, track ids that persist while
the agent is seen, a new id after ``max_missed_frames`` consecutive misses, and occasional
identity switches (a new id for the same agent). Outputs are in ``odom``.

Occlusion: lines of sight from the ego to the centre and two lateral edge points of each agent
are tested against the footprints of the other boxes (agents and static boxes at least
``occluder_height_frac`` of the agent's height). The detection probability is scaled by the
visible fraction (a fully hidden agent is never detected, so its track is lost after
``max_missed_frames``), and the noise of a partly hidden agent grows by up to
``occluded_noise_gain``.

Noise level: ``noise_scale_range`` multiplies each agent's position and heading noise by its own
factor, drawn log-uniformly once per agent from a generator keyed by the scenario seed and the
agent id (not the tracker's stream, so detections and ids stay those of the fixed-noise run).
Real tracks range from annotation-clean (Argoverse 2 cuboids: 0.01-0.03 m mean second
difference per 0.4 s step for a parked agent, against 0.46 m here) to a noisy tracker's; a model
trained on one level learns one amount of smoothing. The default ``(1.0, 1.0)`` is the corpus-v2 tracker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.sim.boxes import BoxSet

#: Lateral sample points of the line-of-sight test, as fractions of the agent's half size.
SIGHT_OFFSETS = (-0.8, 0.0, 0.8)


def visible_fraction(eye_xy_m: np.ndarray, states: dict[str, np.ndarray], occluders: BoxSet,
                     height_frac: float = 0.6) -> np.ndarray:
    """(N,) fraction of the ``SIGHT_OFFSETS`` lines of sight from ``eye_xy_m`` to each agent of
    ``states`` (odom) that no occluder footprint crosses. An occluder is any box of
    ``occluders`` other than the agent itself (``source_id``) at least ``height_frac`` of the
    agent's height; 2D test, odom frame."""
    n = len(states["agent_id"])
    if n == 0 or occluders.count == 0:
        return np.ones(n)
    centre = np.stack([states["x_m"], states["y_m"]], axis=1)
    d = centre - eye_xy_m
    dist = np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-6)
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / dist
    half = 0.5 * np.maximum(states["length_m"], states["width_m"])[:, None]
    targets = centre[:, None, :] + np.asarray(SIGHT_OFFSETS)[None, :, None] * half[:, :, None] * normal[:, None, :]
    fp = occluders.footprint_corners()  # (M, 4, 2)
    a = fp
    b = np.roll(fp, -1, axis=1)
    r = (targets - eye_xy_m).reshape(-1, 2)  # (R, 2) ray vectors, R = N * S
    sv = (b - a).reshape(-1, 2)  # (E, 2) edge vectors, E = M * 4
    qp = a.reshape(-1, 2)[None, :, :] - eye_xy_m  # (1, E, 2)
    denom = r[:, None, 0] * sv[None, :, 1] - r[:, None, 1] * sv[None, :, 0]  # (R, E)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * sv[None, :, 1] - qp[..., 1] * sv[None, :, 0]) / denom
        u = (qp[..., 0] * r[:, None, 1] - qp[..., 1] * r[:, None, 0]) / denom
    crosses = (np.abs(denom) > 1e-12) & (t > 0.0) & (t < 1.0) & (u >= 0.0) & (u <= 1.0)
    crosses = crosses.reshape(len(r), -1, 4).any(axis=2)  # (R, M)
    heights = 2.0 * occluders.half_extent_m[:, 2]
    s = len(SIGHT_OFFSETS)
    agent_rows = np.repeat(np.arange(n), s)
    tall = heights[None, :] >= height_frac * np.asarray(states["height_m"])[agent_rows][:, None]
    other = occluders.source_id[None, :] != np.asarray(states["agent_id"])[agent_rows][:, None]
    blocked = (crosses & tall & other).any(axis=1).reshape(n, s)
    return 1.0 - blocked.mean(axis=1)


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
    occluder_height_frac: float = 0.6
    occluded_noise_gain: float = 1.5
    noise_scale_range: tuple[float, float] = (1.0, 1.0)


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
    def __init__(self, rng: np.random.Generator, config: TrackerConfig = TrackerConfig(), scale_seed: int = 0):
        lo, hi = (float(v) for v in config.noise_scale_range)
        if not 0.0 < lo <= hi:
            raise ValueError(f"noise_scale_range must satisfy 0 < low <= high, got {config.noise_scale_range}")
        self.rng = rng
        self.config = config
        self.scale_seed = int(scale_seed)
        self.noise_range = (lo, hi)
        self.noise_scale_of_agent: dict[int, float] = {}
        self.next_track_id = 1
        self.track_of_agent: dict[int, int] = {}
        self.missed: dict[int, int] = {}

    def noise_scale(self, agent_id: int) -> float:
        """The position / heading noise multiplier of ``agent_id`` (1.0 for the default range)."""
        lo, hi = self.noise_range
        if lo == hi:
            return lo
        scale = self.noise_scale_of_agent.get(agent_id)
        if scale is None:
            g = np.random.default_rng(np.random.SeedSequence(self.scale_seed, spawn_key=(int(agent_id),)))
            scale = float(np.exp(g.uniform(np.log(lo), np.log(hi))))
            self.noise_scale_of_agent[agent_id] = scale
        return scale

    def update(self, states: dict[str, np.ndarray], ego_xy_m: np.ndarray,
               occluders: BoxSet | None = None) -> TrackerOutput:
        """Tracks of this frame from the exact ``states`` seen from ``ego_xy_m`` (odom), with the
        lines of sight tested against ``occluders`` (None: no occlusion)."""
        cfg = self.config
        rng = self.rng
        n = len(states["agent_id"])
        dist = np.hypot(states["x_m"] - ego_xy_m[0], states["y_m"] - ego_xy_m[1])
        vis = (np.ones(n) if occluders is None
               else visible_fraction(np.asarray(ego_xy_m, float), states, occluders, cfg.occluder_height_frac))
        u = rng.random(n)
        p_det = cfg.detect_prob_near + (cfg.detect_prob_far - cfg.detect_prob_near) * np.clip(dist / cfg.max_range_m, 0, 1)
        p_det = p_det * vis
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
        nz = nz * (1.0 + cfg.occluded_noise_gain * (1.0 - vis[idx]))[:, None]
        if self.noise_range != (1.0, 1.0):
            scale = np.array([self.noise_scale(int(a)) for a in states["agent_id"][idx]], dtype=np.float64)
            nz[:, :3] *= scale[:, None]
        ext = np.stack([states["length_m"], states["width_m"], states["height_m"]], axis=1)[idx]
        return TrackerOutput(
            track_id=np.array(out_tid, dtype=np.int64),
            agent_id=states["agent_id"][idx].copy(),
            class_id=states["class_id"][idx].copy(),
            x_m=states["x_m"][idx] + cfg.position_noise_m * nz[:, 0],
            y_m=states["y_m"][idx] + cfg.position_noise_m * nz[:, 1],
            yaw_rad=wrap_angle(states["yaw_rad"][idx] + cfg.heading_noise_rad * nz[:, 2]),
            extent_m=ext * (1.0 + cfg.size_noise_frac * nz[:, 3:6]),
        )
