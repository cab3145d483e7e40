from pathlib import Path

import pytest
import yaml

from crossmodal_ros.core.config_loading import ConfigError, config_from_dict, flatten_dotted, unflatten_dotted
from crossmodal_ros.core.node_config import PARAMETER_DESCRIPTIONS, NodeConfig, validate


def test_every_parameter_has_a_description():
    assert set(flatten_dotted(NodeConfig())) == set(PARAMETER_DESCRIPTIONS)


def test_shipped_params_file_matches_the_defaults():
    data = yaml.safe_load(Path("config/crossmodal_predictor.yaml").read_text())["/**"]["ros__parameters"]
    data.pop("use_sim_time")
    loaded = config_from_dict(NodeConfig, {k: {kk: tuple(vv) if isinstance(vv, list) else vv for kk, vv in v.items()}
                                           for k, v in data.items()})
    assert loaded == NodeConfig()


@pytest.mark.parametrize("name, value, message", [
    ("health.lidar_timeout_s", -1.0, "must be a positive number"),
    ("cycle.trigger", "sometimes", "must be 'tracks' or 'timer'"),
    ("health.max_nonfinite_fraction", 1.5, "must be in [0, 1]"),
    ("topics.tracked_objects_type", "foo_msgs/msg/Bar", "must be one of"),
    ("extrinsics.lidar_xyz_m", (1.0, 2.0), "three finite numbers"),
    ("topics.lidar_points", "", "non-empty topic name"),
])
def test_bad_values_are_rejected_naming_the_parameter(name, value, message):
    flat = flatten_dotted(NodeConfig())
    flat[name] = value
    with pytest.raises(ConfigError) as err:
        validate(config_from_dict(NodeConfig, unflatten_dotted(flat)))
    assert name in str(err.value) and message in str(err.value)


def test_unknown_keys_rejected():
    with pytest.raises(ConfigError, match="unknown key"):
        config_from_dict(NodeConfig, {"health": {"lidar_timeout": 1.0}})
