"""The BEV static raster S and the BEV flow O of 30 captured 32-agent windows of the bench recording: in
order and beside each other (core.helper_thread), OpenCV with 2 and with 1 thread, interleaved per window;
the rasters must come out identical.

    python docs/performance/session23/static_flow.py
"""
import time

import alternate_cycles as A
import cv2
import numpy as np

from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core.box_raster import render_bev_boxes
from crossmodal_ros.core.flow import flow_sequence
from crossmodal_ros.core.inputs import build_bev_static
from crossmodal_ros.tools import bench

pred, cfg = A.shipped_predictor()
wins = []
step = pred.step


def capture(window, branch):
    wins.append(window)
    del wins[:-30]
    return step(window, branch)


pred.step = capture
bench.run_cycles(A.bench_messages(), "lidar", pred, cfg, A.AGENTS, 40, A.WARMUP_CYCLES)


def static(w):
    return build_bev_static(w, cfg)


def flow(w):
    a = w.agents
    k = a.num_agents
    boxes = render_bev_boxes(np.asarray(a.past_xy_m, np.float64), np.asarray(a.past_yaw_rad, np.float64),
                             np.asarray(a.past_valid, bool), np.asarray(a.extent_m, np.float64).reshape(k, 3),
                             np.asarray(a.class_ids, np.int64), cfg.bev)
    return flow_sequence(boxes, cfg.flow_method)[0]


res = {}
for _ in range(4):
    for w in wins:
        for threads in (2, 1):
            cv2.setNumThreads(threads)
            t0 = time.perf_counter()
            s1, f1 = static(w), flow(w)
            t1 = time.perf_counter()
            s2, f2 = H.beside(lambda: static(w), lambda: flow(w))
            t2 = time.perf_counter()
            res.setdefault(f"in order, cv2 {threads}", []).append(t1 - t0)
            res.setdefault(f"beside, cv2 {threads}", []).append(t2 - t1)
            assert np.array_equal(s1, s2) and np.array_equal(f1, f2)
for k, v in res.items():
    print(f"{k:20s} p50 {1e3 * np.median(v):.2f} ms  mean {1e3 * np.mean(v):.2f}")
w = wins[5]
cv2.setNumThreads(1)
a1, b1 = static(w), flow(w)
cv2.setNumThreads(2)
a2, b2 = static(w), flow(w)
print("identical across cv2 thread counts:", np.array_equal(a1, a2), np.array_equal(b1, b2))
