"""Every shipped training config loads (most extend another through ``base:``); the ablation
arms but the paper config build."""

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


def test_every_recipe_resolves_with_its_bases_to_a_run_folder_of_its_own():
    # a recipe that inherited its base's out_dir would resume the base's run (train.resume)
    out_dirs = [load_experiment_config(p).train.out_dir for p in sorted(CONFIG_DIR.glob("*.yaml"))]
    assert len(out_dirs) > 30 and len(set(out_dirs)) == len(out_dirs)


def test_unknown_key_rejected(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("model:\n  variant: full\n  nope: 1\n")
    with pytest.raises(ConfigError, match="nope"):
        load_experiment_config(p)
