"""The node's planner-facing outputs over loopback DDS: the camera overlay (+ compressed, renamed by
remapping) and the PredictedObjects switch (``autoware_perception_msgs`` is not installable here:
exit code 2)."""

import os
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from bagbuilders import write_tiny_bag
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CompressedImage, Image

from crossmodal_ros.ros.node_process import (
    PARAMS_FILE,
    spin_in_background,
    start_predictor,
    stop_predictor,
)
from crossmodal_ros.ros.probe import PredictorProbe
from crossmodal_ros.ros.replay import replay

pytestmark = pytest.mark.dds


def test_overlay_and_its_compressed_twin_are_published_where_remapping_puts_them(tmp_path, ros_context, domain_id):
    bag = write_tiny_bag(tmp_path / "bag", duration_s=4.0)
    cmd = [sys.executable, "-m", "crossmodal_ros.ros.node", "--ros-args", "--params-file", str(PARAMS_FILE),
           "-p", "model.checkpoint:=constant_velocity", "-p", "outputs.overlay:=true", "-p", "overlay.rate_hz:=5.0",
           "-r", "~/overlay:=/viz/overlay"]  # the compressed twin follows: /viz/overlay/compressed
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    node = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    probe = PredictorProbe(context=ros_context)
    got = {"image": [], "jpeg": []}
    sub = Node("overlay_probe", context=ros_context)
    sub.create_subscription(Image, "/viz/overlay", got["image"].append, qos_profile_sensor_data)
    sub.create_subscription(CompressedImage, "/viz/overlay/compressed", got["jpeg"].append, qos_profile_sensor_data)
    executor = spin_in_background(probe, ros_context)
    executor.add_node(sub)
    try:
        assert probe.wait_for_predictor(60.0), "node did not come up"
        replay(bag, wait_s=15.0, node=Node("test_replay", context=ros_context))
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and len(got["jpeg"]) < 3:
            time.sleep(0.1)
    finally:
        _, out = stop_predictor(node)
        executor.shutdown()
    assert len(got["image"]) >= 3 and len(got["jpeg"]) >= 3, out
    img = got["image"][-1]
    assert img.encoding == "rgb8" and img.width == 64 and img.height == 20 and img.header.frame_id
    pixels = np.frombuffer(bytes(img.data), np.uint8).reshape(img.height, img.width, 3)
    assert pixels.any()
    jpeg = got["jpeg"][-1]
    assert "jpeg" in jpeg.format
    assert cv2.imdecode(np.frombuffer(bytes(jpeg.data), np.uint8), cv2.IMREAD_COLOR).shape == (20, 64, 3)


def test_predicted_objects_without_the_package_exits_2_with_one_line(domain_id):
    node = start_predictor(domain_id, ["model.checkpoint:=constant_velocity", "outputs.predicted_objects:=true"])
    out, _ = node.communicate(timeout=60)
    assert node.returncode == 2, out
    assert "parameter 'outputs.predicted_objects' = True" in out and "autoware_perception_msgs" in out
    assert "Traceback" not in out
