from pathlib import Path

import pytest
import yaml

from crossmodal_ros.core.config_loading import ConfigError, config_from_dict, flatten_dotted, unflatten_dotted
from crossmodal_ros.core.node_config import (
    PARAMETER_DESCRIPTIONS,
    NodeConfig,
    node_config_from_dict,
    node_config_from_params_file,
    validate,
)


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
    ("model.latent_scale", -1.0, "must be a number >= 0"),
    ("model.mode_temperature", -0.5, "must be a number >= 0"),
    ("model.mode_samples", -3, "must be >= 0"),
    ("inputs.tracked_objects_type", "foo_msgs/msg/Bar", "must be one of"),
    ("extrinsics.lidar_xyz_m", (1.0, 2.0), "three finite numbers"),
    ("inputs.semantic", "", "must be true or false"),
    ("outputs.overlay", "~/overlay", "must be true or false"),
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


def test_a_topics_section_is_refused_with_the_remapping_hint(tmp_path):
    with pytest.raises(ConfigError) as err:
        node_config_from_dict({"topics": {"lidar_points": "/my/points"}})
    assert str(err.value).startswith("parameter 'topics.lidar_points': topics are renamed by remapping")
    assert "--ros-args -r /sensing/lidar/points:=/my/points" in str(err.value) and "\n" not in str(err.value)
    old = tmp_path / "old.yaml"
    old.write_text("/**:\n  ros__parameters:\n    topics:\n      overlay: ''\n      odometry: /odom\n")
    with pytest.raises(ConfigError, match=r"parameter 'topics.odometry' \(and 1 more\): topics are renamed by remapping"):
        node_config_from_params_file(old)
    with pytest.raises(ConfigError, match="parameter 'topics': topics are renamed by remapping"):
        node_config_from_dict({"topics": None})  # an empty 'topics:' in YAML


def test_the_switches_default_to_semantic_on_and_optional_outputs_off():
    c = NodeConfig()
    assert c.inputs.semantic and not c.outputs.overlay and not c.outputs.predicted_objects
    assert c.inputs.tracked_objects_type == "visualization_msgs/msg/MarkerArray"
    assert all("rename by remapping" in PARAMETER_DESCRIPTIONS[n] or "remap it" in PARAMETER_DESCRIPTIONS[n]
               for n in ("inputs.tracked_objects_type", "inputs.semantic", "outputs.overlay",
                         "outputs.predicted_objects"))
