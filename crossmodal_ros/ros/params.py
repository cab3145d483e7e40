"""ROS parameters declared from ``NodeConfig`` (names = dotted field paths, with descriptions)."""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from crossmodal_ros.core.config_loading import config_from_dict, flatten_dotted, unflatten_dotted
from crossmodal_ros.core.node_config import PARAMETER_DESCRIPTIONS, NodeConfig, validate


def declare_node_parameters(node: Node, defaults: NodeConfig | None = None) -> NodeConfig:
    """Declare every ``NodeConfig`` field as a parameter, read the values back (params file and
    ``-p`` overrides apply) and return the validated config. Raises ``ConfigError``."""
    flat = flatten_dotted(defaults or NodeConfig())
    values = {}
    for name, default in flat.items():
        value = default
        if isinstance(default, tuple):  # numbers -> a DOUBLE_ARRAY, names -> a STRING_ARRAY
            value = [str(x) for x in default] if default and isinstance(default[0], str) else [float(x) for x in default]
        descriptor = ParameterDescriptor(description=PARAMETER_DESCRIPTIONS.get(name, ""))
        node.declare_parameter(name, value, descriptor)
        got = node.get_parameter(name).value
        values[name] = tuple(got) if isinstance(default, tuple) else got
    return validate(config_from_dict(NodeConfig, unflatten_dotted(values), where="parameters"))
