"""Readers on rosbags-built messages (the same attribute shapes rclpy messages have)."""

import numpy as np
import pytest

from crossmodal_ros.core.geometry import quaternion_from_yaw
from crossmodal_ros.core.readers import (
    MessageError,
    read_camera_info,
    read_image,
    read_odometry,
    read_pointcloud2,
    read_tracks_autoware,
    read_tracks_detection3d,
    read_tracks_marker_array,
    stable_track_id,
)
from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.data.rosbags_messages import autoware_typestore, default_message, jazzy_typestore, jazzy_typestore_with

from bagbuilders import camera_info_msg, cloud_msg, header, image_msg, odom_msg, tracks_msg

TS = jazzy_typestore()


def field(name, offset, datatype):
    return default_message(TS, "sensor_msgs/msg/PointField", name=name, offset=offset, datatype=datatype, count=1)


def test_cloud_float32_roundtrip():
    pts = np.array([[1, 2, 3], [4, 5, 6]], np.float32)
    c = read_pointcloud2(cloud_msg(TS, 5, pts))
    assert c.stamp_ns == 5 and c.frame_id == "lidar"
    assert np.array_equal(c.points_in_lidar, pts) and c.intensity.shape == (2,)


def test_cloud_float64_big_endian_with_padding():
    pts = np.array([[1.5, -2.0, 0.25]], ">f8")
    data = np.zeros(32, np.uint8)
    data[:24] = pts.view(np.uint8)
    msg = default_message(TS, "sensor_msgs/msg/PointCloud2", header=header(TS, 0, "lidar"), height=1, width=1,
                          fields=[field("z", 16, 8), field("x", 0, 8), field("y", 8, 8)], is_bigendian=True,
                          point_step=32, row_step=32, data=data)
    assert read_pointcloud2(msg).points_in_lidar.tolist() == [[1.5, -2.0, 0.25]]


def test_organised_cloud_with_row_padding():
    pts = np.arange(12, dtype=np.float32).reshape(4, 3)
    rows = np.zeros((2, 2 * 12 + 8), np.uint8)
    rows[:, :24] = pts.reshape(2, 6).view(np.uint8)
    msg = default_message(TS, "sensor_msgs/msg/PointCloud2", header=header(TS, 0, "lidar"), height=2, width=2,
                          fields=[field(c, 4 * i, 7) for i, c in enumerate("xyz")], is_bigendian=False,
                          point_step=12, row_step=32, data=rows.reshape(-1))
    assert np.array_equal(read_pointcloud2(msg).points_in_lidar, pts)


@pytest.mark.parametrize("mutate, code", [
    (lambda m: setattr(m, "fields", m.fields[1:]), "cloud_missing_field"),
    (lambda m: setattr(m, "data", m.data[:-1]), "cloud_bad_layout"),
    (lambda m: setattr(m, "row_step", 4), "cloud_bad_layout"),
    (lambda m: setattr(m.fields[0], "datatype", 2), "cloud_bad_datatype"),
    (lambda m: setattr(m.fields[0], "datatype", 42), "cloud_bad_datatype"),
    (lambda m: setattr(m, "width", 5_000_000), "cloud_too_large"),
])
def test_bad_clouds_raise_with_code(mutate, code):
    msg = cloud_msg(TS, 0, np.ones((3, 3), np.float32))
    mutate(msg)
    with pytest.raises(MessageError) as err:
        read_pointcloud2(msg)
    assert err.value.code == code


def test_bgr8_is_converted_to_rgb():
    msg = image_msg(TS, 0, width=2, height=1, encoding="bgr8")
    msg.data = np.array([1, 2, 3, 4, 5, 6], np.uint8)
    assert read_image(msg).pixels.tolist() == [[[3, 2, 1], [6, 5, 4]]]


@pytest.mark.parametrize("mutate, code", [
    (lambda m: setattr(m, "encoding", "yuv422"), "image_bad_encoding"),
    (lambda m: setattr(m, "step", 10), "image_bad_step"),
    (lambda m: setattr(m, "data", m.data[:-1]), "image_bad_step"),
    (lambda m: setattr(m, "width", 0), "image_empty"),
    (lambda m: setattr(m, "height", 100_000), "image_too_large"),
])
def test_bad_images_raise_with_code(mutate, code):
    msg = image_msg(TS, 0)
    mutate(msg)
    with pytest.raises(MessageError) as err:
        read_image(msg)
    assert err.value.code == code


def test_mono8_only_on_the_label_topic():
    msg = image_msg(TS, 0, encoding="mono8")
    assert read_image(msg, expect_mono=True).pixels.shape == (20, 64)
    with pytest.raises(MessageError):
        read_image(msg)


def test_camera_info_rejects_nan_and_zero_focal():
    assert read_camera_info(camera_info_msg(TS, 0)).K[0, 0] == 40.0
    for bad in (np.nan, 0.0):
        msg = camera_info_msg(TS, 0)
        msg.k = msg.k.copy()
        msg.k[0] = bad
        with pytest.raises(MessageError):
            read_camera_info(msg)


def test_marker_tracks_drop_nan_and_duplicates():
    msg = tracks_msg(TS, 7, [(1, "car", 1.0, 2.0, 0.5), (1, "car", 9.0, 9.0, 0.0), (2, "pedestrian", np.nan, 0.0, 0.0),
                             (3, "Bicycle", 3.0, 4.0, 0.0), (4, "spaceship", 0.0, 0.0, 0.0)])
    tr, dropped = read_tracks_marker_array(msg)
    assert dropped == 2
    assert tr.track_ids.tolist() == [1, 3, 4]
    assert tr.class_ids.tolist() == [CLASS_ID["car"], CLASS_ID["cyclist"], CLASS_ID["unknown"]]
    assert tr.xy_m[0].tolist() == [1.0, 2.0] and tr.yaw_rad[0] == pytest.approx(0.5)
    assert tr.stamp_ns == 7 and tr.frame_id == "odom"


