"""The crossmodal-sim CLI: suite seeds per split are disjoint; preview writes PNGs."""

from __future__ import annotations

import pytest

from crossmodal_ros.tools.sim import SPLIT_SEED_BASE, main, suite_seed


def test_split_seeds_disjoint():
    seeds = {s: {suite_seed(s, i) for i in range(10000)} for s in SPLIT_SEED_BASE}
    assert not (seeds["train"] & seeds["val"]) and not (seeds["train"] & seeds["test"]) and not (seeds["val"] & seeds["test"])


@pytest.mark.slow
def test_suite_and_preview(tmp_path, capsys):
    assert main(["--suite", "2", "--split", "val", "--duration-s", "0.2", "--out", str(tmp_path), "--no-camera",
                 "--agents", "6"]) == 0
    assert (tmp_path / "val" / "000" / "bag" / "metadata.yaml").exists()
    assert (tmp_path / "val" / "001" / "ground_truth.npz").exists()
    assert main(["--seed", "4", "--out", str(tmp_path / "prev"), "--preview", "--agents", "10"]) == 0
    out = capsys.readouterr().out
    assert "preview_bev.png" in out and "preview_camera.png" in out
