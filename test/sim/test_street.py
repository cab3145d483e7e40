"""Simulator 2.0 street behaviour: occlusion in the tracker, lane changes signalled before
they start, lamps in the RGB image only, and the lane-graph sidecar."""

from __future__ import annotations

import json

import numpy as np

from crossmodal_ros.sim.agents import LANE_CHANGE_SIGNAL_S, Traffic
from crossmodal_ros.sim.boxes import LAMP_BRAKE, LAMP_LEFT, BoxSet
from crossmodal_ros.sim.camera_render import BRAKE_RGB, INDICATOR_RGB, paint_lamps
from crossmodal_ros.sim.lane_graph import lane_graph
from crossmodal_ros.sim.tracker import Tracker, visible_fraction
from crossmodal_ros.sim.world import build_world


def _states(xy, agent_ids, length=0.6, width=0.6, height=1.7):
    n = len(agent_ids)
    xy = np.asarray(xy, float).reshape(n, 2)
    return {"agent_id": np.asarray(agent_ids, np.int64), "class_id": np.full(n, 3, np.int64),
            "x_m": xy[:, 0], "y_m": xy[:, 1], "yaw_rad": np.zeros(n), "vx_mps": np.zeros(n), "vy_mps": np.zeros(n),
            "length_m": np.full(n, length), "width_m": np.full(n, width), "height_m": np.full(n, height)}


def _box(x, y, half, height, source_id=-1):
    return BoxSet(np.array([[x, y, height / 2]]), np.zeros(1), np.array([[half[0], half[1], height / 2]]),
                  np.zeros(1, np.uint8), np.zeros((1, 3)), np.ones(1), np.array([source_id]))


def test_agent_behind_a_wall_is_hidden_and_one_beside_it_visible():
    wall = _box(10.0, 0.0, (0.5, 3.0), 3.0)
    st = _states([[20.0, 0.0], [20.0, 10.0]], [1, 2])
    assert visible_fraction(np.zeros(2), st, wall).tolist() == [0.0, 1.0]


def test_partly_hidden_agent_and_low_occluders():
    # a 0.2 m post covers the centre line of sight only (the edge points pass beside it)
    post = _box(10.0, 0.0, (0.2, 0.1), 3.0)
    st = _states([[20.0, 0.0]], [1], length=2.0, width=2.0)
    assert visible_fraction(np.zeros(2), st, post).tolist() == [1.0 - 1.0 / 3.0]
    # a kerb-high box (< 60 % of the agent's height) hides nothing; an agent never hides itself
    low = _box(10.0, 0.0, (0.5, 3.0), 0.5)
    assert visible_fraction(np.zeros(2), st, low).tolist() == [1.0]
    itself = _box(20.0, 0.0, (1.0, 1.0), 1.7, source_id=1)
    assert visible_fraction(np.zeros(2), st, itself).tolist() == [1.0]


def test_tracker_loses_a_hidden_agent():
    wall = _box(10.0, 0.0, (0.5, 3.0), 3.0)
    tracker = Tracker(np.random.default_rng(0))
    st = _states([[20.0, 0.0], [20.0, 10.0]], [1, 2])
    seen = [set(tracker.update(st, np.zeros(2), wall).agent_id.tolist()) for _ in range(20)]
    assert all(1 not in s for s in seen)
    assert sum(2 in s for s in seen) >= 17


def test_lamps_painted_on_rear_face_and_signalled_corner():
    box = BoxSet(np.array([[0.0, 0.0, 0.75]]), np.zeros(1), np.array([[2.0, 0.9, 0.75]]), np.zeros(1, np.uint8),
                 np.zeros((1, 3)), np.ones(1), np.array([5]), np.array([LAMP_BRAKE | LAMP_LEFT], np.uint8))
    # points on the rear face: brake lamp (right), left indicator corner, body centre
    pts = np.array([[-2.0, -0.7, 0.75], [-2.0, 0.8, 0.75], [-2.0, 0.0, 0.75]])
    px = np.full((3, 3), 10.0, np.float32)
    paint_lamps(px, pts, np.zeros(3, np.int64), box)
    assert px[0].tolist() == BRAKE_RGB.tolist()
    assert px[1].tolist() == INDICATOR_RGB.tolist()
    assert px[2].tolist() == [10.0, 10.0, 10.0]


def test_lane_changes_are_signalled_first():
    rng = np.random.default_rng(3)
    world = build_world("straight", rng)
    while world.lanes_per_direction != 2:
        world = build_world("straight", rng)
    tr = Traffic(world, rng, {"car": 24})
    signalled_since: dict[int, float] = {}
    changes = []
    for _ in range(600):
        for v in tr.vehicles:
            if v.lc_target is not None:
                signalled_since.setdefault(v.agent_id, tr.time_s)
                assert v.indicator != 0
            if v.lc_duration_s > 0 and v.lc_elapsed_s == 0.0:
                changes.append(tr.time_s - signalled_since.pop(v.agent_id))
        tr.step(0.1)
    assert changes, "no lane change in 60 s of 24 cars on a two-lane road"
    assert min(changes) >= LANE_CHANGE_SIGNAL_S - 0.15


def test_lane_graph_format():
    world = build_world("four_way", np.random.default_rng(1))
    g = json.loads(json.dumps(lane_graph(world)))
    assert g["version"] == 1 and g["frame_id"] == "odom"
    ids = {ln["id"] for ln in g["lanes"]}
    assert ids == set(range(len(world.lanes)))
    assert all(set(ln["successors"]) <= ids for ln in g["lanes"])
    lane0 = g["lanes"][0]
    assert np.allclose(lane0["points_m"][0], world.lanes[0].path.xy_m[0], atol=1e-3)
    assert np.allclose(lane0["points_m"][-1], world.lanes[0].path.xy_m[-1], atol=1e-3)
    steps = np.linalg.norm(np.diff(np.array(lane0["points_m"]), axis=0), axis=1)
    assert steps.max() <= 1.0 + 1e-6
    walk_ids = {w["id"] for w in g["walk_paths"]}
    assert len(walk_ids) == 2 * len(world.walk_edges)
    assert {w["kind"] for w in g["walk_paths"]} == {"crosswalk", "walkway"}
    for w in g["walk_paths"]:  # successors start where the path ends
        for q in w["successors"]:
            start = g["walk_paths"][q]["points_m"][0]
            assert np.linalg.norm(np.subtract(start, w["points_m"][-1])) < 0.5


def test_intended_turn_picks_the_lane_and_the_connector():
    rng = np.random.default_rng(5)
    world = build_world("four_way", rng)
    while world.lanes_per_direction != 2:
        world = build_world("four_way", rng)
    tr = Traffic(world, np.random.default_rng(0), {})
    # an inbound lane whose successors go straight and right, beside one that also turns left
    right_lane = next(i for i, ln in enumerate(world.lanes) if ln.kind == "lane" and ln.successors and
                      {world.lanes[j].turn for j in ln.successors} == {"straight", "right"})
    left_lane = world.lanes[right_lane].adjacent[0]
    veh = tr._make_vehicle("car", right_lane, 10.0, 1.0)
    veh.intent = "left"
    assert tr._intent_lane(veh) == left_lane
    assert world.lanes[tr._choose_successor(left_lane, "left")].turn == "left"
    veh.intent = "right"
    assert tr._intent_lane(veh) is None
    assert world.lanes[tr._choose_successor(right_lane, "right")].turn == "right"
