import numpy as np

from crossmodal_ros.core.percentiles import latency_summary_ms


def test_summary_of_three_values():
    assert latency_summary_ms([10.0, 30.0, 20.0]) == {"p50_ms": 20.0, "p99_ms": 29.8, "max_ms": 30.0, "n": 3}


def test_empty_and_non_finite():
    assert latency_summary_ms([]) == {"p50_ms": None, "p99_ms": None, "max_ms": None, "n": 0}
    assert latency_summary_ms(np.array([np.nan, 5.0]))["n"] == 1
