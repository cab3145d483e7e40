"""Session 24: OpenCV with one thread (``cv2.setNumThreads(1)``) against its default (every core) in the
node's cycle, where the helper thread already draws the BEV flow beside the static raster.

Whole cycles of the shipped model at 32 agents, N = 20, taking turns cycle by cycle in one process
(``alternate_cycles.alternate``); one pass of each arm from the same latent draws first, to compare the
predictions. Run from the repository root: ``python docs/performance/session24/opencv_threads.py [passes]``.
"""
import sys
from pathlib import Path

import cv2

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "session23"))
import alternate_cycles as ac


def main() -> None:
    passes = ac.passes_argument()
    pred, inputs = ac.shipped_predictor()
    messages = ac.bench_messages()
    default = cv2.getNumThreads()
    arms = {f"OpenCV {default} threads": default, "OpenCV 1 thread": 1}

    def use_mode(arm: str) -> None:
        cv2.setNumThreads(arms[arm])

    cycles, same = ac.same_predictions(pred, inputs, messages, list(arms), use_mode)
    print(f"predictions of {cycles} cycles identical in both arms: {same}")
    for arm, ms in ac.alternate(pred, inputs, messages, list(arms), use_mode, passes=passes).items():
        print(ac.summary(arm, ms))


if __name__ == "__main__":
    main()
