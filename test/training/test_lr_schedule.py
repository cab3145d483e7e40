"""The learning-rate schedule of a budgeted run: progress, the cosine factor, and the loop using it."""

import dataclasses
import math

import pytest

from crossmodal_ros.inference.checkpoint import load_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.config import ExperimentConfig, TrainConfig
from crossmodal_ros.training.loop import train
from crossmodal_ros.training.lr_schedule import budget_progress, lr_factor

from synthetic_windows import WindowList, collate
from test.training.test_loop import INPUTS


def test_progress_is_the_larger_used_fraction_of_the_budgets():
    assert budget_progress(50, 30.0, 100, 0.0) == 0.5
    assert budget_progress(50, 30.0, 0, 60.0) == 0.5
    assert budget_progress(10, 45.0, 100, 60.0) == 0.75
    assert budget_progress(500, 0.0, 100, 0.0) == 1.0
    assert budget_progress(7, 3.0, 0, 0.0) == 0.0


def test_cosine_runs_from_one_to_the_final_fraction():
    assert lr_factor("cosine", 0.0, 0.05) == 1.0
    assert lr_factor("cosine", 1.0, 0.05) == pytest.approx(0.05)
    assert lr_factor("cosine", 0.5, 0.05) == pytest.approx(0.525)
    assert lr_factor("cosine", 0.25, 0.0) == pytest.approx(0.5 * (1 + math.cos(math.pi / 4)))
    assert lr_factor("constant", 0.9, 0.05) == 1.0
    with pytest.raises(ValueError, match="lr_schedule"):
        lr_factor("step", 0.5, 0.05)


SMALL = ModelConfig(variant="trajectory_only", node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                    encoder_hidden=(32,), decoder_hidden=(32,))


def test_a_cosine_run_ends_at_the_final_rate_and_stores_its_minutes(tmp_path):
    cfg = ExperimentConfig(model=SMALL, train=TrainConfig(
        out_dir=str(tmp_path / "run"), epochs=5, max_steps=4, batch_size=4, val_every_steps=0, train_samples=3,
        val_samples=3, log_every_steps=0, lr=1e-3, lr_schedule="cosine", lr_final_fraction=0.1))
    assert train(cfg, INPUTS, WindowList(8, 0), None, collate).steps == 4
    last = load_checkpoint(tmp_path / "run" / "last.pt")
    # the 4th step ran at progress 3/4 of the budget
    assert last["optimizer"]["param_groups"][0]["lr"] == pytest.approx(1e-3 * lr_factor("cosine", 0.75, 0.1))
    assert last["train_minutes"] > 0.0


def test_a_resumed_run_counts_the_earlier_minutes_against_max_minutes(tmp_path):
    cfg = ExperimentConfig(model=SMALL, train=TrainConfig(
        out_dir=str(tmp_path / "run"), epochs=1, batch_size=4, val_every_steps=0, train_samples=3, val_samples=3,
        log_every_steps=0))
    train(cfg, INPUTS, WindowList(8, 0), None, collate)
    minutes = load_checkpoint(tmp_path / "run" / "last.pt")["train_minutes"]
    # a budget already spent by the first session: the resumed run takes no step
    spent = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, epochs=3, max_minutes=minutes))
    assert train(spent, INPUTS, WindowList(8, 0), None, collate).steps == 2


def test_a_schedule_without_a_budget_is_refused(tmp_path):
    cfg = ExperimentConfig(model=SMALL, train=TrainConfig(out_dir=str(tmp_path / "run"), lr_schedule="cosine"))
    with pytest.raises(ValueError, match="needs a budget"):
        train(cfg, INPUTS, WindowList(4, 0), None, collate)
