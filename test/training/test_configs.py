"""Every shipped training config loads; all but the paper config build."""

from pathlib import Path

import pytest

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.training.config import load_experiment_config

CONFIG_DIR = Path(__file__).resolve().parents[2] / "config" / "train"
NAMES = ["compact", "paper", "no_env", "no_soc", "no_reg", "single_modal", "fusion", "trajectory_only"]


@pytest.mark.parametrize("name", NAMES)
def test_config_loads(name):
    cfg = load_experiment_config(CONFIG_DIR / f"{name}.yaml", ["train.epochs=1"])
    assert cfg.train.epochs == 1
    if name != "paper":  # the paper's decoder has billions of parameters
        build_model(cfg.model, InputsConfig())


def test_unknown_key_rejected(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("model:\n  variant: full\n  nope: 1\n")
    with pytest.raises(ConfigError, match="nope"):
        load_experiment_config(p)
