"""Lane-following baseline (``lane_following``): what Autoware's ``map_based_prediction`` does with a
lanelet map, on the simulator's lane graph (``core.lane_graph``). Evaluation only, synthetic data
only: it knows the map the agents drive on and the model does not, so it is a reference, not a
fair rival.

Per agent (positions in the graph's frame, metres):

1. Current position and velocity at the window's last step: from ``kinematics`` when given (the
   evaluation passes the ``kalman_cv`` filter's estimate, as Autoware takes the tracker's filtered
   velocity), else from the last two valid observed positions (as constant velocity).
2. Match: pedestrians to walk paths (crosswalks, walkways), everyone else to lanes. Candidate
   = the nearest point of every path's polylines with lateral distance below
   ``max_lateral_m`` and heading difference below ``max_heading_rad``; the path with the
   smallest ``distance + heading_weight_m_per_rad * heading difference`` is the matched one.
3. Paths: from the matched point along the path and every chain of successors long enough to
   cover the horizon at the current speed, one path per reachable branch, at most ``max_paths``,
   the straightest first (smallest total heading change). Positions at the current speed; the
   agent's lateral offset from the centre line fades out linearly over ``offset_decay_s``.
4. Fallback: constant velocity when nothing matches, or the agent is slower than
   ``min_speed_mps`` (a standing agent has no heading to match).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.geometry import invert_se2, wrap_angle
from crossmodal_ros.core.kalman_cv import kalman_cv_state
from crossmodal_ros.core.kalman_noise import CvNoiseByClass, load_kalman_noise
from crossmodal_ros.core.lane_graph import GraphPath, LaneGraph
from crossmodal_ros.core.predictor import current_positions, to_output_frame
from crossmodal_ros.core.types import CLASS_ID, Predictions, Window

LANE_FOLLOWING = "lane_following"


@dataclass(frozen=True)
class LaneFollowingConfig:
    max_lateral_m: float = 2.5
    max_lateral_walk_m: float = 3.0
    max_heading_rad: float = 0.79  # 45 degrees
    heading_weight_m_per_rad: float = 2.0
    min_speed_mps: float = 0.5
    offset_decay_s: float = 2.0
    max_paths: int = 20


@dataclass(frozen=True)
class _Segments:
    """Every segment of a network's paths, flattened: start (S, 2), direction (S, 2) unit,
    length (S,), path id (S,), arc length of the segment start along its path (S,)."""

    start: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    path_id: np.ndarray
    s0: np.ndarray

    @staticmethod
    def of(paths: dict[int, GraphPath]) -> _Segments:
        starts, dirs, lens, ids, s0s = [], [], [], [], []
        for pid, p in paths.items():
            d = np.diff(p.points_m, axis=0)
            ln = np.linalg.norm(d, axis=1)
            keep = ln > 1e-9
            starts.append(p.points_m[:-1][keep])
            dirs.append(d[keep] / ln[keep, None])
            lens.append(ln[keep])
            ids.append(np.full(int(keep.sum()), pid))
            s0s.append(np.concatenate([[0.0], np.cumsum(ln)[:-1]])[keep])
        if not starts:
            z = np.zeros((0, 2))
            return _Segments(z, z, np.zeros(0), np.zeros(0, np.int64), np.zeros(0))
        return _Segments(np.concatenate(starts), np.concatenate(dirs), np.concatenate(lens),
                         np.concatenate(ids).astype(np.int64), np.concatenate(s0s))


def _polyline_at(points: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (len(s), 2) and unit left normals at arc lengths ``s`` along ``points``; beyond the
    end the last segment is extended."""
    d = np.diff(points, axis=0)
    ln = np.linalg.norm(d, axis=1)
    keep = ln > 1e-9
    pts = np.vstack([points[:-1][keep], points[-1:]])
    d, ln = d[keep], ln[keep]
    cum = np.concatenate([[0.0], np.cumsum(ln)])
    seg = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(ln) - 1)
    unit = d[seg] / ln[seg, None]
    pos = pts[seg] + unit * (s - cum[seg])[:, None]
    return pos, np.column_stack([-unit[:, 1], unit[:, 0]])


def _branches(paths: dict[int, GraphPath], first: int, need_m: float, max_paths: int) -> list[list[int]]:
    """Chains of path ids from ``first`` whose length (after ``first``) covers ``need_m``, one per
    reachable branch (a dead end or a revisit ends a chain), at most ``max_paths``."""
    out: list[list[int]] = []
    stack = [([first], need_m)]
    while stack and len(out) < max_paths:
        chain, left = stack.pop()
        nxt = [s for s in paths[chain[-1]].successors if s in paths and s not in chain]
        if left <= 0 or not nxt:
            out.append(chain)
            continue
        for s in reversed(nxt):
            length = float(np.linalg.norm(np.diff(paths[s].points_m, axis=0), axis=1).sum())
            stack.append((chain + [s], left - length))
    return out


