"""ros/params: descriptors show what validate() enforces; runtime parameters apply, the rest are read-only."""

from types import SimpleNamespace

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.ros.params import (
    RUNTIME_PARAMETERS,
    declare_node_parameters,
    descriptor,
    on_set_parameters,
)


def test_descriptors_carry_ranges_and_read_only():
    d = descriptor("health.max_nonfinite_fraction", 0.5)
    assert d.read_only and d.floating_point_range[0].from_value == 0.0 and d.floating_point_range[0].to_value == 1.0
    d = descriptor("markers.max_modes", 6)
    assert not d.read_only and d.integer_range[0].from_value == 1
    assert descriptor("inputs.semantic", True).read_only and descriptor("outputs.overlay", False).read_only


def fake_node(config=None):
    applied = []
    node = SimpleNamespace(config=config or NodeConfig(), apply_config=applied.append)
    return node, applied


def test_a_runtime_parameter_is_applied():
    node, applied = fake_node()
    result = on_set_parameters(node, [Parameter("branch.hysteresis_s", value=2.5)])
    assert result.successful and applied[0].branch.hysteresis_s == 2.5


def test_a_bad_runtime_value_is_refused_with_validates_message():
    node, applied = fake_node()
    result = on_set_parameters(node, [Parameter("health.lidar_timeout_s", value=0.0)])
    assert not result.successful and not applied
    assert result.reason == "parameter 'health.lidar_timeout_s' = 0.0: must be a positive number"


def test_a_start_up_parameter_is_refused_not_silently_ignored():
    node, applied = fake_node()
    result = on_set_parameters(node, [Parameter("cycle.trigger", value="timer")])
    assert not result.successful and "read-only" in result.reason and not applied
    assert "cycle.trigger" not in RUNTIME_PARAMETERS


def test_parameters_rclpy_owns_pass_through():
    node, applied = fake_node()
    assert on_set_parameters(node, [Parameter("use_sim_time", value=True)]).successful and not applied


def test_out_of_range_override_gets_the_one_line_validate_message(ros_context):
    node = Node("params_test", context=ros_context,
                parameter_overrides=[Parameter("health.max_nonfinite_fraction", value=1.5)])
    try:
        with pytest.raises(Exception, match=r"parameter 'health.max_nonfinite_fraction' = 1.5: must be in \[0, 1\]"):
            declare_node_parameters(node)
    finally:
        node.destroy_node()


def test_declared_parameters_are_described_and_read_only_in_rclpy(ros_context):
    node = Node("params_test2", context=ros_context)
    try:
        config = declare_node_parameters(node)
        assert config == NodeConfig()
        d = node.describe_parameter("health.lidar_timeout_s")
        assert not d.read_only and d.floating_point_range
        result = node.set_parameters([Parameter("cycle.trigger", value="timer")])[0]
        assert not result.successful  # read-only: rclpy refuses before any callback
    finally:
        node.destroy_node()


def test_a_topics_override_is_refused_not_silently_ignored(ros_context):
    node = Node("params_test3", context=ros_context,
                parameter_overrides=[Parameter("topics.lidar_points", value="/my/points")])
    try:
        with pytest.raises(Exception, match=r"parameter 'topics.lidar_points': topics are renamed by remapping"):
            declare_node_parameters(node)
    finally:
        node.destroy_node()


def test_the_helper_thread_is_a_read_only_switch_the_node_can_turn_off(ros_context):
    node = Node("params_test4", context=ros_context,
                parameter_overrides=[Parameter("cycle.helper_thread", value=False)])
    try:
        config = declare_node_parameters(node)
        assert config.cycle.helper_thread is False and NodeConfig().cycle.helper_thread is True
        assert node.describe_parameter("cycle.helper_thread").read_only
    finally:
        node.destroy_node()
