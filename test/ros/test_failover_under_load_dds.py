"""Failover of the real node over DDS with 1.2 MB clouds, default DDS on the publisher side.

``ros/failover_bench.run_once``: the node (its own shipped Fast DDS profile), ``crossmodal-replay``
in its own process with *default* DDS settings (as a real LiDAR driver), and, for the load
cases, two CPU-burning helper processes that stop by themselves. Constant velocity serves every
branch so the test measures health and transport, not the model. Slow (each run replays a
12-14 s recording and starts a node), run with ``-m slow``; the numbers of the same runs with the
learned model are in docs/reliability.md.
"""

import itertools

import pytest

from bagbuilders import write_tiny_bag
from crossmodal_ros.core.node_config import HealthConfig
from crossmodal_ros.ros.failover_bench import LIDAR, run_once

pytestmark = [pytest.mark.dds, pytest.mark.slow]
CLOUD_POINTS = 75_000  # x 16 bytes = 1.2 MB clouds
PARAMS = ["model.checkpoint:=constant_velocity"]
MUTE = (6.0, 10.0)
DEGRADED_TIMEOUT_S = HealthConfig().lidar_degraded_timeout_s


@pytest.fixture(scope="module")
def big_cloud_bag(tmp_path_factory):
    return write_tiny_bag(tmp_path_factory.mktemp("big_clouds") / "bag", duration_s=14.0, num_points=CLOUD_POINTS)


def changes(result):
    return [(s, b) for s, b in zip(result["switch_stamps_s"], result["branch_sequence"][1:])]


def test_lidar_muted_4_s_under_load_fails_over_once_and_back_once(big_cloud_bag, domain_id, tmp_path):
    r = run_once(big_cloud_bag, domain_id, node_profile="shipped", burners=2,
                 mutes=[f"{LIDAR}@{MUTE[0]}-{MUTE[1]}"], params=PARAMS, work=tmp_path)
    seen = {k: r[k] for k in ("branch_sequence", "switch_stamps_s", "failover", "node_lidar_status")}
    assert r["first_cycle_branch"] == "lidar", seen
    assert r["branch_sequence"] == ["lidar", "rgb", "lidar"], seen  # zero changes outside the mute
    (f,) = r["failover"]
    # a LiDAR that delivered its sweeps fails over within 0.6 s; one that was already losing most
    # of them (DEGRADED: the default-DDS publisher under load) when the window has no sweep left
    limit = 0.6 if f["lidar_state_at_mute"] == "OK" else DEGRADED_TIMEOUT_S + 0.2
    assert f["failover_delay_s"] is not None and f["failover_delay_s"] <= limit + 1e-6, seen
    assert f["back_after_end_s"] is not None and 1.0 - 1e-6 <= f["back_after_end_s"] <= 3.0, seen


def test_unloaded_run_without_mute_never_changes_branch(big_cloud_bag, domain_id, tmp_path):
    r = run_once(big_cloud_bag, domain_id, node_profile="shipped", burners=0, params=PARAMS, work=tmp_path)
    assert r["branch_sequence"] == ["lidar"], {k: r[k] for k in ("branch_sequence", "switch_stamps_s",
                                                                  "node_lidar_status")}


def test_half_the_clouds_dropped_is_no_change_down_while_the_window_has_a_sweep(big_cloud_bag, domain_id, tmp_path):
    r = run_once(big_cloud_bag, domain_id, node_profile="shipped", burners=0, drops=[f"{LIDAR}:0.5"], seed=3,
                 params=PARAMS, work=tmp_path)
    sent = r["replay_sent_lidar_s"]
    # a change down is allowed only where the replay itself left a gap over the timeout that
    # applied: 0.45 s until the loss shows in the 5 s receive statistics, the 1.6 s degraded one after
    long_gaps = [(a, b) for a, b in itertools.pairwise(sent)
                 if b - a > (0.45 if a < sent[0] + 5.0 else DEGRADED_TIMEOUT_S) + 1e-6]
    downs = [s for s, b in changes(r) if b != "lidar"]
    for s in downs:
        assert any(a < s <= b + 0.6 for a, b in long_gaps), (s, long_gaps, r["branch_sequence"])
    assert r["node_lidar_status"]["state"] in ("OK", "DEGRADED"), r["node_lidar_status"]


def test_node_restarted_mid_replay_publishes_markers_again_within_2_s(big_cloud_bag, domain_id, tmp_path):
    r = run_once(big_cloud_bag, domain_id, node_profile="shipped", burners=0, params=PARAMS, work=tmp_path,
                 restart_at_s=4.0)
    assert r["markers_after_restart_s"] is not None and r["markers_after_restart_s"] <= 2.0, \
        {k: r[k] for k in ("markers_after_restart_s", "restart_wall_s", "markers_received")}