def _agent_paths(graph_paths: dict[int, GraphPath], segs: _Segments, pos: np.ndarray, vel: np.ndarray,
                 times_s: np.ndarray, max_lateral_m: float, cfg: LaneFollowingConfig, max_paths: int
                 ) -> np.ndarray | None:
    """(P, T, 2) lane-following paths of one agent, or None when it matches no path."""
    speed = float(np.linalg.norm(vel))
    if speed < cfg.min_speed_mps or segs.length.size == 0:
        return None
    heading = float(np.arctan2(vel[1], vel[0]))
    rel = pos[None] - segs.start
    along = np.clip((rel * segs.direction).sum(1), 0.0, segs.length)
    foot = segs.start + segs.direction * along[:, None]
    dist = np.linalg.norm(pos[None] - foot, axis=1)
    dh = np.abs(wrap_angle(np.arctan2(segs.direction[:, 1], segs.direction[:, 0]) - heading))
    ok = (dist <= max_lateral_m) & (dh <= cfg.max_heading_rad)
    if not ok.any():
        return None
    cost = np.where(ok, dist + cfg.heading_weight_m_per_rad * dh, np.inf)
    best = int(np.argmin(cost))
    pid, s_start = int(segs.path_id[best]), float(segs.s0[best] + along[best])
    d = segs.direction[best]
    offset = float(d[0] * rel[best, 1] - d[1] * rel[best, 0])  # signed, left positive
    travel = speed * times_s
    fade = np.clip(1.0 - times_s / cfg.offset_decay_s, 0.0, 1.0) if cfg.offset_decay_s > 0 else np.zeros_like(times_s)
    first_len = float(np.linalg.norm(np.diff(graph_paths[pid].points_m, axis=0), axis=1).sum())
    out = []
    for chain in _branches(graph_paths, pid, float(travel[-1]) - (first_len - s_start), max_paths):
        pts = np.vstack([graph_paths[chain[0]].points_m] + [graph_paths[c].points_m[1:] for c in chain[1:]])
        centre, normal = _polyline_at(pts, s_start + travel)
        out.append(centre + normal * (offset * fade)[:, None])
    paths = np.stack(out)
    step = np.diff(np.concatenate([np.broadcast_to(pos, (len(paths), 1, 2)), paths], axis=1), axis=1)
    turn = np.abs(wrap_angle(np.diff(np.arctan2(step[..., 1], step[..., 0]), axis=1))).sum(axis=1)
    return paths[np.argsort(turn, kind="stable")]


def lane_following_paths(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                         steps: int, graph: LaneGraph, max_paths: int | None = None,
                         config: LaneFollowingConfig = LaneFollowingConfig(),
                         kinematics: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``past_xy`` (A, T_obs, 2) in the frame of ``graph`` -> ``(paths (A, P, steps, 2) float64,
    matched (A,) bool)``; step j at ``(j + 1) dt_s`` after the window's last step. Agents with
    fewer than P paths have NaN rows beyond theirs; unmatched agents get constant velocity as
    their single path. ``kinematics``: optional (position (A, 2), velocity (A, 2)) at the last
    step; unmatched agents then move at that velocity too."""
    max_paths = int(max_paths or config.max_paths)
    cv = constant_velocity_forecast(past_xy, past_valid, dt_s, steps).astype(np.float64)  # (A, 1, T, 2)
    a = cv.shape[0]
    times = (np.arange(steps) + 1) * dt_s
    vel = (cv[:, 0, 1] - cv[:, 0, 0]) / dt_s if steps > 1 else np.zeros((a, 2))
    pos = cv[:, 0, 0] - vel * dt_s
    if kinematics is not None:
        pos, vel = (np.asarray(k, dtype=np.float64) for k in kinematics)
        cv = (pos[:, None, None, :] + vel[:, None, None, :] * times[None, None, :, None]).astype(np.float64)
    lanes, walks = _Segments.of(graph.lanes), _Segments.of(graph.walk_paths)
    found: list[np.ndarray] = []
    matched = np.zeros(a, bool)
    for i in range(a):
        if not np.isfinite(pos[i]).all():
            found.append(cv[i])
            continue
        walker = int(class_ids[i]) == CLASS_ID["pedestrian"]
        net, segs = (graph.walk_paths, walks) if walker else (graph.lanes, lanes)
        paths = _agent_paths(net, segs, pos[i], vel[i], times, config.max_lateral_walk_m if walker else config.max_lateral_m,
                             config, max_paths)
        matched[i] = paths is not None
        found.append(paths if paths is not None else cv[i])
    p = max([len(f) for f in found], default=1)
    out = np.full((a, p, steps, 2), np.nan)
    for i, f in enumerate(found):
        out[i, : len(f)] = f
    return out, matched


class LaneFollowingPredictor:
    """``lane_following`` as a ``Predictor`` over one recording's lane graph (in the odometry
    frame): for offline evaluation of recorded runs, never the node's default."""

    def __init__(self, graph: LaneGraph, predicted_steps: int = 10, max_paths: int = 6,
                 config: LaneFollowingConfig = LaneFollowingConfig(), noise: CvNoiseByClass | None = None):
        self.graph, self.predicted_steps, self.max_paths, self.config = graph, predicted_steps, max_paths, config
        self.noise = noise if noise is not None else load_kalman_noise().kalman_cv

    def backend_name(self, branch: str) -> str:
        return LANE_FOLLOWING

    def step(self, window: Window, branch: str) -> Predictions:
        t0 = time.perf_counter()
        a = window.agents
        local = self.graph.transformed(invert_se2(np.asarray(window.T_odom_from_window, dtype=np.float64)), "window")
        kin = kalman_cv_state(a.past_xy_m, a.past_valid, a.class_ids, window.dt_s, self.noise)
        paths, _ = lane_following_paths(a.past_xy_m, a.past_valid, a.class_ids, window.dt_s, self.predicted_steps,
                                        local, self.max_paths, self.config, kin)
        real = np.isfinite(paths).all(axis=(2, 3))
        probs = (real / np.maximum(real.sum(axis=1, keepdims=True), 1)).astype(np.float32)
        return Predictions(
            stamp_ns=window.stamp_ns, frame_id=window.odom_frame_id, track_ids=a.track_ids,
            class_ids=a.class_ids, trajectories=to_output_frame(paths, window), scores=probs,
            branch=branch, backend=LANE_FOLLOWING, dt_s=window.dt_s, current_xy=current_positions(window),
            stage_ms={"network": (time.perf_counter() - t0) * 1e3},
        )
