"""core/diagnostics: status names from the node's name, recent problems only, per-input reception."""

import pytest

from crossmodal_ros.core.branch import BranchDecision
from crossmodal_ros.core.diagnostics import LEVEL_OK, LEVEL_WARN, cycle_statuses
from crossmodal_ros.core.engine import CycleResult, Problem
from crossmodal_ros.core.health import HealthMonitor
from crossmodal_ros.core.stamps import NS_PER_S as NS


def result_at(now_s: float) -> CycleResult:
    h = HealthMonitor({"lidar": 0.45})
    for k in range(int(now_s * 10) + 1):
        if k % 3 != 2:
            h.message_ok("lidar", k * NS // 10)
    health = h.evaluate(int(now_s * NS))
    return CycleResult(int(now_s * NS), None, BranchDecision("lidar", "lidar healthy", False), health, "cv", 1.0)


def by_name(statuses):
    return {s.name: s for s in statuses}


def test_names_start_with_the_nodes_own_name():
    names = set(by_name(cycle_statuses(result_at(3.0), {}, 1, 0, "cv", prefix="front_predictor")))
    assert names == {"front_predictor: branch", "front_predictor: input lidar", "front_predictor: problems"}


def test_input_status_has_age_rate_gap_and_estimated_loss():
    s = by_name(cycle_statuses(result_at(3.0), {}, 1, 0, "cv"))["crossmodal_predictor: input lidar"]
    assert s.level == LEVEL_WARN and s.values["state"] == "DEGRADED"
    assert (s.values["age_s"], s.values["largest_gap_s"], s.values["period_s"]) == ("0.000", "0.200", "0.100")
    assert (s.values["estimated_loss_pct"], s.values["rate_hz"]) == ("32.3", "6.67")


def test_problems_status_reports_the_last_10_s_only():
    old = Problem("cloud_empty", "lidar: cloud has no points", count=3, seen_ns=1 * NS)
    new = Problem("image_bad_step", "camera: bad step", count=1, seen_ns=12 * NS)
    st = by_name(cycle_statuses(result_at(12.5), {"cloud_empty": old, "image_bad_step": new}, 1, 0, "cv"))
    p = st["crossmodal_predictor: problems"]
    assert p.level == LEVEL_WARN and set(p.values) == {"image_bad_step"}
    assert p.message == "1 kind(s) of bad input or failure in the last 10 s (4 occurrence(s) since start)"
    st = by_name(cycle_statuses(result_at(30.0), {"cloud_empty": old, "image_bad_step": new}, 1, 0, "cv"))
    p = st["crossmodal_predictor: problems"]
    assert p.level == LEVEL_OK and p.message == "none in the last 10 s (4 since start)" and not p.values


def test_a_status_only_result_says_so():
    r = result_at(3.0)
    r.note = "no tracks: status only"
    assert by_name(cycle_statuses(r, {}, 1, 0, "cv"))["crossmodal_predictor: branch"].values["status_only"] == "true"
    assert by_name(cycle_statuses(result_at(3.0), {}, 1, 0, "cv"))["crossmodal_predictor: branch"].values[
        "status_only"] == "false"


@pytest.mark.parametrize("field", ["handed_off", "moved_toward_filter", "motion_only"])
def test_branch_status_counts_the_marked_agents(field):
    # handed_off: top mode from the kinematic handoff; moved_toward_filter: moved part of the way to
    # it; motion_only: on rgb, out of the camera's reach
    import numpy as np

    from crossmodal_ros.core.types import Predictions

    r = result_at(3.0)
    key = f"{field}_agents"
    assert by_name(cycle_statuses(r, {}, 1, 0, "m"))["crossmodal_predictor: branch"].values[key] == "0"
    r.predictions = Predictions(stamp_ns=0, frame_id="odom", track_ids=np.arange(3), class_ids=np.zeros(3, np.int64),
                                trajectories=np.zeros((3, 1, 10, 2), np.float32), scores=np.ones((3, 1), np.float32),
                                branch="lidar", backend="m", **{field: np.array([True, False, True])})
    assert by_name(cycle_statuses(r, {}, 1, 0, "m"))["crossmodal_predictor: branch"].values[key] == "2"
