"""``frontal_m``: the camera branch in metres (``networks.model``), warm-started from a tracks-only
model (``training.tracks_warm_start``), added to a checkpoint (``inference.branch_merge``) and
serving the node's ``rgb`` branch (``inference.learned_predictor``)."""

import dataclasses

import numpy as np
import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.inference.branch_merge import merge_branches
from crossmodal_ros.inference.checkpoint import make_checkpoint, model_from_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model, resolve_model_config
from crossmodal_ros.tools.train import variant_fields
from crossmodal_ros.training.synthetic_batch import synthetic_batch
from crossmodal_ros.training.tracks_warm_start import freeze_tracks_parts, warm_start_from_tracks

INPUTS = InputsConfig()
TINY = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(16,), decoder_hidden=(16,), prior="kalman_cv", agent_frame=True,
            decoder_basis="polynomial", mode_scorer=True)
CAMERA = ModelConfig(variant="full", modalities=("frontal_m",), **TINY)
TRACKS = dataclasses.replace(CAMERA, variant="trajectory_only", modalities=("bev",))


def warm_models(seed: int = 0):
    torch.manual_seed(seed)
    tracks = build_model(TRACKS, INPUTS).eval()
    camera = build_model(CAMERA, INPUTS).eval()
    warm_start_from_tracks(camera, tracks.state_dict(), "frontal_m")
    return tracks, camera


def batch_with_unseen_neighbours():
    """Agent 0 of every window is not seen by the camera (``synthetic_batch``) and is a neighbour."""
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=5, seed=3)
    assert not batch["frontal_valid"][:, 0].any()
    assert (batch["neighbor_idx"][:, 1:] == 0).any()
    return batch


def test_the_warm_started_camera_branch_predicts_the_tracks_model_in_metres():
    tracks, camera = warm_models()
    batch = batch_with_unseen_neighbours()
    got, seen = camera.predict(batch, "frontal_m", 1)
    want, _ = tracks.predict(batch, "bev", 1)
    # equal also where a neighbour is one the camera does not see: every tracked agent is a node
    np.testing.assert_allclose(got[seen].numpy(), want[seen].numpy(), atol=1e-5)
    assert seen.sum() == 8


def test_the_camera_branch_serves_only_the_agents_the_camera_sees():
    _, camera = warm_models()
    batch = batch_with_unseen_neighbours()
    _, seen = camera.predict(batch, "frontal_m", 1)
    assert torch.equal(seen, batch["frontal_valid"])


def test_its_targets_are_metres_at_every_valid_step():
    """No pixel-range rule: the top-down future, masked by ``future_valid`` only."""
    _, camera = warm_models()
    batch = batch_with_unseen_neighbours()
    batch["frontal_future_px"] = torch.full_like(batch["frontal_future_px"], 1e6)  # far outside the image
    out = camera.train()(batch, num_samples=2)["views"]["frontal_m"]
    want = batch["future_valid"] & batch["frontal_valid"].unsqueeze(-1)
    assert torch.equal(out["step_mask"], want)


def test_the_camera_rasters_reach_the_seen_agents_once_learnt():
    _, camera = warm_models()
    branch = camera.branches["frontal_m"]
    with torch.no_grad():  # as if learnt: the zeroed last layers and the Omega projection set
        for layer in (branch.external.cnn2d.sets[-1][-1], branch.external.cnn3d.merge_time,
                      branch.target_encoder.omega_proj):
            layer.weight.normal_()
    batch = batch_with_unseen_neighbours()
    other = dict(batch, frontal_static=torch.zeros_like(batch["frontal_static"]))
    a, seen = camera.predict(batch, "frontal_m", 1)
    b, _ = camera.predict(other, "frontal_m", 1)
    assert (a[seen] - b[seen]).abs().max() > 1e-5  # exactly 0 at the warm start (the first test)


def test_freezing_leaves_only_its_environment_terms_trainable():
    tracks, camera = warm_models()
    frozen = set(freeze_tracks_parts(camera, "frontal_m"))
    assert frozen == {name.replace("branches.bev.", "branches.frontal_m.") for name in tracks.state_dict()}
    trainable = {name.split(".")[2] for name, p in camera.named_parameters() if p.requires_grad}
    assert trainable == {"external", "target_encoder"}


def test_it_reads_the_camera_fields_and_the_top_down_positions_without_the_top_down_rasters():
    fields = set(variant_fields("full", ("frontal_m",)))
    assert {"bev_past_m", "bev_future_m", "frontal_static", "frontal_flow", "frontal_past_px", "frontal_valid"} <= fields
    assert not fields & {"bev_static", "bev_flow"}


def checkpoint(cfg: ModelConfig, seed: int) -> dict:
    torch.manual_seed(seed)
    return make_checkpoint(build_model(cfg, INPUTS), resolve_model_config(cfg, INPUTS), INPUTS)


def test_a_merge_adds_the_camera_branch_to_a_checkpoint_without_one():
    base = checkpoint(dataclasses.replace(CAMERA, modalities=("bev", "frontal")), 0)
    donor = checkpoint(CAMERA, 1)
    merged = merge_branches(base, donor, ("frontal_m",), "camera.pt")
    assert list(merged["model_config"]["modalities"]) == ["bev", "frontal", "frontal_m"]
    batch = batch_with_unseen_neighbours()
    got = model_from_checkpoint(merged).predict(batch, "frontal_m", 1)[0]
    want = model_from_checkpoint(donor).predict(batch, "frontal_m", 1)[0]
    torch.testing.assert_close(got, want)
    torch.testing.assert_close(model_from_checkpoint(merged).predict(batch, "bev", 1)[0],
                               model_from_checkpoint(base).predict(batch, "bev", 1)[0])


def test_a_merge_of_a_branch_the_donor_lacks_is_refused():
    base = checkpoint(dataclasses.replace(CAMERA, modalities=("bev", "frontal")), 0)
    with pytest.raises(ValueError, match="frontal_m"):
        merge_branches(base, base, ("frontal_m",), "itself")
