"""One association rule: the run summaries' TruthLookup and the training targets agree."""

import numpy as np

from crossmodal_ros.core.types import AgentHistory, Window
from crossmodal_ros.data.ground_truth import GroundTruth, future_targets
from crossmodal_ros.data.truth_lookup import TruthLookup

NS = 1_000_000_000
T0 = 1_000 * NS


def arrays():
    """Agent 5 moves at 2 m/s along x for 10 s (10 Hz); track 40 follows it, associated at stamps
    10 ms off the 10 Hz grid (as a tracker stamping on its own clock would)."""
    stamps = T0 + np.arange(100) * NS // 10
    t = (stamps - T0) / NS
    n = len(stamps)
    return {"stamp_ns": stamps, "agent_id": np.full(n, 5), "class_id": np.full(n, 3), "x_m": 2.0 * t,
            "y_m": np.zeros(n), "assoc_stamp_ns": stamps + 10_000_000, "assoc_track_id": np.full(n, 40),
            "assoc_agent_id": np.full(n, 5), "ego_stamp_ns": stamps, "ego_x_m": t, "ego_y_m": np.zeros(n),
            "ego_yaw_rad": np.full(n, 0.5)}


def test_lookup_and_training_targets_give_the_same_future():
    gt = GroundTruth(arrays())
    lookup = TruthLookup(gt, steps=10, dt_s=0.4)
    stamp = T0 + 2 * NS
    fut = lookup(40, stamp)
    np.testing.assert_allclose(fut[:, 0], 2.0 * (2.0 + 0.4 * np.arange(1, 11)))
    agents = AgentHistory(track_ids=np.array([40]), class_ids=np.array([3]), past_xy_m=np.zeros((1, 5, 2)),
                          past_yaw_rad=np.zeros((1, 5)), past_valid=np.ones((1, 5), bool), extent_m=np.ones((1, 3)),
                          z_m=np.zeros(1), neighbor_idx=-np.ones((1, 1), np.int64))
    window = Window(stamp_ns=stamp, step_stamps_ns=np.arange(5), dt_s=0.4, odom_frame_id="odom",
                    T_odom_from_window=np.eye(3), ego_xyyaw_in_window=np.zeros((5, 3)), agents=agents, clouds=(),
                    images=(), labels=(), T_ego_from_lidar=np.eye(4), camera=None)
    targets, valid, agent_ids = future_targets(gt, window, 10)
    np.testing.assert_allclose(targets[0], fut, atol=1e-5)
    assert valid.all() and agent_ids.tolist() == [5]
    assert lookup.class_of(40, stamp) == 3


def test_a_future_past_the_end_is_none_and_an_unknown_track_too():
    lookup = TruthLookup(GroundTruth(arrays()), steps=10, dt_s=0.4)
    assert lookup(40, T0 + 7 * NS) is None  # 7 + 4 s > 9.9 s of ground truth
    assert lookup(41, T0 + 2 * NS) is None


def test_ego_pose_at_the_nearest_logged_sample():
    gt = GroundTruth(arrays())
    np.testing.assert_allclose(gt.ego_pose_at(T0 + 2 * NS + 20_000_000), [2.0, 0.0, 0.5])
    assert gt.ego_pose_at(T0 + 20 * NS) is None
