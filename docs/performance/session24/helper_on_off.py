"""Session 24: the helper thread (``cycle.helper_thread``) on against off on this session's machine.

Whole cycles of the shipped model at 32 agents, N = 20, taking turns cycle by cycle in one process
(``alternate_cycles.alternate``). The predictions are the same either way (``test_helper_thread``).
Run from the repository root: ``python docs/performance/session24/helper_on_off.py [passes]``.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "session23"))
import alternate_cycles as ac

from crossmodal_ros.core import helper_thread
from crossmodal_ros.tools.bench import machine_speed


def main() -> None:
    passes = ac.passes_argument()
    print("machine speed at start:", machine_speed())
    pred, inputs = ac.shipped_predictor()
    times = ac.alternate(pred, inputs, ac.bench_messages(), ["helper on", "helper off"],
                         lambda mode: helper_thread.set_helper_thread(mode == "helper on"), passes=passes)
    for mode, ms in times.items():
        print(ac.summary(mode, ms))
    print("machine speed at end:", machine_speed())


if __name__ == "__main__":
    main()
