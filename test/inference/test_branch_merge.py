"""``inference.branch_merge`` and ``tools.merge_branches``: one checkpoint from two's branches."""

import dataclasses

import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.inference.branch_merge import merge_branches
from crossmodal_ros.inference.checkpoint import (PreprocessingMismatchError, load_checkpoint, make_checkpoint,
                                                 model_from_checkpoint, save_checkpoint)
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model, resolve_model_config
from crossmodal_ros.tools.merge_branches import file_sha256, main
from crossmodal_ros.training.synthetic_batch import synthetic_batch

INPUTS = InputsConfig()
TINY = ModelConfig(modalities=("bev", "frontal"), cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16,
                   latent_dim=4, encoder_hidden=(32,), decoder_hidden=(32,), mode_scorer=True)


def checkpoint(seed: int, cfg: ModelConfig = TINY, inputs: InputsConfig = INPUTS) -> dict:
    torch.manual_seed(seed)
    ckpt = make_checkpoint(build_model(cfg, inputs), resolve_model_config(cfg, inputs), inputs)
    ckpt["inference"] = {"latent_scale": 1.0, "mode_temperature": 1.5 + seed}
    return ckpt


def modes(ckpt: dict, modality: str):
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=4, seed=3)
    return model_from_checkpoint(ckpt).predict_modes(batch, modality, 8, 3, generator=torch.Generator().manual_seed(1))


def test_each_branch_predicts_what_its_source_predicts():
    base, donor = checkpoint(0), checkpoint(1)
    merged = merge_branches(base, donor, ("frontal",), "donor.pt")
    for got, want in zip(modes(merged, "frontal"), modes(donor, "frontal")):
        torch.testing.assert_close(torch.as_tensor(got), torch.as_tensor(want))
    for got, want in zip(modes(merged, "bev"), modes(base, "bev")):
        torch.testing.assert_close(torch.as_tensor(got), torch.as_tensor(want))
    other = modes(base, "frontal")[1]  # the check can fail: the two sources' camera branches differ
    assert (torch.as_tensor(other) - torch.as_tensor(modes(merged, "frontal")[1])).abs().max() > 1e-3


def test_the_base_keeps_its_settings_and_records_the_lent_branch():
    base, donor = checkpoint(0), checkpoint(1)
    base["optimizer"] = {"state": {}}
    merged = merge_branches(base, donor, ("frontal",), "donor.pt")
    assert merged["inference"] == base["inference"] and merged["branch_sources"] == {"frontal": "donor.pt"}
    assert "optimizer" not in merged


def test_another_architecture_is_refused():
    with pytest.raises(ValueError, match="node_dim"):
        merge_branches(checkpoint(0), checkpoint(1, dataclasses.replace(TINY, node_dim=8)), ("frontal",), "d")


def test_a_checkpoint_from_before_a_field_reads_as_its_default():
    """A donor saved before ``prior_kalman_adaptive_floor_m`` existed merges with a base that has it
    at the default, and is refused against one that sets it."""
    base, donor = checkpoint(0), checkpoint(1)
    del donor["model_config"]["prior_kalman_adaptive_floor_m"]
    merge_branches(base, donor, ("frontal",), "old.pt")
    base["model_config"]["prior_kalman_adaptive_floor_m"] = 0.02
    with pytest.raises(ValueError, match="prior_kalman_adaptive_floor_m"):
        merge_branches(base, donor, ("frontal",), "old.pt")


def test_another_preprocessing_is_refused():
    other = dataclasses.replace(INPUTS, bev=dataclasses.replace(INPUTS.bev, resolution_m=0.25))
    with pytest.raises(PreprocessingMismatchError):
        merge_branches(checkpoint(0), checkpoint(1, inputs=other), ("frontal",), "d")


def test_a_branch_missing_from_one_is_refused():
    with pytest.raises(ValueError, match="rgb"):
        merge_branches(checkpoint(0), checkpoint(1), ("rgb",), "d")


def test_the_tool_writes_a_loadable_file_naming_its_donor(tmp_path):
    save_checkpoint(tmp_path / "base.pt", checkpoint(0))
    save_checkpoint(tmp_path / "donor.pt", checkpoint(1))
    assert main([str(tmp_path / "base.pt"), "--from", str(tmp_path / "donor.pt"), "--branches", "frontal",
                 "--name", "merged", "--out", str(tmp_path / "out.pt")]) == 0
    out = load_checkpoint(tmp_path / "out.pt")
    assert out["name"] == "merged"
    assert out["branch_sources"] == {"frontal": f"donor.pt (sha256 {file_sha256(tmp_path / 'donor.pt')[:12]})"}
