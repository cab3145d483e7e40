"""``crossmodal-train``: the training tool reads its datasets as the config names them."""

import json
import logging

import pytest
import yaml
from tiny_checkpoint import TINY, tiny_splits_and_checkpoint

from crossmodal_ros.core.config_loading import config_to_dict
from crossmodal_ros.data.dataset import TrajectoryDataset
from crossmodal_ros.tools import train as train_tool
from crossmodal_ros.training.config import ExperimentConfig, TrainConfig


def two_split_config(tmp_path, seed):
    """Splits ``a`` and ``b`` (one tiny recording each) and a one-step config training on both."""
    tiny_splits_and_checkpoint(tmp_path, "a", "b", seed)
    cfg = ExperimentConfig(model=TINY, train=TrainConfig(
        train_data=str(tmp_path / "a"), extra_train_data=(str(tmp_path / "b"),), val_data="",
        out_dir=str(tmp_path / "run"), max_steps=1, batch_size=2, val_every_steps=0, train_samples=2))
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(config_to_dict(cfg)))
    return path


def test_extra_train_data_is_read_with_train_data(tmp_path, caplog):
    path = two_split_config(tmp_path, 8_000_120)
    with caplog.at_level(logging.INFO, logger="crossmodal_ros.tools.train"):
        assert train_tool.main(["--config", str(path)]) == 0
    windows = len(TrajectoryDataset(tmp_path / "a")) + len(TrajectoryDataset(tmp_path / "b"))
    assert f"on {windows} windows" in caplog.text
    assert (tmp_path / "run" / "last.pt").is_file()


def test_extra_train_data_of_another_flow_method_is_refused(tmp_path):
    path = two_split_config(tmp_path, 8_000_121)
    desc = json.loads((tmp_path / "b" / "dataset.json").read_text())
    desc["flow_method"] = "farneback"
    (tmp_path / "b" / "dataset.json").write_text(json.dumps(desc))
    with pytest.raises(ValueError, match="flow method"):
        train_tool.main(["--config", str(path)])
