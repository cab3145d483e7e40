import pytest

from crossmodal_ros.core.branch import BranchSelector
from crossmodal_ros.core.stamps import NS_PER_S as NS

L, R, M = "lidar", "rgb", "motion_only"


@pytest.mark.parametrize("timeline, expected", [
    # (t_s, lidar_ok, camera_ok) per cycle -> branch per cycle; hysteresis 1.0 s
    ([(0.0, 1, 1), (0.1, 0, 1), (0.2, 0, 1)], [L, R, R]),                      # down at once
    ([(0.0, 1, 1), (0.1, 0, 0), (0.2, 0, 1)], [L, M, M]),                      # up to rgb needs hysteresis
    ([(0.0, 0, 1), (0.1, 1, 1), (0.6, 1, 1), (1.1, 1, 1)], [R, R, R, L]),      # up after 1.0 s healthy
    ([(0.0, 0, 1), (0.1, 1, 1), (0.6, 0, 1), (0.7, 1, 1), (1.2, 1, 1), (1.7, 1, 1)], [R, R, R, R, R, L]),  # flap restarts the clock
    ([(0.0, 0, 0), (0.1, 0, 1), (1.1, 0, 1)], [M, M, R]),
    ([(0.0, 1, 0), (0.1, 1, 0)], [L, L]),                                      # camera down while lidar fine: stay
])
def test_branch_selection_with_hysteresis(timeline, expected):
    sel = BranchSelector(hysteresis_s=1.0)
    got = [sel.update(int(t * NS), bool(lo), bool(co)).branch for t, lo, co in timeline]
    assert got == expected


def test_clock_jump_back_restarts_hysteresis():
    sel = BranchSelector(hysteresis_s=1.0)
    sel.update(10 * NS, False, True)                 # rgb
    sel.update(int(10.5 * NS), True, True)           # lidar healthy since 10.5
    d = sel.update(1 * NS, True, True)               # clock jumped back: clocks restart at 1.0
    assert d.branch == R
    assert sel.update(int(1.9 * NS), True, True).branch == R
    assert sel.update(2 * NS, True, True).branch == L


def test_changed_flag_and_reason():
    sel = BranchSelector(hysteresis_s=0.0)
    assert sel.update(0, True, True).changed is True  # first decision
    d = sel.update(NS // 10, False, True, reason="lidar STALE")
    assert d.changed and d.branch == R and d.reason == "lidar STALE"
    assert sel.update(NS // 5, False, True).changed is False


def test_min_dwell_delays_the_way_up_but_never_the_way_down():
    sel = BranchSelector(hysteresis_s=0.5, min_dwell_s=2.0)
    assert sel.update(0, True, True).branch == L
    assert sel.update(int(0.1 * NS), False, True).branch == R       # down at once
    # lidar healthy again from 0.2 s: hysteresis met at 0.7 s, dwell (since the switch at 0.1 s) at 2.1 s
    got = [sel.update(int(t * NS), True, True).branch for t in (0.2, 0.7, 2.0, 2.1)]
    assert got == [R, R, R, L]
    assert sel.update(int(2.2 * NS), False, True).branch == R       # down again at once, dwell or not
