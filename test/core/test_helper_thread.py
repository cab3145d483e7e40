"""The helper thread: where each part runs, what comes back, and that nothing is left running."""

import threading
import time

import pytest

from crossmodal_ros.core.helper_thread import beside, helper_thread_enabled, set_helper_thread


@pytest.fixture
def helper():
    set_helper_thread(True)
    yield
    set_helper_thread(False)


def thread_name() -> str:
    return threading.current_thread().name


def test_off_runs_both_parts_in_order_on_the_calling_thread():
    set_helper_thread(False)
    order = []
    main, side = beside(lambda: order.append("main") or thread_name(), lambda: order.append("side") or thread_name())
    assert not helper_thread_enabled()
    assert order == ["main", "side"]
    assert main == side == thread_name()


def test_on_runs_the_side_part_on_the_helper_thread(helper):
    main, side = beside(thread_name, thread_name)
    assert main == thread_name()
    assert side.startswith("crossmodal_helper")


def test_the_two_parts_overlap(helper):
    started = threading.Event()

    def side():
        started.set()
        return 2

    def main():  # returns only once the side part has started: they run at the same time
        assert started.wait(5.0)
        return 1

    assert beside(main, side) == (1, 2)


def test_a_failing_main_part_waits_for_the_side_part(helper):
    finished = []

    def side():
        time.sleep(0.05)
        finished.append(True)

    def main():
        raise ValueError("main failed")

    with pytest.raises(ValueError, match="main failed"):
        beside(main, side)
    assert finished == [True]


def test_a_failing_side_part_raises_on_the_calling_thread(helper):
    def side():
        raise RuntimeError("side failed")

    with pytest.raises(RuntimeError, match="side failed"):
        beside(lambda: 1, side)


def test_a_call_from_the_helper_thread_runs_inline_instead_of_waiting_for_itself(helper):
    inner = beside(lambda: None, lambda: beside(thread_name, thread_name))[1]
    assert inner[0] == inner[1]
    assert inner[0].startswith("crossmodal_helper")


def test_switching_off_stops_the_thread(helper):
    beside(lambda: None, lambda: None)
    set_helper_thread(False)
    assert not any(t.name.startswith("crossmodal_helper") for t in threading.enumerate())
