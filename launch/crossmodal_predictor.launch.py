"""Launch the crossmodal_predictor node in a full ROS 2 install (needs launch / launch_ros).

    ros2 launch crossmodal_ros crossmodal_predictor.launch.py \
        params_file:=/path/to/params.yaml use_sim_time:=true \
        lidar_topic:=/my/points tracks_topic:=/my/objects
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, SetEnvironmentVariable
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "crossmodal_ros"
EXECUTABLE = "crossmodal_predictor"
PARAMS_FILE = "crossmodal_predictor.yaml"
FASTDDS_PROFILE = "fastdds_large_messages.xml"


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    config_dir = os.path.join(share, "config")
    args = [
        DeclareLaunchArgument("params_file", default_value=os.path.join(config_dir, PARAMS_FILE),
                              description="ros__parameters YAML for the node"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="follow /clock (bag replay)"),
        DeclareLaunchArgument("lidar_topic", default_value="/sensing/lidar/points"),
        DeclareLaunchArgument("camera_topic", default_value="/sensing/camera/front/image_raw"),
        DeclareLaunchArgument("camera_info_topic", default_value="/sensing/camera/front/camera_info"),
        DeclareLaunchArgument("tracks_topic", default_value="/perception/tracked_objects"),
        DeclareLaunchArgument("odometry_topic", default_value="/localization/odometry"),
    ]
    env = [
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
        SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", os.path.join(config_dir, FASTDDS_PROFILE)),
    ]
    node = Node(
        package=PACKAGE,
        executable=EXECUTABLE,
        name="crossmodal_predictor",
        output="screen",
        parameters=[LaunchConfiguration("params_file"), {"use_sim_time": LaunchConfiguration("use_sim_time")}],
        remappings=[
            ("/sensing/lidar/points", LaunchConfiguration("lidar_topic")),
            ("/sensing/camera/front/image_raw", LaunchConfiguration("camera_topic")),
            ("/sensing/camera/front/camera_info", LaunchConfiguration("camera_info_topic")),
            ("/perception/tracked_objects", LaunchConfiguration("tracks_topic")),
            ("/localization/odometry", LaunchConfiguration("odometry_topic")),
        ],
    )
    return LaunchDescription(args + env + [node])
