"""Sensor faults end to end: the real node in a subprocess, one 12 s bag replayed over loopback DDS
with staggered faults (degraded clouds written into the bag, mutes by the replay tool).

| t (s)      | fault                              | expected                                              |
|------------|------------------------------------|-------------------------------------------------------|
| 0.5 - 1.5  | odometry muted                     | predictions go on (tracks frame); odometry WARN        |
| 2.0 - 3.0  | LiDAR degraded (NaN clouds in bag) | lidar INVALID -> rgb; back to lidar >= 3.0 + 1 s       |
| 5.0 - 6.0  | LiDAR muted                        | lidar STALE -> rgb; back to lidar >= 6.0 + 1 s         |
| 7.5 - 8.5  | camera muted, LiDAR fine           | stays lidar; input camera WARN (STALE)                 |
| 9.0 - 10.0 | tracks muted                       | no markers; input tracks ERROR (idle diagnostics)      |
| 10.5-11.5  | LiDAR and camera muted             | motion_only                                            |
"""


import numpy as np
import pytest
from rclpy.node import Node
from rosbags.rosbag2 import StoragePlugin, Writer

from bagbuilders import NS, START_NS, TOPICS, camera_info_msg, cloud_msg, image_msg, odom_msg, tracks_msg
from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.readers import stamp_to_ns
from crossmodal_ros.data.rosbags_messages import jazzy_typestore
from crossmodal_ros.ros.node_process import spin_in_background, start_predictor, stop_predictor
from crossmodal_ros.ros.probe import PredictorProbe
from crossmodal_ros.ros.replay import replay

pytestmark = pytest.mark.dds
LIDAR, CAMERA, TRACKS = TOPICS["lidar"][0], TOPICS["camera"][0], TOPICS["tracks"][0]
ODOM = TOPICS["odometry"][0]
MUTES = [f"{ODOM}@0.5-1.5", f"{LIDAR}@5.0-6.0", f"{CAMERA}@7.5-8.5", f"{TRACKS}@9.0-10.0", f"{LIDAR}@10.5-11.5", f"{CAMERA}@10.5-11.5"]
DEGRADED = (2.0, 3.0)


def write_fault_bag(path, duration_s=12.0):
    ts = jazzy_typestore()
    rng = np.random.default_rng(0)
    agents = [(1, "car", 10.0, 3.0, 6.0, 0.0), (2, "pedestrian", 15.0, -6.0, 0.0, 1.2)]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {k: writer.add_connection(topic, mt, typestore=ts) for k, (topic, mt) in TOPICS.items()}
        for i in range(int(duration_s * 10)):
            t, s = START_NS + i * NS // 10, i / 10
            pts = np.column_stack([rng.uniform(-30, 30, 800), rng.uniform(-30, 30, 800), np.full(800, -1.8)])
            if DEGRADED[0] <= s < DEGRADED[1]:
                if i % 2:
                    pts = pts[:300]  # too few points
                else:
                    pts[:600] = np.nan  # 75 % NaN
            objs = [(a, c, x + vx * s, y + vy * s, 0.0) for a, c, x, y, vx, vy in agents]
            msgs = {"odometry": odom_msg(ts, t, 5.0 * s, 0.0, 0.0, 5.0), "lidar": cloud_msg(ts, t, pts.astype(np.float32)),
                    "camera": image_msg(ts, t), "camera_info": camera_info_msg(ts, t), "tracks": tracks_msg(ts, t, objs)}
            for key in ("odometry", "lidar", "camera", "camera_info", "tracks"):
                writer.write(conns[key], t, ts.serialize_cdr(msgs[key], TOPICS[key][1]))
    return path


def statuses_by_stamp(probe):
    out = []
    for arr in probe.recording.decoded(DIAGNOSTICS_TOPIC):
        t = (stamp_to_ns(arr.header.stamp) - START_NS) / NS
        out.append((t, {s.name.split(": ", 1)[1]: s for s in arr.status}))
    return out


def test_staggered_faults_over_dds(tmp_path, ros_context, domain_id):
    bag = write_fault_bag(tmp_path / "bag")
    node = start_predictor(domain_id, ["cycle.diagnostics_period_s:=0.0", "model.checkpoint:=constant_velocity",
                                       "inputs.semantic:=false"])
    probe = PredictorProbe(context=ros_context)
    executor = spin_in_background(probe, ros_context)
    try:
        assert probe.wait_for_predictor(60.0), "node did not come up"
        # stamp time drives every decision, so twice real time changes nothing but the wait
        replay(bag, rate=2.0, mutes=MUTES, wait_s=15.0, node=Node("test_fault_replay", context=ros_context))
        probe.wait_for_count("/crossmodal_predictor/markers", 105, timeout_s=5.0)
    finally:
        _, out = stop_predictor(node)
        executor.shutdown()
    assert node.returncode == 0 and "Traceback" not in out, out
    st = statuses_by_stamp(probe)
    def branch_at(lo, hi):
        # cycles only: a status-only result (tracks overdue) repeats the last cycle's branch
        return {v["branch"] for t, v in ((t, {kv.key: kv.value for kv in s["branch"].values}) for t, s in st
                                          if lo <= t < hi and "branch" in s) if v.get("status_only") != "true"}

    def inputs_at(name, lo, hi):
        return [s[f"input {name}"] for t, s in st if lo <= t < hi and f"input {name}" in s]

    assert branch_at(0.5, 1.9) == {"lidar"}
    # odometry muted: predictions continue (in the tracks' frame), odometry WARN (STALE)
    assert any(s.level == 1 and "STALE" in s.message for s in inputs_at("odometry", 1.1, 1.5))
    # LiDAR degraded: INVALID -> rgb, then back after the hysteresis
    assert branch_at(2.1, 3.9) == {"rgb"}, branch_at(2.1, 3.9)
    assert any(s.values and "INVALID" in s.message for s in inputs_at("lidar", 2.1, 3.0))
    assert branch_at(4.2, 4.9) == {"lidar"}
    # LiDAR muted: STALE -> rgb (first cycle after the 0.3 s timeout), back after the hysteresis
    assert branch_at(5.4, 6.9) == {"rgb"}, branch_at(5.4, 6.9)
    assert branch_at(7.2, 7.5) == {"lidar"}
    # camera muted while LiDAR fine: stay lidar, camera WARN
    assert branch_at(7.5, 8.6) == {"lidar"}
    assert any(s.level == 1 and "STALE" in s.message for s in inputs_at("camera", 7.9, 8.5))
    # tracks muted: no markers stamped in the gap, tracks ERROR, markers again afterwards
    marker_stamps = [(stamp_to_ns(m.markers[0].header.stamp) - START_NS) / NS
                     for m in probe.recording.decoded("/crossmodal_predictor/markers") if m.markers]
    assert len([t for t in marker_stamps if 0.5 <= t < 1.5]) >= 9
    assert not [t for t in marker_stamps if 9.0 <= t < 10.0]
    assert [t for t in marker_stamps if 10.0 <= t < 10.5]
    assert any(s.level == 2 and "STALE" in s.message for s in inputs_at("tracks", 9.0, 10.1)), \
        [(t, s["input tracks"].message) for t, s in st if 8.9 <= t < 10.2]
    # LiDAR and camera muted: motion_only
    assert branch_at(10.9, 11.5) == {"motion_only"}, branch_at(10.9, 11.5)
    assert len(marker_stamps) >= 105  # 120 steps - 10 muted tracks, reliable QoS
    assert "[cloud_nonfinite]" in out and "[cloud_too_few_points]" in out
