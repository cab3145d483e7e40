"""Whole bench cycles, alternating in one process: A as shipped (the BEV flow O beside the static raster S);
B the same plus the Kalman prior and the handoff's filter of the window's tracks, duplicated (results dropped),
after O on the helper thread. If B cost no more than A, moving those two there would hide them.

    python docs/performance/session23/numpy_beside_rasters.py 3
"""
import time

import alternate_cycles as A
import numpy as np

from crossmodal_ros.core import inputs as I
from crossmodal_ros.core.handoff import kinematic_handoff
from crossmodal_ros.core.kalman_cv import kalman_cv_prior

pred, inputs = A.shipped_predictor()
messages = A.bench_messages()
meas, psd = pred.model.branches["bev"].kalman_noise
state = {"mode": "A", "window": None}
sampled = []  # every 10th window, to time the numpy work alone afterwards


def numpy_work(window=None):
    a = (window or state["window"]).agents
    past, valid, ids = np.asarray(a.past_xy_m, np.float64), np.asarray(a.past_valid, bool), np.asarray(a.class_ids)
    kalman_cv_prior(past, valid, ids, 0.4, 10, meas, psd, 0.0)
    kinematic_handoff(past, valid, ids, 0.4, 10, meas, psd, pred.model.handoff)


real_beside = I.beside
I.beside = lambda main, side: real_beside(main, (lambda: (side(), numpy_work())[0]) if state["mode"] == "B" else side)
step = pred.step


def remember_window(window, branch):
    state["window"] = window
    if state["mode"] == "A" and len(sampled) < 200:
        sampled.append(window)
    return step(window, branch)


pred.step = remember_window
times = A.alternate(pred, inputs, messages, ("A", "B"), lambda mode: state.update(mode=mode), A.passes_argument())
for mode in ("A", "B"):
    print(A.summary(mode, times[mode]))
alone = []
for window in sampled[::5]:
    t0 = time.perf_counter()
    numpy_work(window)
    alone.append((time.perf_counter() - t0) * 1e3)
print(f"the numpy work alone: p50 {np.median(alone):.2f} ms")
