"""The training loop runs, writes best/last checkpoints and resumes; evaluation tables."""

import numpy as np
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.metrics.evaluation import evaluate, results_from_errors
from crossmodal_ros.inference.checkpoint import load_checkpoint, model_from_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.config import ExperimentConfig, TrainConfig
from crossmodal_ros.training.loop import train
from synthetic_windows import WindowList, collate

INPUTS = InputsConfig()


def test_train_resume_and_evaluate(tmp_path):
    cfg = ExperimentConfig(
        model=ModelConfig(variant="trajectory_only", node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                          encoder_hidden=(32,), decoder_hidden=(32,)),
        train=TrainConfig(out_dir=str(tmp_path / "run"), epochs=2, batch_size=4, val_every_steps=0, train_samples=3,
                          val_samples=3, log_every_steps=0))
    train_set, val_set = WindowList(8, 0), WindowList(4, 1)
    result = train(cfg, INPUTS, train_set, val_set, collate)
    assert result.steps == 4 and result.epochs == 2
    last = load_checkpoint(tmp_path / "run" / "last.pt")
    assert last["step"] == 4 and "optimizer" in last
    assert np.isfinite(load_checkpoint(tmp_path / "run" / "best.pt")["metrics"]["best_score"])
    # resume: two more epochs continue from step 4
    import dataclasses
    cfg2 = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, epochs=3))
    assert train(cfg2, INPUTS, train_set, val_set, collate).steps == 6
    model = model_from_checkpoint(tmp_path / "run" / "best.pt", node_inputs_cfg=INPUTS)
    errors = evaluate(model, [collate([val_set[i] for i in range(4)])], ("bev",), (1, 5), INPUTS.dt_s, "trajectory_only")
    results = results_from_errors(errors)
    assert set(results) == {"trajectory_only", "constant_velocity"}
    cell = results["trajectory_only"]["N=5"]["bev"]
    # 4 windows x 4 agents, minus agent 1 of each (incomplete future)
    assert cell["count"] == 12 and set(cell["SR"]) == {"1.0m", "1.5m", "2.0m"}
    assert results["constant_velocity"]["N=1"]["bev"]["minFDE"]["4s"] < 2.0  # synthetic agents: constant velocity + 5 cm noise


def test_init_from_starts_from_the_weights_not_the_step(tmp_path):
    """``train.init_from``: a warm start takes the checkpoint's weights (a changed prior is fine)
    and counts steps from 0, with a fresh optimiser."""
    import dataclasses

    small = ModelConfig(variant="trajectory_only", node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                        encoder_hidden=(32,), decoder_hidden=(32,))
    base = ExperimentConfig(model=small, train=TrainConfig(out_dir=str(tmp_path / "a"), epochs=1, batch_size=4,
                                                           val_every_steps=0, train_samples=3, val_samples=3,
                                                           log_every_steps=0))
    train_set = WindowList(8, 0)
    train(base, INPUTS, train_set, None, collate)
    warm = dataclasses.replace(base, model=dataclasses.replace(small, prior="kalman_cv"),
                               train=dataclasses.replace(base.train, out_dir=str(tmp_path / "b"), max_steps=1,
                                                         lr=0.0, init_from=str(tmp_path / "a" / "last.pt")))
    assert train(warm, INPUTS, train_set, None, collate).steps == 1
    a, b = (load_checkpoint(tmp_path / d / "last.pt") for d in ("a", "b"))
    assert b["step"] == 1 and b["model_config"]["prior"] == "kalman_cv"
    for name, weight in a["state_dict"].items():  # lr = 0: the warm start's weights are the source's
        assert torch.equal(weight, b["state_dict"][name]), name
