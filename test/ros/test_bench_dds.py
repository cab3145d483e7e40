"""ros/bench_dds: the end-to-end latency summary never reports a latency that was not measured."""

from crossmodal_ros.ros.bench_dds import latency_summary


def test_nothing_received_is_no_latency_not_zero_ms():
    summary = latency_summary([])
    assert summary["p50_ms"] is None and summary["p99_ms"] is None and summary["max_ms"] is None
    assert summary["n"] == 0 and "no markers received" in summary["error"]


def test_latency_summary_of_received_markers():
    summary = latency_summary([10.0, 20.0, 30.0])
    assert summary == {"p50_ms": 20.0, "p99_ms": 29.8, "max_ms": 30.0, "n": 3}
