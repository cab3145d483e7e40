"""Plausibility of the traffic: no overlaps, class speed/acceleration limits, pedestrians
only on walkways, behaviour shaped by the road (turns, stops)."""

from __future__ import annotations

import numpy as np
import pytest

from crossmodal_ros.core.types import AGENT_CLASSES, CLASS_ID
from crossmodal_ros.sim.agents import CLASS_SPECS, Traffic
from crossmodal_ros.sim.tracker import Tracker, TrackerConfig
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


def _line_of_parked_agents(n: int = 20) -> dict[str, np.ndarray]:
    return {"agent_id": np.arange(1, n + 1), "class_id": np.zeros(n, np.int64),
            "x_m": np.linspace(5, 50, n), "y_m": np.zeros(n), "yaw_rad": np.zeros(n),
            "vx_mps": np.zeros(n), "vy_mps": np.zeros(n), "length_m": np.full(n, 4.5),
            "width_m": np.full(n, 1.8), "height_m": np.full(n, 1.5)}


def test_tracker_noise_scale_multiplies_each_agents_noise_and_keeps_detections():
    states = _line_of_parked_agents()
    fixed = Tracker(np.random.default_rng(5))
    scaled = Tracker(np.random.default_rng(5), TrackerConfig(noise_scale_range=(0.05, 1.0)), scale_seed=11)
    for _ in range(20):
        a, b = fixed.update(states, np.zeros(2)), scaled.update(states, np.zeros(2))
        np.testing.assert_array_equal(a.track_id, b.track_id)  # same detections, ids and switches
        scale = np.array([scaled.noise_scale(int(i)) for i in b.agent_id])
        truth_x = states["x_m"][b.agent_id - 1]
        np.testing.assert_allclose(b.x_m - truth_x, scale * (a.x_m - truth_x), atol=1e-12)
        np.testing.assert_allclose(b.y_m, scale * a.y_m, atol=1e-12)
        np.testing.assert_array_equal(b.extent_m, a.extent_m)  # size noise is not scaled
    scales = np.array(list(scaled.noise_scale_of_agent.values()))
    assert scales.min() >= 0.05 and scales.max() <= 1.0 and scales.std() > 0.1


def test_tracker_noise_scale_is_fixed_per_agent_and_seed():
    config = TrackerConfig(noise_scale_range=(0.1, 2.0))
    a = Tracker(np.random.default_rng(0), config, scale_seed=3)
    b = Tracker(np.random.default_rng(99), config, scale_seed=3)
    c = Tracker(np.random.default_rng(0), config, scale_seed=4)
    assert [a.noise_scale(i) for i in range(5)] == [b.noise_scale(i) for i in range(5)]
    assert a.noise_scale(1) == a.noise_scale(1) and a.noise_scale(1) != a.noise_scale(2)
    assert a.noise_scale(1) != c.noise_scale(1)


def test_tracker_refuses_an_empty_noise_scale_range():
    with pytest.raises(ValueError, match="noise_scale_range"):
        Tracker(np.random.default_rng(0), TrackerConfig(noise_scale_range=(1.0, 0.5)))
