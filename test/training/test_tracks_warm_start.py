"""``train.init_tracks_from``: a LiDAR model warm-started from a tracks-only model, its
environment terms at zero, and ``train.freeze_tracks``: those weights kept fixed
(``training.tracks_warm_start``)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.inference.checkpoint import make_checkpoint, model_from_checkpoint, save_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.node_encoders import TARGET_ABSOLUTE_COLUMNS
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.training.config import ExperimentConfig, TrainConfig
from crossmodal_ros.training.loop import train
from crossmodal_ros.training.synthetic_batch import synthetic_batch
from crossmodal_ros.training.tracks_warm_start import freeze_tracks_parts, warm_start_from_tracks
from synthetic_windows import WindowList, collate

INPUTS = InputsConfig()
TINY = dict(cnn_channels=(4, 4, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
            encoder_hidden=(16,), decoder_hidden=(16,), prior="kalman_cv", agent_frame=True,
            decoder_basis="polynomial", mode_scorer=True)
FULL = ModelConfig(variant="full", modalities=("bev", "frontal"), **TINY)
TRACKS = dataclasses.replace(FULL, variant="trajectory_only", modalities=("bev",))


def models(seed: int = 0):
    torch.manual_seed(seed)
    tracks = build_model(TRACKS, INPUTS).eval()
    full = build_model(FULL, INPUTS).eval()
    return tracks, full


def test_the_warm_started_bev_branch_predicts_what_the_tracks_model_predicts():
    tracks, full = models()
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=5, seed=3)  # random rasters, nonzero
    before = full.predict_modes(batch, "bev", 8, 3, generator=torch.Generator().manual_seed(1))[1]
    warm_start_from_tracks(full, tracks.state_dict())
    got = full.predict_modes(batch, "bev", 8, 3, generator=torch.Generator().manual_seed(1))
    want = tracks.predict_modes(batch, "bev", 8, 3, generator=torch.Generator().manual_seed(1))
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, atol=1e-5)
    assert np.abs(before - want[1]).max() > 1e-2  # the check can fail: a fresh model predicts otherwise


def test_the_environment_terms_start_at_zero_but_learn():
    tracks, full = models()
    warm_start_from_tracks(full, tracks.state_dict())
    bev = full.branches["bev"]
    zeroed = [bev.external.cnn2d.sets[-1][-1], bev.external.cnn3d.merge_time, bev.target_encoder.omega_proj]
    with torch.no_grad():
        assert all(float(layer.weight.abs().sum() + layer.bias.abs().sum()) == 0.0 for layer in zeroed)
        assert float(bev.target_encoder.mlp[0].weight[:, TARGET_ABSOLUTE_COLUMNS].abs().sum()) == 0.0
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=5, seed=3)
    out = full.train()(batch, num_samples=2, zero_z=True)
    out["views"]["bev"]["pred_zero"].square().sum().backward()
    assert all(float(layer.weight.grad.abs().sum()) > 0.0 for layer in zeroed)


def test_the_other_branches_keep_their_own_initialisation():
    tracks, full = models()
    frontal = {k: v.clone() for k, v in full.state_dict().items() if k.startswith("branches.frontal.")}
    copied = warm_start_from_tracks(full, tracks.state_dict())
    assert copied and all(name.startswith("branches.bev.") for name in copied)
    for name, weight in frontal.items():
        assert torch.equal(weight, full.state_dict()[name]), name


def test_a_tracks_model_of_another_size_is_refused():
    _, full = models()
    torch.manual_seed(0)
    narrower = build_model(dataclasses.replace(TRACKS, node_dim=8), INPUTS)
    with pytest.raises(ValueError, match="checkpoint"):
        warm_start_from_tracks(full, narrower.state_dict())


def test_a_model_without_an_environment_is_refused():
    tracks, _ = models()
    other = build_model(TRACKS, INPUTS)
    with pytest.raises(ValueError, match="environment"):
        warm_start_from_tracks(other, tracks.state_dict())


def run_config(out_dir: Path, **train_over) -> ExperimentConfig:
    return ExperimentConfig(model=FULL, train=TrainConfig(out_dir=str(out_dir), max_steps=1, batch_size=2, lr=0.0,
                                                          val_every_steps=0, train_samples=2, val_samples=2,
                                                          log_every_steps=0, **train_over))


def test_training_with_init_tracks_from_starts_from_the_tracks_model(tmp_path):
    tracks, _ = models()
    save_checkpoint(tmp_path / "tracks.pt", make_checkpoint(tracks, TRACKS, INPUTS))
    train(run_config(tmp_path / "run", init_tracks_from=str(tmp_path / "tracks.pt")), INPUTS, WindowList(4, 5, rasters=True), None, collate)
    warm = model_from_checkpoint(tmp_path / "run" / "last.pt", node_inputs_cfg=INPUTS)
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=5, seed=3)
    got = warm.predict_modes(batch, "bev", 8, 3, generator=torch.Generator().manual_seed(1))[1]
    want = tracks.predict_modes(batch, "bev", 8, 3, generator=torch.Generator().manual_seed(1))[1]
    np.testing.assert_allclose(got, want, atol=1e-5)  # lr = 0: step 0's model


def test_two_warm_starts_at_once_are_refused(tmp_path):
    cfg = run_config(tmp_path / "run", init_from="a.pt", init_tracks_from="b.pt")
    with pytest.raises(ValueError, match="set one"):
        train(cfg, INPUTS, WindowList(2, 5, rasters=True), None, collate)


def test_freezing_leaves_only_the_environment_terms_of_the_bev_branch_trainable():
    tracks, full = models()
    frozen = set(freeze_tracks_parts(full))
    trainable = {name for name, p in full.named_parameters() if p.requires_grad}
    assert frozen == {name for name in tracks.state_dict() if name.startswith("branches.bev.")}
    bev_trainable = {name.split(".")[2] + "." + name.split(".")[3] for name in trainable if name.startswith("branches.bev.")}
    assert {n.split(".")[0] for n in bev_trainable} == {"external", "target_encoder"}
    assert {n for n in bev_trainable if n.startswith("target_encoder")} == {"target_encoder.omega_proj"}
    assert any(name.startswith("branches.frontal.") for name in trainable)


def frozen_run_config(out_dir: Path, steps: int, tracks_path: Path) -> ExperimentConfig:
    cfg = run_config(out_dir, init_tracks_from=str(tracks_path), freeze_tracks=True)
    return dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, max_steps=steps, lr=1e-2))


def trained_state(tmp_path: Path, steps: tuple[int, ...]) -> tuple[dict, dict]:
    """-> the warm start's bev weights (the tracks model's, absolute-position columns zeroed) and the
    state after training with them fixed for ``steps``."""
    tracks, _ = models()
    save_checkpoint(tmp_path / "tracks.pt", make_checkpoint(tracks, TRACKS, INPUTS))
    for n in steps:  # a second entry resumes the first run from its last.pt
        train(frozen_run_config(tmp_path / "run", n, tmp_path / "tracks.pt"), INPUTS, WindowList(6, 5, rasters=True),
              None, collate)
    start = {k: v.clone() for k, v in tracks.state_dict().items()}
    start["branches.bev.target_encoder.mlp.0.weight"][:, TARGET_ABSOLUTE_COLUMNS] = 0.0
    return start, model_from_checkpoint(tmp_path / "run" / "last.pt", node_inputs_cfg=INPUTS).state_dict()


def test_training_with_freeze_tracks_moves_only_the_environment_terms(tmp_path):
    start, trained = trained_state(tmp_path, (3,))
    for name, weight in start.items():
        assert torch.equal(weight, trained[name]), name
    assert float(trained["branches.bev.target_encoder.omega_proj.weight"].abs().sum()) > 0.0  # lr 1e-2: it learnt


def test_a_resumed_run_keeps_the_tracks_weights_fixed(tmp_path):
    start, trained = trained_state(tmp_path, (2, 4))
    for name, weight in start.items():
        assert torch.equal(weight, trained[name]), name


def test_freeze_tracks_without_init_tracks_from_is_refused(tmp_path):
    cfg = run_config(tmp_path / "run", freeze_tracks=True)
    with pytest.raises(ValueError, match="init_tracks_from"):
        train(cfg, INPUTS, WindowList(2, 5, rasters=True), None, collate)


def test_a_tracks_model_with_another_prior_is_refused():
    """The weights would load (same shapes) but add their residual to another prior: refused, the
    field named. A checkpoint from before a field existed reads as its default."""
    from crossmodal_ros.core.config_loading import config_to_dict
    from crossmodal_ros.training.tracks_warm_start import check_same_meaning

    tracks, full = models()
    saved = config_to_dict(tracks.cfg)
    check_same_meaning(saved, full.cfg)
    del saved["prior_kalman_adaptive_floor_m"]
    check_same_meaning(saved, full.cfg)
    with pytest.raises(ValueError, match="prior_kalman_adaptive_floor_m: checkpoint 0.0 != config 0.02"):
        check_same_meaning(saved, dataclasses.replace(full.cfg, prior_kalman_adaptive_floor_m=0.02))
