"""Tiny rosbag2 recordings and messages built with rosbags, for tests (importable: pythonpath = test)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer

from crossmodal_ros.core.geometry import quaternion_from_yaw
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, DEFAULT_TOPICS, LIDAR, MESSAGE_TYPE, ODOMETRY, TRACKS
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.data.rosbags_messages import default_message, jazzy_typestore

START_NS = 1_700_000_000 * NS
#: Input kind -> (topic, message type) of the inputs the tiny bags carry (no semantic labels).
TOPICS = {kind: (DEFAULT_TOPICS[kind], MESSAGE_TYPE[kind]) for kind in (LIDAR, CAMERA, CAMERA_INFO, TRACKS, ODOMETRY)}


def header(ts, stamp_ns: int, frame_id: str):
    return default_message(ts, "std_msgs/msg/Header", frame_id=frame_id,
                           stamp=default_message(ts, "builtin_interfaces/msg/Time", sec=stamp_ns // NS, nanosec=stamp_ns % NS))


def cloud_msg(ts, stamp_ns: int, points_xyz: np.ndarray, frame_id: str = "lidar"):
    """PointCloud2 with float32 x, y, z, intensity."""
    n = len(points_xyz)
    data = np.zeros((n, 4), np.float32)
    data[:, :3] = points_xyz
    fields = [default_message(ts, "sensor_msgs/msg/PointField", name=c, offset=4 * i, datatype=7, count=1)
              for i, c in enumerate(("x", "y", "z", "intensity"))]
    return default_message(ts, "sensor_msgs/msg/PointCloud2", header=header(ts, stamp_ns, frame_id), height=1, width=n,
                           fields=fields, is_bigendian=False, point_step=16, row_step=16 * n,
                           data=data.view(np.uint8).reshape(-1), is_dense=True)


def image_msg(ts, stamp_ns: int, width: int = 64, height: int = 20, encoding: str = "rgb8"):
    ch = 1 if encoding == "mono8" else 3
    return default_message(ts, "sensor_msgs/msg/Image", header=header(ts, stamp_ns, "camera_front_optical"),
                           height=height, width=width, encoding=encoding, is_bigendian=0, step=width * ch,
                           data=np.full(width * height * ch, 90, np.uint8))


def camera_info_msg(ts, stamp_ns: int, width: int = 64, height: int = 20):
    k = np.array([40.0, 0, width / 2, 0, 40.0, height / 2, 0, 0, 1])
    return default_message(ts, "sensor_msgs/msg/CameraInfo", header=header(ts, stamp_ns, "camera_front_optical"),
                           width=width, height=height, distortion_model="plumb_bob", k=k)


def tracks_msg(ts, stamp_ns: int, objects: list[tuple[int, str, float, float, float]], frame_id: str = "odom"):
    """MarkerArray-as-tracks from (id, class, x, y, yaw)."""
    markers = []
    for tid, cls, x, y, yaw in objects:
        qx, qy, qz, qw = quaternion_from_yaw(yaw)
        pose = default_message(ts, "geometry_msgs/msg/Pose",
                               position=default_message(ts, "geometry_msgs/msg/Point", x=x, y=y, z=0.8),
                               orientation=default_message(ts, "geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))
        markers.append(default_message(ts, "visualization_msgs/msg/Marker", header=header(ts, stamp_ns, frame_id),
                                       ns=cls, id=tid, type=1, action=0, pose=pose,
                                       scale=default_message(ts, "geometry_msgs/msg/Vector3", x=4.0, y=1.8, z=1.6)))
    return default_message(ts, "visualization_msgs/msg/MarkerArray", markers=markers)


def odom_msg(ts, stamp_ns: int, x: float, y: float, yaw: float, speed: float = 0.0, yaw_rate: float = 0.0):
    qx, qy, qz, qw = quaternion_from_yaw(yaw)
    pose = default_message(ts, "geometry_msgs/msg/Pose",
                           position=default_message(ts, "geometry_msgs/msg/Point", x=x, y=y),
                           orientation=default_message(ts, "geometry_msgs/msg/Quaternion", x=qx, y=qy, z=qz, w=qw))
    twist = default_message(ts, "geometry_msgs/msg/Twist",
                            linear=default_message(ts, "geometry_msgs/msg/Vector3", x=speed),
                            angular=default_message(ts, "geometry_msgs/msg/Vector3", z=yaw_rate))
    return default_message(ts, "nav_msgs/msg/Odometry", header=header(ts, stamp_ns, "odom"), child_frame_id="base_link",
                           pose=default_message(ts, "geometry_msgs/msg/PoseWithCovariance", pose=pose),
                           twist=default_message(ts, "geometry_msgs/msg/TwistWithCovariance", twist=twist))


def write_tiny_bag(path: Path, duration_s: float = 6.0, rate_hz: float = 10.0, num_points: int = 2000,
                   storage: str = "mcap") -> Path:
    """A small recording: ego driving at 5 m/s, three agents (one static), a flat-ground cloud,
    a tiny camera. Ground truth = the agents' exact constant-velocity paths (track id = agent id)."""
    ts = jazzy_typestore()
    rng = np.random.default_rng(0)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    gt = {k: [] for k in ("stamp_ns", "agent_id", "class_id", "x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps",
                          "length_m", "width_m", "height_m", "assoc_stamp_ns", "assoc_track_id", "assoc_agent_id")}
    agents = [(1, "car", 10.0, 3.0, 6.0, 0.0), (2, "pedestrian", 15.0, -6.0, 0.0, 1.2), (3, "car", 20.0, 8.0, 0.0, 0.0)]
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conns = {k: writer.add_connection(topic, mt, typestore=ts) for k, (topic, mt) in TOPICS.items()}
        steps = int(duration_s * rate_hz)
        for i in range(steps):
            t = START_NS + int(i * NS / rate_hz)
            ts_s = i / rate_hz
            ego_x = 5.0 * ts_s
            points = np.column_stack([rng.uniform(-30, 30, num_points), rng.uniform(-30, 30, num_points),
                                      np.full(num_points, -1.8)]).astype(np.float32)
            objects = []
            for aid, cls, x0, y0, vx, vy in agents:
                x, y = x0 + vx * ts_s, y0 + vy * ts_s
                objects.append((aid, cls, x, y, float(np.arctan2(vy, vx)) if (vx or vy) else 0.0))
                for key, val in zip(("stamp_ns", "agent_id", "class_id", "x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps",
                                     "length_m", "width_m", "height_m"),
                                    (t, aid, 0, x, y, objects[-1][4], vx, vy, 4.0, 1.8, 1.6)):
                    gt[key].append(val)
                gt["assoc_stamp_ns"].append(t)
                gt["assoc_track_id"].append(aid)
                gt["assoc_agent_id"].append(aid)
            msgs = {ODOMETRY: odom_msg(ts, t, ego_x, 0.0, 0.0, 5.0), LIDAR: cloud_msg(ts, t, points),
                    CAMERA: image_msg(ts, t), CAMERA_INFO: camera_info_msg(ts, t), TRACKS: tracks_msg(ts, t, objects)}
            for key in (ODOMETRY, LIDAR, CAMERA, CAMERA_INFO, TRACKS):
                writer.write(conns[key], t, ts.serialize_cdr(msgs[key], TOPICS[key][1]))
    np.savez(path.parent / "ground_truth.npz", **{k: np.asarray(v) for k, v in gt.items()})
    return path
