"""Vehicles on the lane graph: their state, routes (concatenated lanes) and the lane under them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from crossmodal_ros.sim.paths import Path

EGO_REAR_AXLE_TO_CENTRE_M = 1.35
EGO_EXTENT_M = (4.6, 1.9, 1.55)
#: Weight of each turn when a vehicle's turn intent is drawn (and when a lane lacks it).
TURN_WEIGHTS = {"straight": 1.0, "left": 1.0, "right": 1.0}


def route_path(lanes: list[Path]) -> tuple[Path, list[float]]:
    """Exact concatenation (no resampling) and the start arc length of every lane."""
    pts = [lanes[0].xy_m]
    starts = [0.0]
    for p in lanes[1:]:
        starts.append(starts[-1] + lanes[len(starts) - 1].length_m)
        pts.append(p.xy_m[1:])
    xy = np.concatenate(pts, axis=0)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    d = np.gradient(xy, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    curv = np.gradient(heading) / np.maximum(np.gradient(s), 1e-6)
    if len(curv) >= 5:
        curv = np.convolve(np.pad(curv, 2, mode="edge"), np.ones(5) / 5.0, mode="valid")
    # recompute starts from the actual cumulative length so joints are exact
    starts_exact = [0.0]
    idx = 0
    for p in lanes[:-1]:
        idx += len(p.xy_m) - 1
        starts_exact.append(float(s[idx]))
    return Path(xy, s, heading, curv), starts_exact



@dataclass
class Vehicle:
    agent_id: int
    cls: str
    extent_m: np.ndarray  # (3,) l, w, h
    route: list[int]
    path: Path
    lane_starts_m: list[float]
    s_m: float
    speed_mps: float
    desired_speed_mps: float
    lateral_m: float = 0.0
    headway_s: float = 1.4
    min_gap_m: float = 2.0
    stop_done: set = field(default_factory=set)
    stop_timer_s: float = 0.0
    accel_mps2: float = 0.0
    entered_s: float | None = None
    is_ego: bool = False
    alive: bool = True
    lc_target: int | None = None  # lane index of a signalled, not yet started lane change
    lc_pending_s: float = 0.0  # indicator time left before the lane change starts
    lc_lat0_m: float = 0.0  # lateral offset from the new lane at the start of the manoeuvre
    lc_elapsed_s: float = 0.0
    lc_duration_s: float = 0.0  # 0: no manoeuvre in progress
    indicator: int = 0  # +1 left, -1 right, 0 off
    indicator_since_s: float = 0.0
    intent: str | None = None  # turn wanted at the junction: "straight", "left" or "right"



def lane_index(v: Vehicle) -> int:
    """Index in ``v.route`` of the lane under the vehicle centre."""
    idx = 0
    for i, s0 in enumerate(v.lane_starts_m):
        if v.s_m >= s0:
            idx = i
    return idx

