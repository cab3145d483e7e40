"""``crossmodal-calibration --store``: the fitted settings travel into a copy of the checkpoint."""

import json

import pytest
import torch
from tiny_checkpoint import tiny_splits_and_checkpoint

from crossmodal_ros.inference.checkpoint import load_checkpoint, resolve_inference
from crossmodal_ros.tools import calibration


@pytest.fixture(scope="module")
def splits(tmp_path_factory):
    root = tmp_path_factory.mktemp("calib")
    path = tiny_splits_and_checkpoint(root, "test", "val", 8_000_110)
    ckpt = load_checkpoint(path)  # as a training run saves it: with its resume state
    ckpt.update(optimizer={"state": {}, "param_groups": []}, torch_rng_state=torch.get_rng_state())
    torch.save(ckpt, path)
    return root, path


def test_store_writes_the_scale_and_the_nll_temperature(splits):
    root, path = splits
    out = root / "stored.pt"
    rc = calibration.main(["--data", str(root / "test"), "--fit-data", str(root / "val"), "--checkpoint", str(path),
                           "--out", str(root / "report"), "--num-samples", "6", "--latent-scale", "0.75",
                           "--mode-samples", "9", "--store", str(out)])
    assert rc == 0
    report = json.loads((root / "report.json").read_text())
    stored = load_checkpoint(out)
    assert stored["inference"]["latent_scale"] == 0.75
    assert stored["inference"]["mode_samples"] == 9 and report["mode_samples"] == 9
    assert stored["inference"]["mode_temperature"] == pytest.approx(report["fitted_temperature_nll"])
    assert resolve_inference(stored, 0.0, 0.0)[0]["latent_scale"] == 0.75
    assert "optimizer" not in stored and "torch_rng_state" not in stored
    assert torch.equal(stored["state_dict"]["branches.bev.decoder.net.out.weight"],
                       load_checkpoint(path)["state_dict"]["branches.bev.decoder.net.out.weight"])


def test_store_refuses_to_fit_on_the_reported_split(splits):
    root, path = splits
    with pytest.raises(SystemExit):
        calibration.main(["--data", str(root / "test"), "--fit-data", str(root / "test"), "--checkpoint", str(path),
                          "--out", str(root / "r2"), "--store", str(root / "x.pt")])
