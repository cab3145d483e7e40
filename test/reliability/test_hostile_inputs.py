"""Hostile and malformed input against the engine (no DDS), table-driven.

Each case runs a healthy 10 Hz stream, injects one hostile message (or sequence) between two
steps, and checks: the specific problem code is recorded (the node logs it once, throttled,
and ``/diagnostics`` lists it under ``crossmodal_predictor: problems``), nothing raises, and
the next good step still predicts every agent.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from bagbuilders import (
    NS,
    START_NS,
    camera_info_msg,
    cloud_msg,
    header,
    image_msg,
    odom_msg,
    tracks_msg,
)

from crossmodal_ros.core.diagnostics import cycle_statuses
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.health import DEGRADED, INVALID, OK
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.data.rosbags_messages import default_message, jazzy_typestore

TS = jazzy_typestore()
DT = NS // 10
RNG = np.random.default_rng(0)
POINTS = np.column_stack([RNG.uniform(-30, 30, 800), RNG.uniform(-30, 30, 800), np.full(800, -1.8)]).astype(np.float32)
AGENTS = [(1, "car", 10.0, 3.0, 6.0, 0.0), (2, "pedestrian", 15.0, -6.0, 0.0, 1.2), (3, "car", 20.0, 8.0, 0.0, 0.0)]
INJECT_STEP = 12


def stamp(i: int) -> int:
    return START_NS + i * DT


def objects(i: int):
    ts_s = i / 10
    return [(aid, cls, x0 + vx * ts_s, y0 + vy * ts_s, 0.0) for aid, cls, x0, y0, vx, vy in AGENTS]


def step(engine: PredictionEngine, i: int, t: int | None = None, skip=()):
    """One healthy step (odometry, cloud, image, camera info, tracks) at step ``i``."""
    t = stamp(i) if t is None else t
    if "odom" not in skip:
        engine.on_odometry(odom_msg(TS, t, 5.0 * i / 10, 0.0, 0.0, 5.0))
    if "lidar" not in skip:
        engine.on_cloud(cloud_msg(TS, t, POINTS))
    if "image" not in skip:
        engine.on_image(image_msg(TS, t))
    engine.on_camera_info(camera_info_msg(TS, t))
    return engine.on_tracks(tracks_msg(TS, t, objects(i)))


class Ticks:
    """An injected engine clock: each reading is ``step_s`` later than the one before."""

    def __init__(self, step_s: float):
        self.step_s, self.now_s = step_s, 0.0

    def __call__(self) -> float:
        self.now_s += self.step_s
        return self.now_s


def healthy(trigger: str = "tracks") -> PredictionEngine:
    """An engine after INJECT_STEP healthy steps. Its clock stands still, so no cycle ever
    overruns its budget, however loaded the test machine is."""
    cfg = NodeConfig()
    if trigger != "tracks":
        from dataclasses import replace
        cfg = replace(cfg, cycle=replace(cfg.cycle, trigger=trigger))
    engine = PredictionEngine(cfg, clock=Ticks(0.0))
    for i in range(INJECT_STEP + 1):
        step(engine, i)
    return engine


def field(name, offset, datatype):
    return default_message(TS, "sensor_msgs/msg/PointField", name=name, offset=offset, datatype=datatype, count=1)


def set_attr(obj, **kw):
    for k, v in kw.items():
        setattr(obj, k, v)
    return obj


T_BAD = stamp(INJECT_STEP) + DT // 2


def bad_cloud(**kw):
    return set_attr(cloud_msg(TS, T_BAD, POINTS), **kw)


def cloud_pts(pts):
    return cloud_msg(TS, T_BAD, np.asarray(pts, np.float32).reshape(-1, 3))


def big_endian_cloud():
    data = np.zeros((len(POINTS), 4), ">f4")
    data[:, :3] = POINTS
    return set_attr(cloud_msg(TS, T_BAD, POINTS), is_bigendian=True, data=data.view(np.uint8).reshape(-1))


def organised_cloud():
    h, w = 8, len(POINTS) // 8
    rows = np.zeros((h, w * 16 + 16), np.uint8)  # 16 bytes of row padding
    pts = np.zeros((len(POINTS), 4), np.float32)
    pts[:, :3] = POINTS
    rows[:, : w * 16] = pts.view(np.uint8).reshape(h, w * 16)
    return set_attr(cloud_msg(TS, T_BAD, POINTS), height=h, width=w, row_step=w * 16 + 16, data=rows.reshape(-1),
                    is_dense=False)


def five_million_points():
    n = 5_000_000
    return set_attr(cloud_msg(TS, T_BAD, POINTS[:1]), width=n, row_step=16 * n, data=np.zeros(16 * n, np.uint8))


def bad_image(**kw):
    return set_attr(image_msg(TS, T_BAD), **kw)


def bad_info(k=None, **kw):
    msg = camera_info_msg(TS, T_BAD)
    if k is not None:
        msg.k = np.asarray(k, np.float64)
    return set_attr(msg, **kw)


def bad_tracks(objs=None, t=T_BAD, frame="odom"):
    return tracks_msg(TS, t, objs if objs is not None else objects(INJECT_STEP), frame_id=frame)


def tracks_with(mutate):
    msg = bad_tracks()
    mutate(msg.markers)
    return msg


def bad_odom(**pose):
    msg = odom_msg(TS, T_BAD, 5.0 * INJECT_STEP / 10, 0.0, 0.0, 5.0)
    for k, v in pose.items():
        obj, attr = {"x": (msg.pose.pose.position, "x"), "qw": (msg.pose.pose.orientation, "w"),
                     "qz": (msg.pose.pose.orientation, "z")}[k]
        setattr(obj, attr, v)
    return msg


# (id, handler, message factory, expected problem code, expected state of the input right after, note)
CASES = [
    # PointCloud2
    ("cloud missing x", "lidar", lambda: bad_cloud(fields=bad_cloud().fields[1:]), "cloud_missing_field", INVALID),
    ("cloud int x", "lidar", lambda: set_attr(bad_cloud(), fields=[field("x", 0, 5), field("y", 4, 7), field("z", 8, 7)]),
     "cloud_bad_datatype", INVALID),
    ("cloud unknown datatype", "lidar", lambda: set_attr(bad_cloud(), fields=[field("x", 0, 42), field("y", 4, 7), field("z", 8, 7)]),
     "cloud_bad_datatype", INVALID),
    ("cloud point_step too big", "lidar", lambda: bad_cloud(point_step=20), "cloud_bad_layout", INVALID),
    ("cloud point_step too small", "lidar", lambda: bad_cloud(point_step=8), "cloud_bad_layout", INVALID),
    ("cloud row_step short", "lidar", lambda: bad_cloud(row_step=4), "cloud_bad_layout", INVALID),
    ("cloud data short", "lidar", lambda: bad_cloud(data=bad_cloud().data[:-3]), "cloud_bad_layout", INVALID),
    ("cloud 80% NaN", "lidar", lambda: cloud_pts(np.vstack([POINTS[:200], np.full((800, 3), np.nan)])),
     "cloud_nonfinite", INVALID),
    ("cloud all Inf", "lidar", lambda: cloud_pts(np.full((800, 3), np.inf)), "cloud_nonfinite", INVALID),
    ("cloud zero points", "lidar", lambda: cloud_pts(np.zeros((0, 3))), "cloud_empty", INVALID),
    ("cloud few points", "lidar", lambda: cloud_pts(POINTS[:20]), "cloud_too_few_points", INVALID),
    ("cloud 5 million points", "lidar", five_million_points, "cloud_too_large", INVALID),
    ("cloud big-endian", "lidar", big_endian_cloud, None, OK),
    ("cloud organised, padded rows", "lidar", organised_cloud, None, OK),
    ("cloud zero stamp", "lidar", lambda: cloud_msg(TS, 0, POINTS), "lidar_stamp_zero", OK),
    ("cloud out of order", "lidar", lambda: cloud_msg(TS, stamp(INJECT_STEP) - 2 * DT, POINTS), "lidar_out_of_order", OK),
    # Image / CameraInfo
    ("image yuv422", "camera", lambda: bad_image(encoding="yuv422"), "image_bad_encoding", INVALID),
    ("image 16UC1", "camera", lambda: bad_image(encoding="16UC1"), "image_bad_encoding", INVALID),
    ("image step short", "camera", lambda: bad_image(step=10), "image_bad_step", INVALID),
    ("image data short", "camera", lambda: bad_image(data=bad_image().data[:100]), "image_bad_step", INVALID),
    ("image zero size", "camera", lambda: bad_image(width=0, height=0), "image_empty", INVALID),
    ("image huge", "camera", lambda: bad_image(width=100_000, height=10, step=300_000), "image_too_large", INVALID),
    ("image wrong size for camera", "camera", lambda: image_msg(TS, T_BAD, width=32, height=20), "image_size_mismatch", INVALID),
    ("camera info zero K", "camera_info", lambda: bad_info(k=np.zeros(9)), "camera_info_bad_intrinsics", INVALID),
    ("camera info NaN K", "camera_info", lambda: bad_info(k=[np.nan] * 9), "camera_info_bad_intrinsics", INVALID),
    ("camera info zero size", "camera_info", lambda: bad_info(width=0, height=0), "camera_info_bad_size", INVALID),
    # Tracks
    ("tracks NaN pose", "tracks", lambda: tracks_with(lambda ms: set_attr(ms[0].pose.position, x=np.nan)),
     "tracks_nonfinite_pose", OK),
    ("tracks Inf pose", "tracks", lambda: tracks_with(lambda ms: set_attr(ms[1].pose.position, y=np.inf)),
     "tracks_nonfinite_pose", OK),
    ("tracks duplicate ids", "tracks", lambda: tracks_with(lambda ms: set_attr(ms[1], id=ms[0].id)), "tracks_duplicate_id", OK),
    ("tracks id reused for another class", "tracks", lambda: tracks_with(lambda ms: set_attr(ms[0], ns="pedestrian")),
     "tracks_class_changed", OK),
    ("tracks unknown class", "tracks", lambda: tracks_with(lambda ms: set_attr(ms[2], ns="spaceship")),
     "tracks_unknown_class", OK),
    ("tracks non-normalised quaternion", "tracks",
     lambda: tracks_with(lambda ms: set_attr(ms[0].pose.orientation, w=3.0)), "tracks_quaternion_not_normalised", OK),
    ("tracks zero stamp", "tracks", lambda: bad_tracks(t=0), "tracks_stamp_zero", OK),
    ("tracks far future", "tracks", lambda: bad_tracks(t=T_BAD + 10**6 * NS), "tracks_stamp_far_future", OK),
    ("tracks far past", "tracks", lambda: bad_tracks(t=T_BAD - 10**6 * NS), "tracks_stamp_far_past", OK),
    ("tracks unknown frame", "tracks", lambda: bad_tracks(frame="map"), "tracks_unknown_frame", OK),
    ("tracks out of order", "tracks", lambda: bad_tracks(t=stamp(INJECT_STEP) - 2 * DT), "tracks_out_of_order", OK),
    # Odometry
    ("odometry teleport", "odometry", lambda: bad_odom(x=500.0), "odometry_teleport", OK),
    ("odometry NaN", "odometry", lambda: bad_odom(x=np.nan), "odometry_not_finite", INVALID),
    ("odometry zero quaternion", "odometry", lambda: bad_odom(qw=0.0, qz=0.0), "odometry_not_finite", INVALID),
    ("odometry non-normalised quaternion", "odometry", lambda: bad_odom(qw=2.0), "odometry_quaternion_not_normalised", OK),
    ("odometry far future", "odometry", lambda: set_attr(bad_odom(), header=header(TS, T_BAD + 10**6 * NS, "odom")),
     "odometry_stamp_far_future", OK),
]
def handler_of(engine, kind):
    """The engine callback of input ``kind`` (core.input_kinds)."""
    return {"lidar": engine.on_cloud, "camera": engine.on_image, "camera_info": engine.on_camera_info,
            "tracks": engine.on_tracks, "odometry": engine.on_odometry}[kind]


@pytest.mark.parametrize("name, kind, make, code, state_after", CASES, ids=[c[0] for c in CASES])
def test_hostile_message_is_reported_and_the_node_keeps_predicting(name, kind, make, code, state_after):
    engine = healthy()
    before = {c: p.count for c, p in engine.problems.items()}
    msg = make()
    t0 = time.perf_counter()
    handler_of(engine, kind)(msg)  # must not raise
    assert time.perf_counter() - t0 < 2.0
    inp = engine.health.inputs[kind]
    assert inp.state == state_after, (inp.state, inp.reason)
    result = step(engine, INJECT_STEP + 1)  # the next good step
    new = {c for c, p in engine.problems.items() if p.count > before.get(c, 0)}
    if code is None:
        assert not new, new
    else:
        assert code in new, (code, {c: engine.problems[c].text for c in new})
        assert not {"cycle_error", "predictor_error", "clock_jump_back", "clock_jump_forward"} & new, new
        statuses = cycle_statuses(result, engine.problems, engine.cycles, engine.overruns, "cv")
        problems = next(s for s in statuses if s.name.endswith(": problems"))
        assert code in problems.values and problems.level == 1
    assert result is not None and result.predictions is not None
    assert result.num_agents == 3
    assert np.all(np.isfinite(result.predictions.trajectories))
    assert result.decision.branch == "lidar"  # one bad message never fails the node over


def test_ten_thousand_tracked_objects_are_capped_and_predicted():
    engine = healthy()
    many = [(1000 + k, "car", float(k % 100), float(k // 100), 0.0) for k in range(10_000)]
    t0 = time.perf_counter()
    result = engine.on_tracks(tracks_msg(TS, stamp(INJECT_STEP + 1), many))
    elapsed = time.perf_counter() - t0
    # the first 2000 are read, the rest dropped before decoding (exact count, no wall-clock bound)
    assert engine.problems["tracks_too_many"].text == "tracks: 8000 object(s) beyond the per-message limit dropped"
    assert result is not None and result.predictions is not None
    assert 0 < result.num_agents <= engine.inputs.max_agents
    assert elapsed < 60.0, elapsed  # a hang guard only: ~0.5 s on an idle core, the CPU here is shared
    assert step(engine, INJECT_STEP + 2).predictions is not None


def test_reused_id_does_not_inherit_the_old_objects_history():
    engine = healthy()
    msg = bad_tracks(t=stamp(INJECT_STEP + 1), objs=[(1, "pedestrian", 0.0, 0.0, 0.0)] + objects(INJECT_STEP + 1)[1:])
    result = engine.on_tracks(msg)
    assert "tracks_class_changed" in engine.problems
    window = engine.pipeline.window(result.stamp_ns)
    row = list(window.agents.track_ids).index(1)
    assert window.agents.past_valid[row].sum() == 1  # only its own observation
    other = list(window.agents.track_ids).index(2)
    assert window.agents.past_valid[other][1:].all()  # the others keep theirs (step 0 predates the stream)


def test_teleport_resets_the_windows():
    engine = healthy()
    resets = engine.pipeline.counters.resets
    engine.on_odometry(bad_odom(x=500.0))
    assert engine.pipeline.counters.resets == resets + 1
    assert "teleport" in engine.problems["odometry_teleport"].text


def test_bag_loop_resets_cleanly_without_stamp_complaints():
    engine = healthy()
    for i in range(INJECT_STEP + 1, 60):
        step(engine, i)
    results = [step(engine, i) for i in range(30)]  # the bag starts again: stamps jump back 6 s
    assert engine.problems["clock_jump_back"].count == 1
    assert not any(c.endswith(("_far_past", "_far_future", "_out_of_order", "_stamp_zero")) for c in engine.problems)
    assert all(r is not None and r.predictions is not None for r in results)
    assert results[-1].decision.branch == "lidar"
    assert all(s.state == OK for n, s in results[-1].health.items() if n != "semantic")  # no semantic topic here


def test_a_bag_loop_keeps_the_branch_until_the_new_pass_says_otherwise():
    """At a loop the buffers, health and branch clocks restart but the branch carries over: every
    cycle of the new pass is ``lidar``, and a status-only result while the new pass's tracks are
    still on their way (a lagging node) does not announce ``motion_only``."""
    engine = healthy()
    for i in range(INJECT_STEP + 1, 60):
        step(engine, i)
    overdue = []
    for i in range(8):  # the new pass: sensors and odometry first, its tracks late
        t = stamp(i)
        engine.on_odometry(odom_msg(TS, t, 5.0 * i / 10, 0.0, 0.0, 5.0))
        engine.on_cloud(cloud_msg(TS, t, POINTS))
        engine.on_image(image_msg(TS, t))
        overdue.append(engine.idle_check())  # the node's periodic check
    assert engine.problems["clock_jump_back"].count == 1
    overdue = [r for r in overdue if r is not None]
    assert overdue and all(r.decision.branch == "lidar" for r in overdue), overdue
    results = [step(engine, i) for i in range(8, 30)]
    assert [r.decision.branch for r in results] == ["lidar"] * 22


def test_pause_of_every_input_is_a_forward_jump_not_a_rejection():
    engine = healthy()
    results = [step(engine, i) for i in range(200, 220)]  # 18.7 s later
    assert engine.problems["clock_jump_forward"].count == 1
    assert not any(c.endswith(("_far_past", "_far_future")) for c in engine.problems)
    assert all(r is not None and r.predictions is not None for r in results[1:])


def test_timer_clock_going_back_resets():
    engine = healthy("timer")
    for i in range(INJECT_STEP + 1, 40):
        step(engine, i)
        engine.cycle(stamp(i))
    result = engine.cycle(stamp(2))  # /clock of a looping bag
    assert engine.problems["clock_jump_back"].count == 1
    assert result.predictions is None  # buffers were cleared
    for i in range(2, 20):
        step(engine, i)
        result = engine.cycle(stamp(i))
    assert result.predictions is not None and result.num_agents == 3


def test_tracks_mode_reports_overdue_tracks_without_cycles():
    engine = healthy()
    assert engine.idle_check() is None
    for i in range(INJECT_STEP + 1, INJECT_STEP + 10):
        engine.on_odometry(odom_msg(TS, stamp(i), 5.0 * i / 10, 0.0, 0.0, 5.0))
        engine.on_cloud(cloud_msg(TS, stamp(i), POINTS))
    result = engine.idle_check()
    assert result is not None and result.predictions is None
    assert result.health["tracks"].state == "STALE"
    statuses = cycle_statuses(result, engine.problems, engine.cycles, engine.overruns, "cv")
    assert next(s for s in statuses if s.name.endswith("input tracks")).level == 2  # ERROR


def test_sensors_before_the_first_tracks_are_not_overdue_tracks_at_once():
    engine = PredictionEngine(NodeConfig(), clock=Ticks(0.0))
    for i in range(5):  # 0.4 s of sensors, no tracks yet: within tracks_timeout_s (0.5 s)
        engine.on_odometry(odom_msg(TS, stamp(i), 0.0, 0.0, 0.0))
        engine.on_cloud(cloud_msg(TS, stamp(i), POINTS))
        assert engine.idle_check() is None, i
    for i in range(5, 7):  # 0.6 s: the tracker is late now
        engine.on_cloud(cloud_msg(TS, stamp(i), POINTS))
    result = engine.idle_check()
    assert result is not None and result.health["tracks"].reason == "no message yet"


def test_cloud_frame_other_than_the_extrinsics_frame_is_reported_once_per_frame():
    engine = healthy()
    for i in range(INJECT_STEP + 1, INJECT_STEP + 4):
        engine.on_cloud(cloud_msg(TS, stamp(i), POINTS, frame_id="velodyne"))
    p = engine.problems["lidar_frame_mismatch"]
    assert p.count == 1
    assert p.text == ("lidar: frame_id 'velodyne' is not 'lidar', the frame the configured extrinsics describe: "
                      "used with those extrinsics (reported once per frame)")
    engine.on_cloud(cloud_msg(TS, stamp(INJECT_STEP + 4), POINTS, frame_id="os1"))
    assert engine.problems["lidar_frame_mismatch"].count == 2
    assert engine.health.inputs["lidar"].state == OK  # used, not rejected


def test_camera_info_bad_keeps_last_good_intrinsics():
    engine = healthy()
    good = engine.pipeline.camera_info
    engine.on_camera_info(bad_info(k=np.zeros(9)))
    assert engine.pipeline.camera_info is good


def test_bag_loop_with_messages_reordered_across_topics():
    """DDS does not order topics: at a loop the old epoch's last tracks can arrive after the new
    epoch's first cloud. Neither is reported as a bad stamp and the new cloud is not lost."""
    engine = healthy()
    for i in range(INJECT_STEP + 1, 60):
        step(engine, i)
    engine.on_cloud(cloud_msg(TS, stamp(0), POINTS))  # new epoch (held)
    engine.on_tracks(tracks_msg(TS, stamp(59), objects(59)))  # old epoch, late
    engine.on_odometry(odom_msg(TS, stamp(0), 0.0, 0.0, 0.0, 5.0))  # confirms the jump
    engine.on_tracks(tracks_msg(TS, stamp(59), objects(59)))  # a straggler after the jump
    assert engine.problems["clock_jump_back"].count == 1
    assert engine.health.inputs["lidar"].last_stamp_ns == stamp(0)
    assert engine.gate.stragglers == 1
    assert not any(c.endswith(("_far_past", "_far_future")) for c in engine.problems), engine.problems
    results = [step(engine, i) for i in range(1, 5)]
    assert all(r.predictions is not None and r.decision.branch == "lidar" for r in results)


