"""rosbags (ROS 2 Jazzy typestore) message builders for the simulator's topics."""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import quaternion_from_yaw
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.data.rosbags_messages import jazzy_typestore

TYPESTORE = jazzy_typestore()
T = TYPESTORE.types

#: PointCloud2 layout: x, y, z, intensity float32 at 0/4/8/12, ring uint16 at 16, 2 bytes pad.
POINT_DTYPE = np.dtype({"names": ["x", "y", "z", "intensity", "ring"],
                        "formats": ["<f4", "<f4", "<f4", "<f4", "<u2"],
                        "offsets": [0, 4, 8, 12, 16], "itemsize": 20})

CLASS_RGBA = {
    "car": (0.2, 0.6, 1.0, 0.8), "truck": (0.9, 0.5, 0.1, 0.8), "bus": (0.9, 0.8, 0.1, 0.8),
    "pedestrian": (1.0, 0.2, 0.2, 0.8), "cyclist": (0.2, 0.9, 0.3, 0.8), "unknown": (0.7, 0.7, 0.7, 0.8),
}


def header(stamp_ns: int, frame_id: str):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=int(stamp_ns // NS_PER_S),
                                                                            nanosec=int(stamp_ns % NS_PER_S)),
                                    frame_id=frame_id)


def pointcloud2(stamp_ns: int, frame_id: str, points: np.ndarray, intensity: np.ndarray, ring: np.ndarray):
    n = int(points.shape[0])
    arr = np.zeros(n, dtype=POINT_DTYPE)
    arr["x"], arr["y"], arr["z"] = points[:, 0], points[:, 1], points[:, 2]
    arr["intensity"], arr["ring"] = intensity, ring
    PF = T["sensor_msgs/msg/PointField"]
    fields = [PF(name="x", offset=0, datatype=7, count=1), PF(name="y", offset=4, datatype=7, count=1),
              PF(name="z", offset=8, datatype=7, count=1), PF(name="intensity", offset=12, datatype=7, count=1),
              PF(name="ring", offset=16, datatype=4, count=1)]
    return T["sensor_msgs/msg/PointCloud2"](
        header=header(stamp_ns, frame_id), height=1, width=n, fields=fields, is_bigendian=False,
        point_step=POINT_DTYPE.itemsize, row_step=POINT_DTYPE.itemsize * n,
        data=np.frombuffer(arr.tobytes(), dtype=np.uint8), is_dense=True)


def image(stamp_ns: int, frame_id: str, pixels: np.ndarray, encoding: str):
    h, w = pixels.shape[:2]
    ch = 1 if pixels.ndim == 2 else pixels.shape[2]
    return T["sensor_msgs/msg/Image"](header=header(stamp_ns, frame_id), height=h, width=w, encoding=encoding,
                                      is_bigendian=0, step=w * ch,
                                      data=np.ascontiguousarray(pixels, dtype=np.uint8).reshape(-1))


def camera_info(stamp_ns: int, frame_id: str, K: np.ndarray, width: int, height: int):
    P = np.zeros((3, 4))
    P[:3, :3] = K
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return T["sensor_msgs/msg/CameraInfo"](
        header=header(stamp_ns, frame_id), height=height, width=width, distortion_model="plumb_bob",
        d=np.zeros(5), k=np.asarray(K, float).reshape(-1), r=np.eye(3).reshape(-1), p=P.reshape(-1),
        binning_x=0, binning_y=0, roi=roi)


def _pose(x, y, z, yaw):
    qx, qy, qz, qw = quaternion_from_yaw(yaw)
    return T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z)),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))


def _vec3(x, y, z):
    return T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def tracked_objects(stamp_ns: int, frame_id: str, tracks) -> object:
    """MarkerArray-as-tracks: one ADD CUBE per track (ns = class, id = track id)."""
    M = T["visualization_msgs/msg/Marker"]
    markers = []
    for i in range(len(tracks.track_id)):
        cls = AGENT_CLASSES[int(tracks.class_id[i])]
        r, g, b, a = CLASS_RGBA[cls]
        length, w, h = (float(v) for v in tracks.extent_m[i])
        markers.append(M(
            header=header(stamp_ns, frame_id), ns=cls, id=int(tracks.track_id[i]), type=M.CUBE, action=M.ADD,
            pose=_pose(tracks.x_m[i], tracks.y_m[i], h / 2.0, tracks.yaw_rad[i]), scale=_vec3(length, w, h),
            color=T["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False,
            points=[], colors=[], texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](header=header(0, ""), format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False))
    return T["visualization_msgs/msg/MarkerArray"](markers=markers)


def odometry(stamp_ns: int, x: float, y: float, yaw: float, speed_mps: float, yaw_rate_radps: float,
             frame_id: str = "odom", child_frame_id: str = "base_link"):
    cov = np.diag([0.01, 0.01, 1e-4, 1e-4, 1e-4, 1e-3]).reshape(-1)
    return T["nav_msgs/msg/Odometry"](
        header=header(stamp_ns, frame_id), child_frame_id=child_frame_id,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(x, y, 0.0, yaw), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=_vec3(speed_mps, 0.0, 0.0), angular=_vec3(0.0, 0.0, yaw_rate_radps)),
            covariance=cov.copy()))
