import numpy as np
import pytest

from crossmodal_ros.core.health import INVALID, OK, STALE, HealthMonitor, check_cloud, check_image
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.types import CameraImage, CameraIntrinsics, PointCloud


def cloud(points):
    pts = np.asarray(points, np.float32).reshape(-1, 3)
    return PointCloud(0, "lidar", pts, np.zeros(0, np.float32), np.zeros(0, np.uint16))


@pytest.mark.parametrize("points, reason_part", [
    (np.zeros((0, 3)), "no points"),
    (np.ones((5, 3)), "only 5 finite points"),
    (np.vstack([np.ones((40, 3)), np.full((60, 3), np.nan)]), "60% of points are NaN/Inf"),
    (np.vstack([np.ones((90, 3)), np.full((10, 3), np.inf)]), None),
])
def test_cloud_checks(points, reason_part):
    reason = check_cloud(cloud(points), min_points=10, max_nonfinite_fraction=0.5)
    if reason_part is None:
        assert reason is None
    else:
        assert reason_part in reason


def test_image_size_must_match_camera_info():
    img = CameraImage(0, "cam", np.zeros((20, 64, 3), np.uint8))
    assert check_image(img, CameraIntrinsics(64, 20, np.eye(3))) is None
    assert "64x20 but CameraInfo says 32x20" in check_image(img, CameraIntrinsics(32, 20, np.eye(3)))


def test_stale_after_timeout_and_ok_again():
    h = HealthMonitor({"lidar": 0.3})
    assert h.evaluate(0)["lidar"].state == STALE
    h.message_ok("lidar", 1 * NS)
    assert h.evaluate(int(1.2 * NS))["lidar"].state == OK
    s = h.evaluate(int(1.35 * NS))["lidar"]
    assert s.state == STALE and "no message for 0.35 s (timeout 0.30 s)" in s.reason
    h.message_ok("lidar", int(1.4 * NS))
    assert h.evaluate(int(1.4 * NS))["lidar"].state == OK


def test_invalid_until_a_good_message():
    h = HealthMonitor({"lidar": 0.3})
    h.message_invalid("lidar", 1 * NS, "cloud has no points")
    s = h.evaluate(1 * NS)["lidar"]
    assert (s.state, s.reason) == (INVALID, "cloud has no points")
    h.message_ok("lidar", int(1.1 * NS))
    assert h.evaluate(int(1.1 * NS))["lidar"].state == OK


def test_stamps_going_backwards_are_invalid():
    h = HealthMonitor({"lidar": 1.0})
    h.message_ok("lidar", 2 * NS)
    h.message_ok("lidar", int(1.9 * NS))
    s = h.evaluate(2 * NS)["lidar"]
    assert s.state == INVALID and "backwards by 100.0 ms" in s.reason