def test_odometry_muted_keeps_predicting_in_the_tracks_frame():
    engine = healthy()
    for i in range(INJECT_STEP + 1, INJECT_STEP + 12):
        result = step(engine, i, skip=("odom",))
    assert result.predictions is not None and result.num_agents == 3
    assert result.health["odometry"].state == "STALE"
    assert result.decision.branch == "lidar"
    assert result.predictions.frame_id == "odom"  # the tracks' frame
    assert engine.pipeline.counters.windows_without_odometry > 0
    for i in range(INJECT_STEP + 12, INJECT_STEP + 20):
        result = step(engine, i)
    # back and usable; the 1 s gap is still in the 5 s receive window, so it is reported DEGRADED
    odometry = result.health["odometry"]
    assert odometry.state == DEGRADED and "still usable" in odometry.reason, (odometry.state, odometry.reason)
    assert "odometry_teleport" not in engine.problems


def test_zero_stamped_camera_info_is_fine():
    engine = healthy()
    for i in range(INJECT_STEP + 1, INJECT_STEP + 4):
        engine.on_camera_info(camera_info_msg(TS, 0))
        result = step(engine, i)
    assert result.health["camera_info"].state == OK and not engine.problems


def test_overrun_is_reported_with_its_stages():
    # the engine reads its clock six times a cycle (start, window start/end, prepared, predict
    # start, end): 40 ms a reading makes every cycle take exactly 200 ms, the window stage 40 ms
    engine = PredictionEngine(NodeConfig(), clock=Ticks(0.04), cpu_clock=Ticks(0.01))
    for i in range(3):
        result = step(engine, i)
    assert result.predictions is not None and engine.overruns == 3
    assert result.latency_ms == pytest.approx(200.0)
    text = engine.problems["cycle_overrun"].text
    assert engine.problems["cycle_overrun"].count == 3
    assert "cycle 3 on branch lidar took 200.0 ms (> 100 ms); stages in ms: window 40.0" in text, text
    assert "queued" not in text  # run at once, not by a worker
    assert "predict_cpu 10.0" in text  # the predictor's CPU time: 10 ms of the 200 ms were computing


