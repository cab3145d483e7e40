import pytest

from crossmodal_ros.core.buffers import StampedBuffer
from crossmodal_ros.core.stamps import NS_PER_S as NS


@pytest.mark.parametrize("stamps, expected", [
    ([0, 1, 2, 3, 4], [2, 3, 4]),          # age bound: horizon 2 s
    ([4, 3, 2], [2, 3, 4]),                 # out of order is sorted
    ([0, 0, 1], [0, 1]),                    # duplicate stamp replaces
])
def test_buffer_keeps_sorted_recent_items(stamps, expected):
    buf = StampedBuffer(horizon_ns=2 * NS, max_items=10)
    for s in stamps:
        buf.add(s * NS, s)
    assert [item for _, item in buf.items()] == expected


def test_buffer_count_bound():
    buf = StampedBuffer(horizon_ns=100 * NS, max_items=3)
    for s in range(6):
        buf.add(s * NS, s)
    assert [item for _, item in buf.items()] == [3, 4, 5]


@pytest.mark.parametrize("query, tol, expected", [(1.04, 0.05, 1), (0.96, 0.05, 1), (1.5, 0.05, None), (1.6, 0.5, 2)])
def test_nearest_within_tolerance(query, tol, expected):
    buf = StampedBuffer(horizon_ns=100 * NS, max_items=10)
    for s in (0, 1, 2):
        buf.add(s * NS, s)
    assert buf.nearest(int(query * NS), int(tol * NS)) == expected


def test_bracket():
    buf = StampedBuffer(horizon_ns=100 * NS, max_items=10)
    for s in (0, 1, 2):
        buf.add(s * NS, s)
    before, after = buf.bracket(int(1.5 * NS))
    assert before == (1 * NS, 1) and after == (2 * NS, 2)
    assert buf.bracket(-1)[0] is None and buf.bracket(3 * NS)[1] is None