def test_receive_stats_of_a_stream_that_lost_every_third_message():
    from crossmodal_ros.core.health import receive_stats

    stamps = [k * NS // 10 for k in range(31) if k % 3 != 2]  # 10 Hz for 3 s, every third lost
    s = receive_stats(stamps, now_ns=3 * NS, window_s=5.0)
    assert s.received == 21
    assert s.period_s == pytest.approx(0.1)
    assert s.largest_gap_s == pytest.approx(0.2)
    assert s.loss == pytest.approx(1 - 21 / 31)
    assert s.rate_hz == pytest.approx(20 / 3.0)


def test_stamp_jitter_is_not_loss_but_a_missing_message_is():
    from crossmodal_ros.core.health import receive_stats

    jitter = [0, 12, -9, 5, -14, 8, 0, -6, 13, -11, 4] * 3  # ms around a 10 Hz grid
    stamps = [k * NS // 10 + j * NS // 1000 for k, j in enumerate(jitter[:31])]
    assert receive_stats(stamps, now_ns=stamps[-1], window_s=5.0).loss == 0.0
    del stamps[15]  # one sweep lost: 1 of 31
    assert receive_stats(stamps, now_ns=stamps[-1], window_s=5.0).loss == pytest.approx(1 / 31)


@pytest.mark.parametrize("values", [[0.3], [0.1, 0.4], [0.1, 0.2, 0.7], [0.1, 0.1, 0.2, 0.25, 0.9, 1.3]])
def test_sorted_percentile_and_median_are_numpys(values):
    from crossmodal_ros.core.health import sorted_median, sorted_percentile

    v = np.asarray(values)
    assert sorted_percentile(v, 10.0) == pytest.approx(float(np.percentile(v, 10)), rel=1e-15)
    assert sorted_median(v) == float(np.median(v))


def test_receive_stats_reads_a_deque_and_skips_stamps_after_now():
    from collections import deque

    from crossmodal_ros.core.health import receive_stats

    stamps = deque([-6 * NS, 0, NS // 10, 2 * NS // 10, 3 * NS // 10, 5 * NS], maxlen=8)  # one old, one future
    s = receive_stats(stamps, now_ns=4 * NS // 10, window_s=5.0)
    assert (s.received, s.period_s, s.loss) == (4, pytest.approx(0.1), 0.0)
    assert s.largest_gap_s == pytest.approx(0.1)


def test_lossy_but_recent_input_is_degraded_and_still_usable():
    from crossmodal_ros.core.health import DEGRADED

    h = HealthMonitor({"lidar": 0.45})
    for k in range(31):
        if k % 3 != 2:  # every third sweep lost (a regular every-other loss would look like a 5 Hz LiDAR)
            h.message_ok("lidar", k * NS // 10)
    s = h.evaluate(3 * NS)["lidar"]
    assert s.state == DEGRADED and s.usable and "32% of messages lost" in s.reason, s.reason
    assert s.age_s == pytest.approx(0.0)


def test_a_lossy_input_gets_its_degraded_timeout_a_healthy_one_does_not():
    """Issue 15: a LiDAR that has been losing sweeps is expected to leave gaps, so it is STALE only
    after ``degraded_timeout_s`` (what the model can bridge); a healthy one that stops is STALE
    after ``timeout_s`` as before (the current gap does not count as loss)."""
    lossy = HealthMonitor({"lidar": 0.45}, degraded_timeouts_s={"lidar": 1.6})
    healthy = HealthMonitor({"lidar": 0.45}, degraded_timeouts_s={"lidar": 1.6})
    for k in range(31):  # 0.0 .. 3.0 s
        healthy.message_ok("lidar", k * NS // 10)
        if k % 3 != 2:
            lossy.message_ok("lidar", k * NS // 10)
    at = int(4.0 * NS)  # 1.0 s after the last message of both
    assert healthy.evaluate(at)["lidar"].state == STALE
    s = lossy.evaluate(at)["lidar"]
    assert s.state == "DEGRADED" and s.usable, s.reason
    s = lossy.evaluate(int(4.7 * NS))["lidar"]
    assert s.state == STALE and s.reason == "no message for 1.70 s (timeout 1.60 s while losing 32% of messages)"


def test_start_up_grace_from_the_first_tracks_then_stale():
    from crossmodal_ros.core.health import STARTING

    h = HealthMonitor({"lidar": 0.45, "tracks": 0.5}, startup_grace_s=1.0)
    h.message_ok("tracks", 10 * NS)
    h.start(10 * NS)
    s = h.evaluate(int(10.9 * NS))["lidar"]
    assert s.state == STARTING and s.usable
    s = h.evaluate(int(11.1 * NS))["lidar"]
    assert s.state == STALE and s.reason == "no message yet"


def test_health_is_judged_by_stamps_not_by_what_already_arrived():
    h = HealthMonitor({"lidar": 0.45})
    for k in range(80):  # 0.0 .. 7.9 s
        h.message_ok("lidar", k * NS // 10)
    for k in (120, 121):  # the node's tracks lag: clouds of 12.0 and 12.1 s are already in
        h.message_ok("lidar", k * NS // 10)
    s = h.evaluate(int(11.2 * NS))  # a cycle at 11.2 s: the LiDAR was silent since 7.9 s
    assert s["lidar"].state == STALE and s["lidar"].reason == "no message for 3.30 s (timeout 0.45 s)"
    assert h.evaluate(int(12.1 * NS))["lidar"].state in (OK, "DEGRADED")  # and healthy again at 12.1 s


def test_a_bad_message_stamped_after_the_cycle_does_not_fail_that_cycle():
    h = HealthMonitor({"lidar": 0.45})
    for k in range(14):  # 0.0 .. 1.3 s fine
        h.message_ok("lidar", k * NS // 10)
    h.message_invalid("lidar", int(2.1 * NS), "only 300 finite points (minimum 500)")  # already in, stamped 2.1 s
    assert h.evaluate(int(1.6 * NS))["lidar"].state == OK
    s = h.evaluate(int(2.1 * NS))["lidar"]
    assert (s.state, s.reason) == (INVALID, "only 300 finite points (minimum 500)")


def test_a_gap_before_the_loss_is_known_gets_the_degraded_timeout():
    """In its first second (fewer than MIN_MESSAGES_FOR_LOSS messages) a LiDAR's loss is unknown:
    a loaded start-up's first gap is not a dropout yet."""
    from crossmodal_ros.core.health import MIN_MESSAGES_FOR_LOSS

    h = HealthMonitor({"lidar": 0.45}, degraded_timeouts_s={"lidar": 1.6})
    for k in range(MIN_MESSAGES_FOR_LOSS - 1):
        h.message_ok("lidar", k * NS // 10)
    last = (MIN_MESSAGES_FOR_LOSS - 2) * NS // 10
    assert h.evaluate(last + NS)["lidar"].state == "OK"  # 1.0 s gap, 9 messages so far
    s = h.evaluate(last + int(1.7 * NS))["lidar"]
    assert s.state == STALE and s.reason == "no message for 1.70 s (timeout 1.60 s, 9 messages too few to know its loss)"
    plain = HealthMonitor({"lidar": 0.45})  # no degraded timeout configured: as before
    plain.message_ok("lidar", 0)
    assert plain.evaluate(int(0.5 * NS))["lidar"].state == STALE