def test_no_overrun_within_the_budget():
    engine = PredictionEngine(NodeConfig(), clock=Ticks(0.015))  # 75 ms a cycle
    for i in range(3):
        step(engine, i)
    assert engine.overruns == 0 and "cycle_overrun" not in engine.problems


# ---------------------------------------------------------------- a lossy LiDAR (issue 15)
#: Sweeps kept out of every 12 (10 Hz): three (75 % lost), with gaps of 0.3, 0.7 and 0.2 s. Irregular, as
#: transport loss is (a regular one-in-three loss would look like a healthy 3.3 Hz LiDAR).
BURSTY_LOSS = (True, False, False, True, False, False, False, False, False, False, True, False)


def lossy_steps(engine: PredictionEngine, first: int, last: int, keep) -> list:
    """Healthy steps ``first..last-1``; the cloud only where ``keep(i)``. Returns the cycles."""
    return [step(engine, i, skip=() if keep(i) else ("lidar",)) for i in range(first, last)]


def test_a_lidar_losing_most_sweeps_in_bursts_keeps_its_branch():
    """A LiDAR that delivers one sweep in four, with gaps up to 0.7 s (a loaded machine with a
    default-configured publisher), is DEGRADED, not dead: once its loss shows in the receive
    statistics (``health.stats_window_s``, 5 s) every cycle stays ``lidar`` and every window still
    has a sweep for the top-down map. (The first long gap of a LiDAR that was healthy until then
    cannot be told from a dropout, so that one may still fail over.)"""
    engine = healthy()
    keep = lambda i: BURSTY_LOSS[i % len(BURSTY_LOSS)]  # noqa: E731
    lossy_steps(engine, INJECT_STEP + 1, INJECT_STEP + 51, keep)
    results = lossy_steps(engine, INJECT_STEP + 51, INJECT_STEP + 151, keep)
    assert [r.decision.branch for r in results] == ["lidar"] * 100
    assert all(r.health["lidar"].state == DEGRADED for r in results)
    assert all(any(c is not None for c in engine.pipeline.window(r.stamp_ns).clouds) for r in results[-12:])


