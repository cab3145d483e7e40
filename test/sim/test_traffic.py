"""Plausibility of the traffic: no overlaps, class speed/acceleration limits, pedestrians
only on walkways, behaviour shaped by the road (turns, stops)."""

from __future__ import annotations

import numpy as np
import pytest

from crossmodal_ros.core.types import AGENT_CLASSES, CLASS_ID
from crossmodal_ros.sim.agents import CLASS_SPECS, Traffic
from crossmodal_ros.sim.tracker import Tracker
from crossmodal_ros.sim.world import build_world

COUNTS = {"car": 14, "truck": 2, "bus": 1, "cyclist": 2, "pedestrian": 14}


def _rects(st):
    c, s = np.cos(st["yaw_rad"]), np.sin(st["yaw_rad"])
    hl, hw = st["length_m"] / 2, st["width_m"] / 2
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]])
    x = st["x_m"][:, None] + signs[:, 0] * hl[:, None] * c[:, None] - signs[:, 1] * hw[:, None] * s[:, None]
    y = st["y_m"][:, None] + signs[:, 0] * hl[:, None] * s[:, None] + signs[:, 1] * hw[:, None] * c[:, None]
    return np.stack([x, y], axis=-1)


def _overlap(a, b) -> bool:
    for poly in (a, b):
        for k in range(4):
            e = poly[(k + 1) % 4] - poly[k]
            n = np.array([-e[1], e[0]])
            pa, pb = a @ n, b @ n
            if pa.max() <= pb.min() or pb.max() <= pa.min():
                return False
    return True


def _simulate(layout, seed, seconds=20.0):
    rng = np.random.default_rng(seed)
    world = build_world(layout, rng)
    tr = Traffic(world, rng, COUNTS)
    frames = []
    for _ in range(int(seconds / 0.1)):
        frames.append(tr.agent_states())
        tr.step(0.1)
    return world, tr, frames


@pytest.fixture(scope="module", params=["straight", "four_way", pytest.param("curved", marks=pytest.mark.slow),
                                        pytest.param("t_junction", marks=pytest.mark.slow)])
def run(request):
    return (request.param,) + _simulate(request.param, seed=7)


def test_no_overlapping_agents(run):
    _, world, _, frames = run
    bad = 0
    for st in frames:
        rects = _rects(st)
        # shrink by 10 % so touching boxes and sub-step grazing are not counted
        centre = rects.mean(axis=1, keepdims=True)
        rects = centre + 0.9 * (rects - centre)
        xy = np.stack([st["x_m"], st["y_m"]], axis=1)
        for i in range(len(rects)):
            d = np.linalg.norm(xy - xy[i], axis=1)
            for j in np.nonzero((d < 15.0) & (np.arange(len(d)) > i))[0]:
                if _overlap(rects[i], rects[j]):
                    bad += 1
    assert bad == 0


def test_speed_and_acceleration_within_class_limits(run):
    _, _, _, frames = run
    prev = {}
    for st in frames:
        cur = {}
        for k, aid in enumerate(st["agent_id"]):
            cls = AGENT_CLASSES[st["class_id"][k]]
            spec = CLASS_SPECS[cls]
            v = np.hypot(st["vx_mps"][k], st["vy_mps"][k])
            assert v <= spec.max_speed_mps + 1e-6, cls
            cur[int(aid)] = (v, cls)
            if int(aid) in prev:
                a = (v - prev[int(aid)][0]) / 0.1
                assert -spec.max_decel_mps2 - 1e-6 <= a <= spec.max_accel_mps2 + 1e-6, (cls, a)
        prev = cur


def test_pedestrians_only_on_walkways(run):
    _, world, _, frames = run
    for st in frames:
        ped = st["class_id"] == CLASS_ID["pedestrian"]
        xy = np.stack([st["x_m"][ped], st["y_m"][ped]], axis=1)
        assert world.raster.walkable_at(xy).all()


def test_behaviour_depends_on_layout_and_agents(run):
    layout, world, tr, frames = run
    speeds = np.concatenate([np.hypot(st["vx_mps"], st["vy_mps"])[st["class_id"] != CLASS_ID["pedestrian"]] for st in frames])
    assert np.mean(speeds < 0.5) > 0.01, "vehicles stop (pedestrians, leaders, stop lines)"
    # heading changes: turns at junctions, bends on curved roads
    yaw = {}
    for st in frames:
        for aid, y, c in zip(st["agent_id"], st["yaw_rad"], st["class_id"]):
            if c != CLASS_ID["pedestrian"]:
                yaw.setdefault(int(aid), []).append(y)
    turned = sum(1 for ys in yaw.values() if np.ptp(np.unwrap(ys)) > 0.7)
    if layout in ("curved", "four_way", "t_junction"):
        # 20 s of t_junction traffic turn 0 to 5 vehicles depending on the seed (simulator 1.0
        # and 2.0 alike); the turn choice itself is tested in test_street.py
        assert turned >= 1


def test_deterministic_traffic():
    _, _, a = _simulate("t_junction", 3, seconds=3.0)
    _, _, b = _simulate("t_junction", 3, seconds=3.0)
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(a, b) for k in x)


def test_tracker_noise_misses_and_id_switches():
    rng = np.random.default_rng(0)
    n = 30
    states = {"agent_id": np.arange(1, n + 1), "class_id": np.zeros(n, np.int64),
              "x_m": np.linspace(0, 80, n), "y_m": np.zeros(n), "yaw_rad": np.zeros(n),
              "vx_mps": np.zeros(n), "vy_mps": np.zeros(n), "length_m": np.full(n, 4.5),
              "width_m": np.full(n, 1.8), "height_m": np.full(n, 1.5)}
    tr = Tracker(rng)
    ids_per_agent = {}
    counts = []
    for _ in range(300):
        out = tr.update(states, np.zeros(2))
        counts.append(len(out.track_id))
        assert np.all(np.hypot(states["x_m"][out.agent_id - 1], 0) <= 60.0)
        assert len(set(out.track_id.tolist())) == len(out.track_id)
        for t, a in zip(out.track_id, out.agent_id):
            ids_per_agent.setdefault(int(a), set()).add(int(t))
    in_range = int(np.sum(states["x_m"] <= 60.0))
    assert np.mean(counts) < in_range  # misses
    assert max(len(v) for v in ids_per_agent.values()) > 1  # identity switches
    assert np.median([len(v) for v in ids_per_agent.values()]) <= 3  # but ids mostly stable
