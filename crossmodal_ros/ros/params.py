"""ROS parameters declared from ``NodeConfig`` (names = dotted field paths, with descriptions).

Every descriptor carries the range ``validate`` enforces (``ros2 param describe`` shows it) and
``read_only`` unless the parameter is in ``RUNTIME_PARAMETERS``: those are applied while the
node runs (``on_set_parameters``), every other one is fixed at start-up, so ``ros2 param set``
never reports a success that changes nothing. Topics are renamed by remapping
(``--ros-args -r /sensing/lidar/points:=/my/points``), not by parameters: a ``topics.*`` override
(an old params file) is refused at start-up with that hint, not silently ignored.
"""

from __future__ import annotations

import dataclasses
import math

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node

from crossmodal_ros.core.config_loading import ConfigError, flatten_dotted, unflatten_dotted
from crossmodal_ros.core.node_config import (
    PARAMETER_DESCRIPTIONS,
    NodeConfig,
    check_removed_parameters,
    node_config_from_dict,
)

#: Parameters applied at run time (the rest are read-only after start-up).
RUNTIME_PARAMETERS = frozenset({
    "health.lidar_timeout_s", "health.lidar_degraded_timeout_s", "health.camera_timeout_s", "health.semantic_timeout_s", "health.tracks_timeout_s",
    "health.odometry_timeout_s", "health.startup_grace_s", "branch.hysteresis_s", "branch.min_dwell_s",
    "markers.lifetime_s", "markers.line_width_m", "markers.height_m", "markers.max_modes", "markers.text",
    "cycle.diagnostics_period_s",
})
_BIG = 1e9
#: [min, max] shown in the descriptors; ``validate`` is the authority (it also rejects 0 where > 0 is needed).
RANGES: dict[str, tuple[float, float]] = {
    "cycle.timer_period_s": (0.0, _BIG), "cycle.torch_threads": (1, 1024), "cycle.diagnostics_period_s": (0.0, _BIG),
    "health.lidar_timeout_s": (0.0, _BIG), "health.camera_timeout_s": (0.0, _BIG),
    "health.semantic_timeout_s": (0.0, _BIG), "health.tracks_timeout_s": (0.0, _BIG),
    "health.odometry_timeout_s": (0.0, _BIG), "health.min_points": (0, 2**31 - 1),
    "health.max_nonfinite_fraction": (0.0, 1.0), "health.startup_grace_s": (0.0, 1.0),
    "health.stats_window_s": (1.0, 60.0), "branch.hysteresis_s": (0.0, _BIG), "branch.min_dwell_s": (0.0, _BIG),
    "markers.lifetime_s": (0.0, _BIG), "markers.line_width_m": (0.0, _BIG), "markers.max_modes": (1, 1024),
    "model.num_samples": (1, 10_000),
}


def descriptor(name: str, default) -> ParameterDescriptor:
    """Description, range (when known) and read-only flag of parameter ``name``."""
    d = ParameterDescriptor(description=PARAMETER_DESCRIPTIONS.get(name, ""), read_only=name not in RUNTIME_PARAMETERS)
    lo_hi = RANGES.get(name)
    if lo_hi is not None and isinstance(default, bool):
        lo_hi = None
    if lo_hi is not None and isinstance(default, int):
        d.integer_range = [IntegerRange(from_value=int(lo_hi[0]), to_value=int(lo_hi[1]), step=1)]
    elif lo_hi is not None and isinstance(default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(lo_hi[0]), to_value=float(lo_hi[1]), step=0.0)]
    return d


def declare_node_parameters(node: Node, defaults: NodeConfig | None = None) -> NodeConfig:
    """Declare every ``NodeConfig`` field as a parameter, read the values back (params file and
    ``-p`` overrides apply) and return the validated config. Raises ``ConfigError`` naming the
    parameter (an override outside its descriptor's range gets ``validate``'s message; an override
    of a removed parameter such as ``topics.lidar_points`` says what replaced it)."""
    check_removed_parameters(node._parameter_overrides)  # rclpy would ignore undeclared ones silently
    flat = flatten_dotted(defaults or NodeConfig())
    values = {}
    for name, default in flat.items():
        value = default
        if isinstance(default, tuple):  # numbers -> a DOUBLE_ARRAY, names -> a STRING_ARRAY
            value = [str(x) for x in default] if default and isinstance(default[0], str) else [float(x) for x in default]
        try:
            node.declare_parameter(name, value, descriptor(name, default))
        except InvalidParameterValueException:
            override = node._parameter_overrides.get(name)
            bad = override.value if override is not None else value
            node_config_from_dict(unflatten_dotted({**flat, name: bad}))
            lo, hi = RANGES.get(name, (math.nan, math.nan))
            raise ConfigError(f"parameter '{name}' = {bad!r}: must be in [{lo:g}, {hi:g}]") from None
        got = node.get_parameter(name).value
        values[name] = tuple(got) if isinstance(default, tuple) else got
    return node_config_from_dict(unflatten_dotted(values))


def updated_config(config: NodeConfig, changes: dict) -> NodeConfig:
    """``config`` with the dotted-name ``changes`` applied and validated (raises ``ConfigError``)."""
    flat = {**flatten_dotted(config), **changes}
    return node_config_from_dict(unflatten_dotted(flat))


def on_set_parameters(node, params) -> SetParametersResult:
    """Set-parameters callback of the node: validate the new values together with the current
    config and hand the result to ``node.apply_config``; refuse (with the reason) otherwise.
    rclpy has already refused read-only parameters and values outside the ranges."""
    known = flatten_dotted(node.config)
    changes = {}
    for p in params:
        if p.name not in known:
            continue  # use_sim_time and other parameters rclpy owns
        if p.name not in RUNTIME_PARAMETERS:
            return SetParametersResult(successful=False, reason=f"'{p.name}' is read-only after start-up")
        changes[p.name] = tuple(p.value) if isinstance(known[p.name], tuple) else p.value
    if not changes:
        return SetParametersResult(successful=True)
    try:
        config = updated_config(node.config, changes)
    except ConfigError as err:
        return SetParametersResult(successful=False, reason=str(err))
    node.apply_config(dataclasses.replace(config))
    return SetParametersResult(successful=True)
