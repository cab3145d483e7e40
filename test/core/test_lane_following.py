"""Lane following on a hand-made two-branch graph, with exact expected positions."""

import numpy as np

from crossmodal_ros.core.lane_following import (
    LaneFollowingConfig,
    LaneFollowingPredictor,
    lane_following_paths,
)
from crossmodal_ros.core.lane_graph import LaneGraph
from crossmodal_ros.core.types import CLASS_ID, AgentHistory, Window

DT = 0.4
STEPS = 10
GRAPH = LaneGraph.from_dict({
    "version": 1, "frame_id": "odom",
    "lanes": [
        {"id": 0, "points_m": [[0, 0], [5, 0], [10, 0]], "successors": [1, 2], "speed_limit_mps": 10.0},
        {"id": 1, "points_m": [[10, 0], [30, 0]], "successors": [], "speed_limit_mps": 10.0},
        {"id": 2, "points_m": [[10, 0], [10, 30]], "successors": [], "speed_limit_mps": 10.0},
    ],
    "walk_paths": [{"id": 0, "kind": "crosswalk", "points_m": [[0, 5], [0, 25]], "successors": []}],
})
NO_FADE = LaneFollowingConfig(offset_decay_s=0.0)
TRAVEL = 5.0 * DT * (np.arange(STEPS) + 1)  # 5 m/s


def track(last_xy, velocity, t_obs=5):
    t = (np.arange(t_obs) - (t_obs - 1)) * DT
    return (np.asarray(last_xy)[None] + np.asarray(velocity)[None] * t[:, None])[None]


def test_one_path_per_branch_straightest_first():
    paths, matched = lane_following_paths(track([5.0, 0.0], [5.0, 0.0]), np.ones((1, 5), bool),
                                          np.array([CLASS_ID["car"]]), DT, STEPS, GRAPH, config=NO_FADE)
    assert matched.tolist() == [True] and paths.shape == (1, 2, STEPS, 2)
    np.testing.assert_allclose(paths[0, 0], np.column_stack([5.0 + TRAVEL, np.zeros(STEPS)]), atol=1e-9)
    s = 5.0 + TRAVEL  # along lane 0 to x = 10, then up lane 2
    turn = np.column_stack([np.minimum(s, 10.0), np.maximum(s - 10.0, 0.0)])
    np.testing.assert_allclose(paths[0, 1], turn, atol=1e-9)


def test_max_paths_keeps_the_straightest():
    paths, _ = lane_following_paths(track([5.0, 0.0], [5.0, 0.0]), np.ones((1, 5), bool),
                                    np.array([CLASS_ID["car"]]), DT, STEPS, GRAPH, max_paths=1, config=NO_FADE)
    assert paths.shape[1] == 1 and paths[0, 0, -1, 1] == 0.0


def test_lateral_offset_fades_out():
    cfg = LaneFollowingConfig(offset_decay_s=2.0)
    paths, _ = lane_following_paths(track([5.0, 0.5], [5.0, 0.0]), np.ones((1, 5), bool),
                                    np.array([CLASS_ID["car"]]), DT, STEPS, GRAPH, config=cfg)
    times = DT * (np.arange(STEPS) + 1)
    np.testing.assert_allclose(paths[0, 0, :, 1], 0.5 * np.clip(1.0 - times / 2.0, 0.0, 1.0), atol=1e-9)


def test_wrong_heading_far_agent_and_standing_agent_fall_back_to_constant_velocity():
    xy = np.concatenate([track([5.0, 0.0], [-5.0, 0.0]),   # against the lane direction
                         track([5.0, 10.0], [5.0, 0.0]),   # 10 m off any lane
                         track([5.0, 0.0], [0.1, 0.0])])   # too slow to have a heading
    paths, matched = lane_following_paths(xy, np.ones((3, 5), bool), np.full(3, CLASS_ID["car"]), DT, STEPS, GRAPH)
    assert matched.tolist() == [False, False, False]
    np.testing.assert_allclose(paths[0, 0, -1], [5.0 - 5.0 * 4.0, 0.0], atol=1e-5)
    assert np.isnan(paths[:, 1:]).all()


def test_pedestrians_follow_walk_paths_not_lanes():
    paths, matched = lane_following_paths(track([0.5, 6.0], [0.0, 1.5]), np.ones((1, 5), bool),
                                          np.array([CLASS_ID["pedestrian"]]), DT, STEPS, GRAPH, config=NO_FADE)
    assert matched.tolist() == [True]
    np.testing.assert_allclose(paths[0, 0], np.column_stack([np.zeros(STEPS), 6.0 + 1.5 * DT * (np.arange(STEPS) + 1)]),
                               atol=1e-9)


def test_predictor_works_in_the_window_frame_and_publishes_in_odom():
    T = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # window origin at odom (2, 0)
    past = track([3.0, 0.0], [5.0, 0.0])  # = odom (5, 0)
    agents = AgentHistory(track_ids=np.array([1]), class_ids=np.array([CLASS_ID["car"]]), past_xy_m=past,
                          past_yaw_rad=np.zeros((1, 5)), past_valid=np.ones((1, 5), bool), extent_m=np.ones((1, 3)),
                          z_m=np.zeros(1), neighbor_idx=-np.ones((1, 1), np.int64))
    window = Window(stamp_ns=1, step_stamps_ns=np.arange(5), dt_s=DT, odom_frame_id="odom", T_odom_from_window=T,
                    ego_xyyaw_in_window=np.zeros((5, 3)), agents=agents, clouds=(), images=(), labels=(),
                    T_ego_from_lidar=np.eye(4), camera=None)
    pred = LaneFollowingPredictor(GRAPH, STEPS, max_paths=6, config=NO_FADE).step(window, "lidar")
    assert pred.backend == "lane_following" and pred.trajectories.shape == (1, 2, STEPS, 2)
    np.testing.assert_allclose(pred.trajectories[0, 0, -1], [25.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(pred.scores[0], [0.5, 0.5])
