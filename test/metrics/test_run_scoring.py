"""metrics.run_scoring: rows grouped by the first run's branch, and the rgb branch's own rows."""

import numpy as np
import pytest

from crossmodal_ros.core.run_summary import CycleRecord
from crossmodal_ros.metrics.run_scoring import own_view, score_runs

STEPS = 10


def truth(track_id, stamp_ns):
    """Every agent stands still at (track_id, 0)."""
    return np.tile([float(track_id), 0.0], (STEPS, 1))


def cycle(branch, stamp_ns, offsets_m, motion_only=None):
    """A cycle of agents 0..A-1, each predicted at its true position shifted by ``offsets_m`` in y."""
    ids = np.arange(len(offsets_m))
    traj = np.stack([np.tile([float(i), off], (STEPS, 1)) for i, off in zip(ids, offsets_m)])[:, None]
    return CycleRecord(stamp_ns, branch, "model", 1.0, ids, traj, np.zeros(len(ids), np.int64),
                       motion_only=None if motion_only is None else np.asarray(motion_only))


def test_an_rgb_cycle_scores_the_agents_its_camera_served_as_rgb_own():
    cycles = [cycle("lidar", 0, [1.0, 1.0]), cycle("rgb", 1, [2.0, 4.0], motion_only=[True, False])]
    results, records = score_runs({"model": cycles}, truth)
    assert own_view("rgb") == "rgb_own"
    assert records.tables["rgb"].num_rows == 2 and records.tables["rgb_own"].num_rows == 1
    assert "lidar_own" not in records.tables  # a cycle without the mask has no own view
    assert results["model"]["N=1"]["rgb"]["minFDE"]["4s"] == pytest.approx(3.0)
    assert results["model"]["N=1"]["rgb_own"]["minFDE"]["4s"] == pytest.approx(4.0)  # agent 1 only


def test_one_view_for_every_row_has_no_own_view():
    cycles = [cycle("rgb", 1, [2.0, 4.0], motion_only=[True, False])]
    _, records = score_runs({"model": cycles}, truth, view="bev")
    assert set(records.tables) == {"bev"}
