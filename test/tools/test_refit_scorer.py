"""``python -m crossmodal_ros.tools.refit_scorer``: a new head, nothing else changed, the old
temperature dropped, the curve written."""

import json

import pytest
import torch
from tiny_checkpoint import tiny_splits_and_checkpoint
from torch.utils.data import DataLoader

from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
from crossmodal_ros.inference.checkpoint import inference_settings_of, load_checkpoint, model_from_checkpoint
from crossmodal_ros.tools import refit_scorer
from crossmodal_ros.training.scorer_refit import collect_examples


@pytest.fixture(scope="module")
def splits(tmp_path_factory):
    root = tmp_path_factory.mktemp("refit")
    return root, tiny_splits_and_checkpoint(root, "train", "val", 8_000_120,
                                            {"latent_scale": 1.0, "mode_temperature": 1.5, "fitted_on": "somewhere"})


def test_candidate_sets_share_z0_and_differ_in_their_draws(splits):
    root, path = splits
    model = model_from_checkpoint(path)
    loader = DataLoader(TrajectoryDataset(str(root / "train")), batch_size=4, collate_fn=collate_samples)
    ex = collect_examples(model, [next(iter(loader))], "bev", 8, 4, 3, torch.Generator().manual_seed(0))
    assert ex.candidates.shape[1:] == (3, 4, 10, 2) and ex.errors.shape == (len(ex), 3, 4)
    assert torch.equal(ex.candidates[:, 0, 0], ex.candidates[:, 1, 0])  # z = 0 in every set
    assert not torch.allclose(ex.candidates[:, 0, 1:], ex.candidates[:, 1, 1:])
    assert bool(torch.isfinite(ex.errors).all()) and float(ex.errors.min()) >= 0.0
    assert torch.equal(ex.errors[:, 0, 0], ex.errors[:, 1, 0])  # z = 0 scores the same in every set


def test_refit_replaces_only_the_head_and_drops_the_old_temperature(splits):
    root, path = splits
    out = root / "refit.pt"
    rc = refit_scorer.main(["--checkpoint", str(path), "--train-data", str(root / "train"), "--val-data",
                            str(root / "val"), "--out", str(out), "--num-samples", "8", "--epochs", "3",
                            "--lr", "0.01", "--batch-size", "32"])
    assert rc == 0
    before, after = load_checkpoint(path), load_checkpoint(out)
    report = json.loads((root / "refit.json").read_text())
    assert [r["epoch"] for r in report["history"]] == [0, 1, 2, 3]
    assert (root / "refit.md").is_file() and (root / "refit.png").is_file()
    changed = {k for k in before["state_dict"] if not torch.equal(before["state_dict"][k], after["state_dict"][k])}
    assert all(k.startswith("branches.bev.scorer.") for k in changed)
    assert bool(changed) == (report["best_epoch"] > 0)
    assert after["scorer_refit"]["best_epoch"] == report["best_epoch"]
    assert after["scorer_refit"]["val_ce_after"] <= after["scorer_refit"]["val_ce_before"]
    assert "mode_temperature" not in after["inference"] and inference_settings_of(after)["mode_temperature"] == 1.0


def test_several_training_splits_are_fitted_on_together(splits):
    root, path = splits
    one, two = root / "one.pt", root / "two.pt"
    common = ["--val-data", str(root / "val"), "--num-samples", "8", "--epochs", "1", "--batch-size", "32"]
    assert refit_scorer.main(["--checkpoint", str(path), "--train-data", str(root / "train"), "--out", str(one),
                              *common]) == 0
    assert refit_scorer.main(["--checkpoint", str(path), "--train-data", str(root / "train"), str(root / "train"),
                              "--out", str(two), *common]) == 0
    r1, r2 = load_checkpoint(one)["scorer_refit"], load_checkpoint(two)["scorer_refit"]
    assert r2["train_targets"] == 2 * r1["train_targets"]
    assert r2["train_data"] == f"{root / 'train'}, {root / 'train'}" and r1["mode_centres"] == "free"


def test_a_soft_target_temperature_is_recorded_in_the_checkpoint_and_the_table(splits):
    root, path = splits
    out = root / "soft.pt"
    assert refit_scorer.main(["--checkpoint", str(path), "--train-data", str(root / "train"), "--val-data",
                              str(root / "val"), "--out", str(out), "--num-samples", "8", "--epochs", "1",
                              "--batch-size", "32", "--target-temperature-m", "1.5"]) == 0
    assert load_checkpoint(out)["scorer_refit"]["target_temperature_m"] == 1.5
    assert "softmax(-FDE / 1.5 m)" in (root / "soft.md").read_text()
