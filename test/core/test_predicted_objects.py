"""PredictedObjects from predictions + the tracker's message (core/predicted_objects.py), round-tripped
through CDR with the ``autoware_perception_msgs`` types that rosbags registers from the .msg text."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crossmodal_ros.core.geometry import (
    quaternion_from_yaw,
    se2_matrix,
    yaw_from_quaternion,
)
from crossmodal_ros.core.predicted_objects import (
    build_predicted_objects,
    path_yaws,
    predicted_objects_cdr,
    uuid_of_track_id,
)
from crossmodal_ros.core.readers import read_tracks_autoware, stable_track_id
from crossmodal_ros.core.types import CLASS_ID, Predictions, TrackedObjects
from crossmodal_ros.data.rosbags_messages import autoware_typestore, default_message

MSG = "autoware_perception_msgs/msg/PredictedObjects"


def tracked_objects_msg(ts, objects):
    """An Autoware TrackedObjects message (stamp 12.5 s, frame map); ``objects`` = dicts with
    uuid, x, y, z, yaw, vx, labels [(label, p)], dims."""
    def m(t, **f):
        return default_message(ts, t, **f)

    out = []
    for o in objects:
        qx, qy, qz, qw = quaternion_from_yaw(o["yaw"])
        pose = m("geometry_msgs/msg/Pose", position=m("geometry_msgs/msg/Point", x=o["x"], y=o["y"], z=o["z"]),
                 orientation=m("geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))
        twist = m("geometry_msgs/msg/Twist", linear=m("geometry_msgs/msg/Vector3", x=o.get("vx", 0.0)))
        kin = m("autoware_perception_msgs/msg/TrackedObjectKinematics",
                pose_with_covariance=m("geometry_msgs/msg/PoseWithCovariance", pose=pose),
                twist_with_covariance=m("geometry_msgs/msg/TwistWithCovariance", twist=twist))
        out.append(m("autoware_perception_msgs/msg/TrackedObject",
                     object_id=m("unique_identifier_msgs/msg/UUID", uuid=np.asarray(o["uuid"], np.uint8)),
                     existence_probability=o.get("existence", 0.9),
                     classification=[m("autoware_perception_msgs/msg/ObjectClassification", label=lab, probability=p)
                                     for lab, p in o["labels"]],
                     kinematics=kin,
                     shape=m("autoware_perception_msgs/msg/Shape", type=0,
                             dimensions=m("geometry_msgs/msg/Vector3", x=o["dims"][0], y=o["dims"][1], z=o["dims"][2]))))
    header = m("std_msgs/msg/Header", stamp=m("builtin_interfaces/msg/Time", sec=12, nanosec=500_000_000), frame_id="map")
    msg = m("autoware_perception_msgs/msg/TrackedObjects", header=header, objects=out)
    t = "autoware_perception_msgs/msg/TrackedObjects"
    return ts.deserialize_cdr(ts.serialize_cdr(msg, t), t)


UUID_A = list(range(16))
UUID_B = list(range(100, 116))


@pytest.fixture()
def two_objects():
    ts = autoware_typestore()
    tracks, _ = read_tracks_autoware(tracked_objects_msg(ts, [
        dict(uuid=UUID_A, x=10.0, y=5.0, z=0.8, yaw=0.3, vx=4.0, labels=[(1, 0.7), (2, 0.3)], dims=(4.5, 1.9, 1.6)),
        dict(uuid=UUID_B, x=-3.0, y=2.0, z=0.4, yaw=1.0, vx=0.0, labels=[(8, 0.6), (11, 0.4)], dims=(1.0, 0.5, 0.6)),
    ]))
    steps = np.arange(1, 11)[:, None]
    # agent A: mode probabilities not in order; mode 1 goes straight along +x, mode 0 stands still
    # after 2 steps; agent B (labels 8/11 = unknown here) is not in the predictions at all
    straight = np.array([10.0, 5.0]) + steps * np.array([1.6, 0.0])
    stop = np.array([10.0, 5.0]) + np.minimum(steps, 2) * np.array([0.0, 1.0])
    pred = Predictions(stamp_ns=tracks.stamp_ns, frame_id="map", track_ids=tracks.track_ids[:1],
                       class_ids=tracks.class_ids[:1], trajectories=np.stack([stop, straight])[None].astype(np.float32),
                       scores=np.array([[0.25, 0.75]], np.float32), probabilities=np.array([[0.25, 0.75]], np.float32),
                       branch="lidar", backend="m", current_xy=np.array([[10.0, 5.0]], np.float32))
    return ts, tracks, pred


def decoded(ts, data):
    return ts.deserialize_cdr(predicted_objects_cdr(data), MSG)


def test_every_tracked_object_is_published_with_its_uuid(two_objects):
    ts, tracks, pred = two_objects
    data = build_predicted_objects(pred, tracks)
    msg = decoded(ts, data)
    assert msg.header.frame_id == "map" and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500_000_000)
    assert [bytes(o.object_id.uuid) for o in msg.objects] == [bytes(UUID_A), bytes(UUID_B)]
    assert data.filled == 1  # B had no prediction: a kinematic path from the tracker
    assert np.isclose(msg.objects[0].existence_probability, 0.9)


def test_classification_labels_passed_through_unchanged(two_objects):
    ts, tracks, pred = two_objects
    msg = decoded(ts, build_predicted_objects(pred, tracks))
    assert [(c.label, round(float(c.probability), 6)) for c in msg.objects[0].classification] == [(1, 0.7), (2, 0.3)]
    assert [(c.label, round(float(c.probability), 6)) for c in msg.objects[1].classification] == [(8, 0.6), (11, 0.4)]


def test_paths_sorted_by_confidence_summing_to_one_with_time_step(two_objects):
    ts, tracks, pred = two_objects
    paths = decoded(ts, build_predicted_objects(pred, tracks)).objects[0].kinematics.predicted_paths
    assert [round(float(p.confidence), 6) for p in paths] == [0.75, 0.25]
    assert all((p.time_step.sec, p.time_step.nanosec) == (0, 400_000_000) for p in paths)
    assert [len(p.path) for p in paths] == [11, 11]
    assert np.isclose(paths[0].path[10].position.x, 26.0) and np.isclose(paths[0].path[10].position.z, 0.8)


def test_path_starts_at_the_current_pose(two_objects):
    ts, tracks, pred = two_objects
    obj = decoded(ts, build_predicted_objects(pred, tracks)).objects[0]
    init = obj.kinematics.initial_pose_with_covariance.pose
    for path in obj.kinematics.predicted_paths:
        p0 = path.path[0]
        assert (p0.position.x, p0.position.y, p0.position.z) == (init.position.x, init.position.y, init.position.z)
        assert (p0.position.x, p0.position.y) == (10.0, 5.0)
        assert np.isclose(yaw_from_quaternion(p0.orientation.x, p0.orientation.y, p0.orientation.z,
                                              p0.orientation.w), 0.3)


def test_yaw_is_tangent_to_the_path_and_held_at_standstill(two_objects):
    ts, tracks, pred = two_objects
    paths = decoded(ts, build_predicted_objects(pred, tracks)).objects[0].kinematics.predicted_paths

    def yaws(path):
        return [yaw_from_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
                for p in path.path]

    assert np.allclose(yaws(paths[0])[1:], 0.0)  # straight along +x
    assert np.allclose(yaws(paths[1])[1:], np.pi / 2)  # moves along +y for two steps, then holds


def test_path_yaws_before_any_motion_keep_the_tracker_yaw():
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [0.01, 0.0], [1.01, 1.0], [1.01, 1.0]])
    assert np.allclose(path_yaws(xy, 0.7), [0.7, 0.7, 0.7, np.pi / 4, np.pi / 4])


def test_object_without_prediction_follows_the_tracker_twist(two_objects):
    _, tracks, pred = two_objects
    data = build_predicted_objects(pred, tracks)
    # B has vx = 0: stationary; a copy of A without predictions moves with its 4 m/s along yaw 0.3
    none = build_predicted_objects(None, tracks, frame_id="map")
    a_path = none.objects[0].paths[0].poses
    assert np.allclose(a_path[1, :2], [10.0 + 1.6 * np.cos(0.3), 5.0 + 1.6 * np.sin(0.3)])
    assert np.allclose(data.objects[1].paths[0].poses[:, :2], [[-3.0, 2.0]] * 11)
    assert data.objects[1].paths[0].confidence == 1.0


def test_switched_off_classes_get_a_stationary_path(two_objects):
    _, tracks, pred = two_objects
    data = build_predicted_objects(pred, tracks, stationary_classes=frozenset({CLASS_ID["car"]}))
    assert len(data.objects[0].paths) == 1 and np.allclose(data.objects[0].paths[0].poses[:, :2], [[10.0, 5.0]] * 11)
    assert data.stationary >= 1


def test_tracks_in_another_frame_are_moved_to_the_output_frame():
    tracks = TrackedObjects(stamp_ns=5, frame_id="base_link", track_ids=np.array([42]),
                            class_ids=np.array([CLASS_ID["pedestrian"]]), xy_m=np.array([[2.0, 0.0]]),
                            z_m=np.array([0.9]), yaw_rad=np.array([0.0]), extent_m=np.array([[0.6, 0.6, 1.7]]),
                            velocity_mps=np.array([[np.nan, np.nan]]))
    data = build_predicted_objects(None, tracks, T_out_from_tracks=se2_matrix(100.0, 0.0, np.pi / 2), frame_id="odom")
    obj = data.objects[0]
    assert np.allclose(obj.initial_pose[:2], [100.0, 2.0])
    assert np.isclose(yaw_from_quaternion(*obj.initial_pose[3:]), np.pi / 2)
    assert obj.uuid == uuid_of_track_id(42) and int.from_bytes(obj.uuid, "big") == 42
    assert obj.classification == ((7, 1.0),)
    msg = decoded(autoware_typestore(), data)
    assert msg.header.frame_id == "odom" and np.isclose(msg.objects[0].shape.dimensions.z, 1.7)


def test_stable_track_id_is_what_the_predictions_match_on(two_objects):
    _, tracks, _ = two_objects
    assert tracks.track_ids[0] == stable_track_id(bytes(UUID_A))


@settings(max_examples=30, deadline=None)
@given(n=st.integers(0, 5), k=st.integers(1, 8), seed=st.integers(0, 2**16),
       labels=st.lists(st.integers(0, 255), min_size=1, max_size=4))
def test_fuzz_cdr_round_trip(n, k, seed, labels):
    rng = np.random.default_rng(seed)
    ts = autoware_typestore()
    objs = [dict(uuid=list(rng.integers(0, 256, 16)), x=float(rng.normal() * 30), y=float(rng.normal() * 30),
                 z=float(rng.normal()), yaw=float(rng.uniform(-3, 3)), vx=float(rng.normal() * 5),
                 labels=[(lab, float(rng.uniform())) for lab in labels], dims=(1.0, 2.0, 3.0)) for _ in range(n)]
    tracks, _ = read_tracks_autoware(tracked_objects_msg(ts, objs))
    p = rng.dirichlet(np.ones(k), size=tracks.num_objects).astype(np.float32) if tracks.num_objects else \
        np.zeros((0, k), np.float32)
    traj = (tracks.xy_m[:, None, None, :] + rng.normal(size=(tracks.num_objects, k, 10, 2)) * 3).astype(np.float32)
    pred = Predictions(stamp_ns=tracks.stamp_ns, frame_id="map", track_ids=tracks.track_ids, class_ids=tracks.class_ids,
                       trajectories=traj, scores=p, probabilities=p, branch="lidar", backend="m",
                       current_xy=tracks.xy_m.astype(np.float32))
    msg = decoded(ts, build_predicted_objects(pred, tracks))
    assert len(msg.objects) == tracks.num_objects
    for i, o in enumerate(msg.objects):
        assert bytes(o.object_id.uuid) == bytes(np.asarray(objs[i]["uuid"], np.uint8))
        assert [c.label for c in o.classification] == labels
        conf = [float(pp.confidence) for pp in o.kinematics.predicted_paths]
        assert 1 <= len(conf) <= min(k, 10) and np.isclose(sum(conf), 1.0, atol=1e-5)
        assert all(0.0 <= c <= 1.0 for c in conf) and conf == sorted(conf, reverse=True)
        init = o.kinematics.initial_pose_with_covariance.pose.position
        assert all(pp.path[0].position == init for pp in o.kinematics.predicted_paths)


def test_paths_of_different_lengths_in_one_message_round_trip(two_objects):
    # the builder gives every path the same length; a hand-made message need not
    ts, tracks, pred = two_objects
    data = build_predicted_objects(pred, tracks)
    a, b = data.objects
    short = np.zeros((1, 4, 7))
    short[0, :, 0], short[0, :, 6] = [1.0, 2.0, 3.0, 4.0], 1.0
    b = dataclasses.replace(b, path_poses=short, path_confidences=np.array([0.5]))
    msg = decoded(ts, dataclasses.replace(data, objects=(a, b)))
    paths_a, paths_b = (o.kinematics.predicted_paths for o in msg.objects)
    assert [len(p.path) for p in paths_a] == [11, 11] and [len(p.path) for p in paths_b] == [4]
    assert [p.position.x for p in paths_b[0].path] == [1.0, 2.0, 3.0, 4.0]
    assert np.isclose(paths_b[0].confidence, 0.5) and np.isclose(paths_a[0].path[10].position.x, 26.0)


def test_an_object_without_paths_round_trips(two_objects):
    ts, tracks, pred = two_objects
    data = build_predicted_objects(pred, tracks)
    empty = dataclasses.replace(data.objects[1], path_poses=np.zeros((0, 11, 7)), path_confidences=np.zeros(0))
    msg = decoded(ts, dataclasses.replace(data, objects=(data.objects[0], empty)))
    assert len(msg.objects[1].kinematics.predicted_paths) == 0
    assert np.isclose(msg.objects[1].shape.dimensions.x, 1.0)  # what follows the paths is still in place
    assert len(msg.objects[0].kinematics.predicted_paths) == 2
