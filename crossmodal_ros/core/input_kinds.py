"""The node's inputs: one name for each, and the one place the node's topic names are written.

The names are the ones ``/diagnostics`` reports (``input lidar``), the health monitor and the
engine key their state by, and ``data.bag_reading.read_bag`` yields. The topics are fixed: users
rename them by remapping (``--ros-args -r /sensing/lidar/points:=/my/points``, the launch
file's ``*_topic`` arguments; the offline tools take ``--remap``, ``core.remapping``), as nav2
does. Every recording the project writes uses these names.
"""

from __future__ import annotations

LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY = (
    "lidar", "camera", "camera_info", "semantic", "tracks", "odometry")
INPUT_KINDS = (LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY)

#: Input -> the topic the node subscribes to (before remapping); the semantic labels only
#: with ``inputs.semantic``.
DEFAULT_TOPICS: dict[str, str] = {
    LIDAR: "/sensing/lidar/points",
    CAMERA: "/sensing/camera/front/image_raw",
    CAMERA_INFO: "/sensing/camera/front/camera_info",
    SEMANTIC: "/sensing/camera/front/semantic",
    TRACKS: "/perception/tracked_objects",
    ODOMETRY: "/localization/odometry",
}

#: Output -> the topic the node publishes on (before remapping; ``~`` = the node's name). The
#: overlay (``outputs.overlay``) and PredictedObjects (``outputs.predicted_objects``) are off by
#: default; the compressed overlay goes to ``<the overlay's resolved topic>/compressed``.
OUTPUT_TOPICS: dict[str, str] = {
    "markers": "~/markers",
    "active_branch": "~/active_branch",
    "overlay": "~/overlay",
    "predicted_objects": "~/predicted_objects",
}

#: Input -> the ROS message type recordings carry it in (tracks: the default
#: ``inputs.tracked_objects_type``, a MarkerArray).
MESSAGE_TYPE = {LIDAR: "sensor_msgs/msg/PointCloud2", CAMERA: "sensor_msgs/msg/Image",
                CAMERA_INFO: "sensor_msgs/msg/CameraInfo", SEMANTIC: "sensor_msgs/msg/Image",
                TRACKS: "visualization_msgs/msg/MarkerArray", ODOMETRY: "nav_msgs/msg/Odometry"}
