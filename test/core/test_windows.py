import numpy as np
import pytest

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.types import EgoPose, TrackedObjects
from crossmodal_ros.core.windows import InputPipeline, nearest_neighbors

DT = NS // 10


def tracks(t_ns, ids, xy, frame="odom"):
    n = len(ids)
    return TrackedObjects(t_ns, frame, np.asarray(ids, np.int64), np.zeros(n, np.int64), np.asarray(xy, float).reshape(n, 2),
                          np.zeros(n), np.zeros(n), np.tile([4.0, 2.0, 1.5], (n, 1)), np.full((n, 2), np.nan))


def turning_ego(i, yaw_rate=0.3, speed=5.0):
    """Ego on a circle: pose at step i (10 Hz)."""
    yaw = yaw_rate * i / 10
    r = speed / yaw_rate
    return EgoPose(i * DT, "odom", "base_link", np.array([r * np.sin(yaw), r * (1 - np.cos(yaw))]), 0.0, yaw, speed, yaw_rate)


def pipeline(**kw):
    return InputPipeline(InputsConfig(**kw), np.eye(4), np.eye(4))


def test_static_object_stays_static_while_ego_turns():
    p = pipeline()
    for i in range(30):
        p.add_odometry(turning_ego(i))
        p.add_tracks(tracks(i * DT, [7], [[10.0, 3.0]]))
    w = p.window(29 * DT)
    past = w.agents.past_xy_m[0]
    assert np.allclose(past, past[0], atol=1e-9)
    # window frame = ego at the first observed step (t = 2.9 - 1.6 = 1.3 s)
    ego0 = turning_ego(13)
    c, s = np.cos(ego0.yaw_rad), np.sin(ego0.yaw_rad)
    d = np.array([10.0, 3.0]) - ego0.xy_m
    assert np.allclose(past[0], [c * d[0] + s * d[1], -s * d[0] + c * d[1]], atol=1e-9)
    assert np.allclose(w.ego_xyyaw_in_window[0], 0.0)


def test_resampling_marks_gaps_and_interpolates():
    p = pipeline()
    for i in range(30):
        p.add_odometry(EgoPose(i * DT, "odom", "base_link", np.zeros(2), 0.0, 0.0))
        if i in (21, 25):  # steps 1 and 2 of the window (t = 2.5 - 0.4k) are missing
            continue
        p.add_tracks(tracks(i * DT, [1], [[i * 0.1, 0.0]]))
    w = p.window(29 * DT)
    # steps at 1.3, 1.7, 2.1, 2.5, 2.9 s -> messages 13, 17, 21(missing), 25(missing), 29
    assert w.agents.past_valid[0].tolist() == [True, True, False, False, True]
    assert np.allclose(w.agents.past_xy_m[0, :, 0], [1.3, 1.7, 2.1, 2.5, 2.9])


def test_newly_born_track_holds_its_first_position():
    p = pipeline()
    for i in range(30):
        p.add_odometry(EgoPose(i * DT, "odom", "base_link", np.zeros(2), 0.0, 0.0))
        ids, xy = ([1], [[0.0, 0.0]]) if i < 28 else ([1, 2], [[0.0, 0.0], [5.0, 5.0]])
        p.add_tracks(tracks(i * DT, ids, xy))
    w = p.window(29 * DT)
    row = list(w.agents.track_ids).index(2)
    assert w.agents.past_valid[row].tolist() == [False, False, False, False, True]
    assert np.allclose(w.agents.past_xy_m[row], [5.0, 5.0])


def test_agents_capped_nearest_first():
    p = pipeline(max_agents=2)
    p.add_odometry(EgoPose(0, "odom", "base_link", np.zeros(2), 0.0, 0.0))
    p.add_tracks(tracks(0, [1, 2, 3], [[30.0, 0.0], [5.0, 0.0], [10.0, 0.0]]))
    w = p.window(0)
    assert sorted(w.agents.track_ids.tolist()) == [2, 3]
    assert p.counters.capped_agents == 1


def test_no_tracks_no_window():
    assert pipeline().window(0) is None


def test_clock_jump_back_resets_buffers():
    p = pipeline()
    for i in range(10):
        p.add_tracks(tracks(100 * NS + i * DT, [1], [[0.0, 0.0]]))
    assert p.add_tracks(tracks(1 * NS, [1], [[0.0, 0.0]])) is True
    assert len(p.tracks) == 1 and p.counters.resets == 1


def test_nearest_neighbors_padding_and_order():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    nn = nearest_neighbors(pts, 3)
    assert nn.tolist() == [[1, 2, -1], [0, 2, -1], [1, 0, -1]]


def test_ego_heading_change_over_window():
    p = pipeline()
    for i in range(30):
        p.add_odometry(turning_ego(i))
        p.add_tracks(tracks(i * DT, [7], [[10.0, 3.0]]))
    w = p.window(29 * DT)
    assert w.ego_xyyaw_in_window[-1, 2] == pytest.approx(0.3 * 1.6)


def test_a_sweep_half_a_step_off_serves_its_step_with_its_own_ego_pose():
    """A LiDAR that lost the sweep at a step still fills it from a sweep up to 0.2 s away, placed
    with the ego pose at that sweep's stamp (not the step's); 0.3 s away is too far."""
    from crossmodal_ros.core.types import PointCloud

    p = pipeline()
    for i in range(30):
        p.add_odometry(turning_ego(i))
        p.add_tracks(tracks(i * DT, [7], [[10.0, 3.0]]))
    empty = np.zeros(0, np.float32)
    for i in (14, 24):  # steps at 1.3, 1.7, 2.1, 2.5, 2.9 s: 1.4 s is 0.1 s after step 0 (0.3 before step 1)
        p.add_cloud(PointCloud(i * DT, "lidar", np.zeros((1, 3), np.float32), empty, np.zeros(0, np.uint16)))
    w = p.window(29 * DT)
    assert [c.stamp_ns // DT if c is not None else None for c in w.clouds] == [14, None, None, 24, None]
    ego0, ego15 = turning_ego(13), turning_ego(14)
    c, s = np.cos(ego0.yaw_rad), np.sin(ego0.yaw_rad)
    d = ego15.xy_m - ego0.xy_m
    np.testing.assert_allclose(w.cloud_ego_xyyaw_in_window[0],
                               [c * d[0] + s * d[1], -s * d[0] + c * d[1], ego15.yaw_rad - ego0.yaw_rad], atol=1e-9)
    np.testing.assert_allclose(w.cloud_ego_xyyaw_in_window[1:3], w.ego_xyyaw_in_window[1:3])  # no sweep: the steps'