def test_non_normalised_quaternion_gives_the_same_yaw():
    msg = odom_msg(TS, 0, 1.0, 2.0, 0.7)
    q = msg.pose.pose.orientation
    q.z, q.w = q.z * 3.0, q.w * 3.0
    assert read_odometry(msg).yaw_rad == pytest.approx(0.7)
    q.z = q.w = 0.0
    with pytest.raises(MessageError):
        read_odometry(msg)


VISION = {
    "vision_msgs/msg/ObjectHypothesis": "string class_id\nfloat64 score",
    "vision_msgs/msg/ObjectHypothesisWithPose": "vision_msgs/ObjectHypothesis hypothesis\ngeometry_msgs/PoseWithCovariance pose",
    "vision_msgs/msg/BoundingBox3D": "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size",
    "vision_msgs/msg/Detection3D": "std_msgs/Header header\nvision_msgs/ObjectHypothesisWithPose[] results\n"
                                   "vision_msgs/BoundingBox3D bbox\nstring id",
    "vision_msgs/msg/Detection3DArray": "std_msgs/Header header\nvision_msgs/Detection3D[] detections",
}


def pose(ts, x, y, yaw):
    qx, qy, qz, qw = quaternion_from_yaw(yaw)
    return default_message(ts, "geometry_msgs/msg/Pose", position=default_message(ts, "geometry_msgs/msg/Point", x=x, y=y),
                           orientation=default_message(ts, "geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))


def roundtrip(ts, msg, msgtype):
    return ts.deserialize_cdr(ts.serialize_cdr(msg, msgtype), msgtype)


def test_autoware_tracked_objects_adapter():
    ts = autoware_typestore()  # the project's autoware_perception_msgs definitions
    uuid = np.arange(16, dtype=np.uint8)
    kin = default_message(ts, "autoware_perception_msgs/msg/TrackedObjectKinematics",
                          pose_with_covariance=default_message(ts, "geometry_msgs/msg/PoseWithCovariance", pose=pose(ts, 3.0, 4.0, np.pi / 2)),
                          twist_with_covariance=default_message(ts, "geometry_msgs/msg/TwistWithCovariance", twist=default_message(
                              ts, "geometry_msgs/msg/Twist", linear=default_message(ts, "geometry_msgs/msg/Vector3", x=2.0))))
    obj = default_message(ts, "autoware_perception_msgs/msg/TrackedObject",
                          object_id=default_message(ts, "unique_identifier_msgs/msg/UUID", uuid=uuid),
                          classification=[default_message(ts, "autoware_perception_msgs/msg/ObjectClassification", label=1, probability=0.2),
                                          default_message(ts, "autoware_perception_msgs/msg/ObjectClassification", label=7, probability=0.8)],
                          kinematics=kin, shape=default_message(ts, "autoware_perception_msgs/msg/Shape", dimensions=default_message(
                              ts, "geometry_msgs/msg/Vector3", x=0.6, y=0.6, z=1.7)))
    msg = roundtrip(ts, default_message(ts, "autoware_perception_msgs/msg/TrackedObjects", header=header(ts, 11, "map"), objects=[obj]),
                    "autoware_perception_msgs/msg/TrackedObjects")
    tr, dropped = read_tracks_autoware(msg)
    assert dropped == 0 and tr.frame_id == "map" and tr.stamp_ns == 11
    assert tr.track_ids.tolist() == [stable_track_id(bytes(uuid))]
    assert tr.class_ids.tolist() == [CLASS_ID["pedestrian"]]
    assert np.allclose(tr.xy_m, [[3.0, 4.0]]) and np.allclose(tr.velocity_mps, [[0.0, 2.0]], atol=1e-9)
    assert np.allclose(tr.extent_m, [[0.6, 0.6, 1.7]])


def test_vision_detection3d_adapter():
    ts = jazzy_typestore_with(VISION)
    hyp = default_message(ts, "vision_msgs/msg/ObjectHypothesisWithPose",
                          hypothesis=default_message(ts, "vision_msgs/msg/ObjectHypothesis", class_id="car", score=0.9))
    det = default_message(ts, "vision_msgs/msg/Detection3D", header=header(ts, 3, "odom"), results=[hyp], id="42",
                          bbox=default_message(ts, "vision_msgs/msg/BoundingBox3D", center=pose(ts, 1.0, -1.0, 0.0),
                                               size=default_message(ts, "geometry_msgs/msg/Vector3", x=4.0, y=2.0, z=1.5)))
    named = default_message(ts, "vision_msgs/msg/Detection3D", header=header(ts, 3, "odom"), results=[], id="truck-a",
                            bbox=default_message(ts, "vision_msgs/msg/BoundingBox3D", center=pose(ts, 5.0, 0.0, 0.0)))
    msg = roundtrip(ts, default_message(ts, "vision_msgs/msg/Detection3DArray", header=header(ts, 3, "odom"),
                                        detections=[det, named]), "vision_msgs/msg/Detection3DArray")
    tr, _ = read_tracks_detection3d(msg)
    assert tr.track_ids.tolist() == [42, stable_track_id("truck-a")]
    assert tr.class_ids.tolist() == [CLASS_ID["car"], CLASS_ID["unknown"]]
    assert np.allclose(tr.xy_m, [[1.0, -1.0], [5.0, 0.0]])
