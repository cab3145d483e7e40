"""ros/node: the node's own Fast DDS profile choice and the CameraInfo QoS."""

import time

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo

from crossmodal_ros.ros.node import (
    CAMERA_INFO_QOS,
    FASTDDS_PROFILE,
    use_shipped_fastdds_profile,
)
from crossmodal_ros.ros.node_process import spin_in_background


def test_the_shipped_profile_is_used_unless_the_user_chose_dds_settings():
    env = {}
    line = use_shipped_fastdds_profile(env)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_PROFILE) and "shipped large-message profile" in line
    for chosen in ({"FASTRTPS_DEFAULT_PROFILES_FILE": "/mine.xml"}, {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
                   {"CROSSMODAL_FASTDDS_PROFILE": "off"}):
        env = dict(chosen)
        assert use_shipped_fastdds_profile(env) is None
        assert env.get("FASTRTPS_DEFAULT_PROFILES_FILE") == chosen.get("FASTRTPS_DEFAULT_PROFILES_FILE")


def test_camera_info_subscription_connects_to_a_best_effort_publisher(ros_context):
    node = Node("camera_info_qos_test", context=ros_context)
    got = []
    node.create_subscription(CameraInfo, "/qos_test/camera_info", got.append, CAMERA_INFO_QOS)
    pub = node.create_publisher(CameraInfo, "/qos_test/camera_info",
                                QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = spin_in_background(node, ros_context)
    try:
        deadline = time.monotonic() + 10.0
        while not got and time.monotonic() < deadline:
            pub.publish(CameraInfo(width=64, height=20))
            time.sleep(0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert got and got[0].width == 64
