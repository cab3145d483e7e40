"""``python -m crossmodal_ros.tools.cross_track`` on a hand-made paths file."""

from __future__ import annotations

import json

import numpy as np

from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.tools.cross_track import main


def _paths_file(path):
    steps = np.arange(1, 11, dtype=float)[:, None]
    cv = np.concatenate([steps * 4.0, np.zeros_like(steps)], axis=1)  # 10 m/s along +x (0.4 s steps)
    rows = 4
    paths = {
        "stamp_ns": np.arange(rows, dtype=np.int64), "track_id": np.arange(rows, dtype=np.int64),
        "class_id": np.array([CLASS_ID["car"]] * 3 + [CLASS_ID["pedestrian"]]),
        "truth": np.stack([cv, cv + [0.0, 1.0], cv + [0.0, -1.0], cv]),
        "constant_velocity": np.stack([cv] * rows),
        "model": np.stack([cv + [0.0, 4.0], cv, cv, cv]),
    }
    np.savez(path, **paths)


def test_straight_cars_only_and_the_sideways_error(tmp_path):
    _paths_file(tmp_path / "p.npz")
    assert main([str(tmp_path / "p.npz"), "--out", str(tmp_path / "out")]) == 0
    report = json.loads((tmp_path / "out.json").read_text())["files"]["p"]
    assert report["model"]["rows"] == 3  # the pedestrian row is not a car
    # |4 - 0|, |0 - 1|, |0 + 1| -> mean 2; one of three ends > 3 m sideways
    assert report["model"]["cross_err_m"] == 2.0
    assert abs(report["model"]["far_share"] - 1 / 3) < 1e-12
    assert report["constant_velocity"]["cross_err_m"] == 2 / 3
    assert report["truth"]["cross_err_m"] == 0.0
    assert (tmp_path / "out.png").stat().st_size > 0 and "| p | model | 3 |" in (tmp_path / "out.md").read_text()