def test_a_healthy_lidar_that_stops_fails_over_after_its_timeout():
    engine = healthy()
    results = lossy_steps(engine, INJECT_STEP + 1, INJECT_STEP + 60, lambda i: i < INJECT_STEP + 30)
    first_down = next(r for r in results if r.decision.branch != "lidar")
    assert (first_down.stamp_ns - stamp(INJECT_STEP + 29)) / NS == pytest.approx(0.5)  # > 0.45 s


def test_a_lossy_lidar_that_stops_fails_over_when_the_window_has_no_sweep():
    """While DEGRADED the timeout is ``health.lidar_degraded_timeout_s`` (1.6 s, the window's span)."""
    engine = healthy()
    keep = lambda i: BURSTY_LOSS[i % len(BURSTY_LOSS)] and i < INJECT_STEP + 70  # noqa: E731
    results = lossy_steps(engine, INJECT_STEP + 1, INJECT_STEP + 100, keep)
    last_cloud = max(i for i in range(INJECT_STEP + 1, INJECT_STEP + 70) if keep(i))
    first_down = next(r for r in results if r.stamp_ns > stamp(INJECT_STEP + 60) and r.decision.branch != "lidar")
    assert (first_down.stamp_ns - stamp(last_cloud)) / NS == pytest.approx(1.7)
    assert "while losing" in first_down.health["lidar"].reason
