"""``crossmodal-calibration --store``: the fitted settings travel into a copy of the checkpoint."""

import json
import shutil

import pytest
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.inference.checkpoint import load_checkpoint, make_checkpoint, resolve_inference, save_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model, resolve_model_config
from crossmodal_ros.sim.generation import GenerationConfig, generate_split
from crossmodal_ros.tools import calibration

TINY = ModelConfig(cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                   encoder_hidden=(32,), decoder_hidden=(32,), mode_scorer=True)


@pytest.fixture(scope="module")
def splits(tmp_path_factory):
    root = tmp_path_factory.mktemp("calib")
    generate_split("test", [8_000_110], root / "test", GenerationConfig(duration_s=7.2, num_agents=6, camera=False),
                   workers=1, progress=False)  # a seed outside every corpus range
    shutil.copytree(root / "test", root / "val")  # another folder: "fitted on val, reported on test"
    torch.manual_seed(0)
    inputs = InputsConfig()
    model = build_model(TINY, inputs)
    path = save_checkpoint(root / "m.pt", make_checkpoint(model, resolve_model_config(TINY, inputs), inputs))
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
    assert torch.equal(stored["state_dict"]["branches.bev.decoder.net.out.weight"],
                       load_checkpoint(path)["state_dict"]["branches.bev.decoder.net.out.weight"])


def test_store_refuses_to_fit_on_the_reported_split(splits):
    root, path = splits
    with pytest.raises(SystemExit):
        calibration.main(["--data", str(root / "test"), "--fit-data", str(root / "test"), "--checkpoint", str(path),
                          "--out", str(root / "r2"), "--store", str(root / "x.pt")])
