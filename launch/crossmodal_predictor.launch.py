"""Launch the crossmodal_predictor node in a full ROS 2 install (needs launch / launch_ros).

    ros2 launch crossmodal_ros crossmodal_predictor.launch.py \
        params_file:=/path/to/params.yaml use_sim_time:=true \
        lidar_topic:=/my/points tracks_topic:=/my/objects

Topics are renamed by remapping only (the ``*_topic`` arguments of the inputs; the node has no
topic-name parameters), as nav2 does; the outputs (``~/markers``, ...) are remapped in a launch
file of your own (``remappings=``) or with ``ros2 run ... --ros-args -r``. DDS settings are set
for the node's process only, and only when asked (they used to be exported to everything
launched after this file):

- ``fastdds_profile:=/path/profile.xml`` sets ``FASTRTPS_DEFAULT_PROFILES_FILE`` for the node.
  Left empty, the node starts its own participant with the shipped large-message profile
  unless the environment already names one (docs/reliability.md);
- ``localhost_only:=true`` sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` for the node.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription

PACKAGE = "crossmodal_ros"
EXECUTABLE = "crossmodal_predictor"
PARAMS_FILE = "crossmodal_predictor.yaml"
FASTDDS_PROFILE = "fastdds_large_messages.xml"
#: Remapped topic -> launch argument (defaults: the node's topics).
TOPIC_ARGUMENTS = {
    "/sensing/lidar/points": "lidar_topic",
    "/sensing/camera/front/image_raw": "camera_topic",
    "/sensing/camera/front/camera_info": "camera_info_topic",
    "/sensing/camera/front/semantic": "semantic_topic",
    "/perception/tracked_objects": "tracks_topic",
    "/localization/odometry": "odometry_topic",
}


def node_environment(fastdds_profile: str, localhost_only: str) -> dict:
    """The environment added to the node's process only (empty unless asked)."""
    env = {}
    if fastdds_profile:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = fastdds_profile
    if localhost_only.strip().lower() in ("true", "1", "yes"):
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def _node(context):
    def get(name: str) -> str:
        return LaunchConfiguration(name).perform(context)

    return [Node(
        package=PACKAGE,
        executable=EXECUTABLE,
        name="crossmodal_predictor",
        output="screen",
        parameters=[get("params_file"), {"use_sim_time": get("use_sim_time").lower() == "true"}],
        remappings=[(topic, get(arg)) for topic, arg in TOPIC_ARGUMENTS.items()],
        additional_env=node_environment(get("fastdds_profile"), get("localhost_only")),
    )]


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    config_dir = os.path.join(share, "config")
    args = [
        DeclareLaunchArgument("params_file", default_value=os.path.join(config_dir, PARAMS_FILE),
                              description="ros__parameters YAML for the node"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="follow /clock (bag replay)"),
        DeclareLaunchArgument("fastdds_profile", default_value="",
                              description="Fast DDS profiles XML for the node only (e.g. "
                                          f"{os.path.join(config_dir, FASTDDS_PROFILE)}); empty: the node's default"),
        DeclareLaunchArgument("localhost_only", default_value="false",
                              description="true: the node discovers peers on this machine only"),
        *[DeclareLaunchArgument(arg, default_value=topic, description=f"remap {topic}")
          for topic, arg in TOPIC_ARGUMENTS.items()],
    ]
    return LaunchDescription([*args, OpaqueFunction(function=_node)])
