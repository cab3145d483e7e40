"""Checkpoint round trip with weights_only=True and the preprocessing-mismatch error."""

import dataclasses

import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.networks.registry import resolve_model_config
from crossmodal_ros.inference.checkpoint import (
    PreprocessingMismatchError,
    check_preprocessing,
    make_checkpoint,
    model_from_checkpoint,
    save_checkpoint,
)
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.synthetic_batch import synthetic_batch

INPUTS = InputsConfig()
TINY = ModelConfig(cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                   encoder_hidden=(32,), decoder_hidden=(32,))


def test_round_trip_weights_only(tmp_path):
    torch.manual_seed(0)
    model = build_model(TINY, INPUTS).eval()
    cfg = resolve_model_config(TINY, INPUTS)
    path = save_checkpoint(tmp_path / "m.pt", make_checkpoint(model, cfg, INPUTS, metrics={"val/minADE": 1.5}))
    raw = torch.load(path, weights_only=True)
    assert raw["variant"] == "full" and raw["flow_method"] == INPUTS.flow_method
    assert raw["metrics"] == {"val/minADE": 1.5} and raw["inputs_config"]["bev"]["size_px"] == 160
    loaded = model_from_checkpoint(path, node_inputs_cfg=INPUTS)
    batch = synthetic_batch(INPUTS, with_targets=False)
    assert torch.equal(model.predict(batch, "bev", 1)[0], loaded.predict(batch, "bev", 1)[0])


def test_preprocessing_mismatch_is_a_clear_error(tmp_path):
    node = dataclasses.replace(INPUTS, flow_method="tvl1", bev=dataclasses.replace(INPUTS.bev, resolution_m=0.25))
    with pytest.raises(PreprocessingMismatchError, match=r"flow_method: checkpoint='dis' node='tvl1'") as err:
        check_preprocessing(INPUTS, node)
    assert "bev.resolution_m" in str(err.value)
    check_preprocessing(INPUTS, dataclasses.replace(INPUTS, max_agents=7))  # runtime cap only: fine
    model = build_model(TINY, INPUTS)
    path = save_checkpoint(tmp_path / "m.pt", make_checkpoint(model, resolve_model_config(TINY, INPUTS), INPUTS))
    with pytest.raises(PreprocessingMismatchError):
        model_from_checkpoint(path, node_inputs_cfg=node)


def test_inference_settings_come_from_the_checkpoint_unless_given():
    from crossmodal_ros.inference.checkpoint import inference_settings_of, resolve_inference

    assert inference_settings_of({}) == {"latent_scale": 1.0, "mode_temperature": 1.0, "mode_samples": 0.0}
    ckpt = {"inference": {"latent_scale": 0.75, "mode_temperature": 1.3, "fitted_on": "val"}}
    values, source = resolve_inference(ckpt, 0.0, 0.0)
    assert values == {"latent_scale": 0.75, "mode_temperature": 1.3, "mode_samples": 0.0}
    assert source == {"latent_scale": "checkpoint", "mode_temperature": "checkpoint", "mode_samples": "checkpoint"}
    values, source = resolve_inference(ckpt, 0.5, 0.0)
    assert values == {"latent_scale": 0.5, "mode_temperature": 1.3, "mode_samples": 0.0}
    assert source["latent_scale"] == "parameter"
    ckpt["inference"]["mode_samples"] = 40
    assert resolve_inference(ckpt, 0.0, 0.0)[0]["mode_samples"] == 40.0
    assert resolve_inference(ckpt, 0.0, 0.0, 60)[0]["mode_samples"] == 60.0
