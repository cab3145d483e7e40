"""The node's inputs: one name for each, and the one place their default topics come from.

The names are the ones ``/diagnostics`` reports (``input lidar``), the health monitor and the
engine key their state by, and ``data.bag_reading.read_bag`` yields. The topics are the node's
``topics.*`` parameters, whose defaults (``TopicsConfig``) are the topics every recording uses.
"""

from __future__ import annotations

from crossmodal_ros.core.node_config import TopicsConfig

LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY = (
    "lidar", "camera", "camera_info", "semantic", "tracks", "odometry")
INPUT_KINDS = (LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY)

#: Input -> the ``TopicsConfig`` field (node parameter ``topics.<field>``) naming its topic.
TOPIC_FIELD = {LIDAR: "lidar_points", CAMERA: "camera_image", CAMERA_INFO: "camera_info",
               SEMANTIC: "camera_semantic", TRACKS: "tracked_objects", ODOMETRY: "odometry"}

#: Input -> the ROS message type recordings carry it in (tracks: the default
#: ``topics.tracked_objects_type``, a MarkerArray).
MESSAGE_TYPE = {LIDAR: "sensor_msgs/msg/PointCloud2", CAMERA: "sensor_msgs/msg/Image",
                CAMERA_INFO: "sensor_msgs/msg/CameraInfo", SEMANTIC: "sensor_msgs/msg/Image",
                TRACKS: TopicsConfig.tracked_objects_type, ODOMETRY: "nav_msgs/msg/Odometry"}


def input_topics(topics: TopicsConfig | None = None) -> dict[str, str]:
    """Input -> topic name under ``topics`` (default: the node's default topics); "" = not read."""
    topics = topics or TopicsConfig()
    return {kind: getattr(topics, name) for kind, name in TOPIC_FIELD.items()}


#: Input -> the node's default topic (what the synthetic world and the importers record on).
DEFAULT_TOPICS = input_topics()
