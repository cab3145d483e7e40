"""The real node in a subprocess, a tiny bag replayed over loopback DDS with the LiDAR muted."""


import time

import pytest
from rclpy.node import Node

from bagbuilders import NS, START_NS, write_tiny_bag
from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.core.readers import stamp_to_ns
from crossmodal_ros.ros.node_process import spin_in_background, start_predictor, stop_predictor
from crossmodal_ros.ros.probe import PredictorProbe
from crossmodal_ros.ros.replay import replay

pytestmark = pytest.mark.dds
LIDAR_TIMEOUT_S, HYSTERESIS_S, PERIOD_S = 0.3, 1.0, 0.1
MUTE = (3.0, 5.0)


def start_node(domain_id, *params):
    return start_predictor(domain_id, ["cycle.diagnostics_period_s:=0.0", f"health.lidar_timeout_s:={LIDAR_TIMEOUT_S}",
                                       f"branch.hysteresis_s:={HYSTERESIS_S}", "model.checkpoint:=constant_velocity",
                                       *params])


def branch_statuses(probe):
    out = []
    for arr in probe.recording.decoded(DIAGNOSTICS_TOPIC):
        for s in arr.status:
            values = {kv.key: kv.value for kv in s.values}
            # cycles only: a status-only result (tracks overdue, backend "none") repeats the last branch
            if s.name.endswith(": branch") and values.get("status_only") != "true":
                out.append((stamp_to_ns(arr.header.stamp), values))
    return out


def late_branch(context, timeout_s: float = 10.0) -> list[str]:
    """What a subscriber to ~/active_branch created now receives (transient local: the current branch)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    got: list[str] = []
    node = Node("late_branch_subscriber", context=context)
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, "/crossmodal_predictor/active_branch", lambda m: got.append(m.data), qos)
    executor = spin_in_background(node, context)
    deadline = time.monotonic() + timeout_s
    while not got and time.monotonic() < deadline:
        time.sleep(0.05)
    executor.shutdown()
    node.destroy_node()
    return got


def test_failover_to_rgb_and_back_over_dds(tmp_path, ros_context, domain_id):
    bag = write_tiny_bag(tmp_path / "bag", duration_s=8.0)
    node = start_node(domain_id)
    probe = PredictorProbe(context=ros_context)
    executor = spin_in_background(probe, ros_context)
    try:
        assert probe.wait_for_predictor(60.0), "node did not come up"
        replay(bag, mutes=[f"{DEFAULT_TOPICS['lidar']}@{MUTE[0]}-{MUTE[1]}"], wait_s=15.0,
               node=Node("test_replay", context=ros_context))
        probe.wait_for_count("/crossmodal_predictor/markers", 80, timeout_s=5.0)
        late = late_branch(ros_context)  # a subscriber that joins after the last switch
    finally:
        _, out = stop_predictor(node)
        executor.shutdown()
    markers = probe.recording.decoded("/crossmodal_predictor/markers")
    assert len(markers) >= 75, out  # 80 tracks messages; reliable QoS
    assert markers[0].markers[0].action == 3  # DELETEALL first
    strips = [m for m in markers[10].markers[1:]]
    assert strips and all(m.type == 4 and m.header.frame_id == "odom" for m in strips)

    statuses = branch_statuses(probe)
    rel = [((t - START_NS) / NS, v["branch"]) for t, v in statuses]
    first_rgb = next(t for t, b in rel if b == "rgb")
    last_lidar_msg = MUTE[0] - PERIOD_S  # the last cloud before the mute
    # down at the first cycle after the timeout: the fault shows at last + timeout, cycles every 0.1 s
    assert last_lidar_msg + LIDAR_TIMEOUT_S < first_rgb <= last_lidar_msg + LIDAR_TIMEOUT_S + PERIOD_S + 1e-6
    back = next(t for t, b in rel if b == "lidar" and t > first_rgb)
    assert MUTE[1] + HYSTERESIS_S - 1e-6 <= back <= MUTE[1] + HYSTERESIS_S + PERIOD_S + 1e-6
    switches = [(round((t - START_NS) / NS, 2), v["branch"]) for t, v in statuses if v["switched"] == "true"]
    assert [b for _, b in switches][-2:] == ["rgb", "lidar"]
    rgb_reason = next(v["reason"] for t, v in statuses if v["branch"] == "rgb")
    assert "lidar STALE" in rgb_reason
    others = [(round((t - START_NS) / NS, 2), v["backend"], v.get("reason", "")) for t, v in statuses
              if v["backend"] != "constant_velocity"]
    assert not others, f"branch statuses with another backend (stamp s, backend, reason): {others}"
    assert late == ["lidar"], late  # the late subscriber got the current branch, once
    branches = [m.data for m in probe.recording.decoded("/crossmodal_predictor/active_branch")]
    assert branches[-2:] == ["rgb", "lidar"]


def test_node_rejects_bad_parameter_with_one_line(domain_id):
    node = start_node(domain_id, "health.lidar_timeout_s:=-2.0")
    out, _ = node.communicate(timeout=60)
    assert node.returncode == 2
    assert "parameter 'health.lidar_timeout_s' = -2.0: must be a positive number" in out
    assert "Traceback" not in out
