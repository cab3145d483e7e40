"""The node's learned-model path on a tiny bag, with an untrained (randomly initialised) compact
model: this checks the plumbing (inputs -> one batched pass -> frames -> markers), not accuracy."""

import json

import pytest
import torch

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.node_config import ModelSelectionConfig
from crossmodal_ros.inference.predictor_loading import PredictorLoadError, load_predictor
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.tools.predict_bag import main as predict_bag
from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
from crossmodal_ros.training.config import load_experiment_config


@pytest.fixture(scope="module")
def untrained_checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    cfg = load_experiment_config("config/train/compact.yaml")
    inputs = InputsConfig()
    model = build_model(cfg.model, inputs)
    path = tmp_path_factory.mktemp("ckpt") / "untrained.pt"
    ckpt = make_checkpoint(model, cfg.model, inputs)
    ckpt["name"] = "untrained-compact"
    save_checkpoint(path, ckpt)
    return path


def test_node_runs_the_checkpoint_on_both_branches(tiny_bag, tmp_path, untrained_checkpoint):
    summary = tmp_path / "s.json"
    rc = predict_bag([str(tiny_bag), "--out", str(tmp_path / "o"), "--mute", f"{DEFAULT_TOPICS['lidar']}@2-3.5",
                      "--summary-json", str(summary), "--checkpoint", str(untrained_checkpoint)])
    assert rc == 0
    s = json.loads(summary.read_text())
    assert s["silent_cycles"] == 0 and s["model"] == "untrained-compact"
    assert set(s["backends"]) == {"untrained-compact:bev", "untrained-compact:frontal"}


def test_missing_and_corrupt_checkpoints_fail_in_one_line(tmp_path):
    with pytest.raises(PredictorLoadError, match="does not exist"):
        load_predictor(ModelSelectionConfig(checkpoint=str(tmp_path / "nope.pt")))
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(PredictorLoadError, match="cannot load model.checkpoint") as err:
        load_predictor(ModelSelectionConfig(checkpoint=str(bad)))
    assert "\n" not in str(err.value)
