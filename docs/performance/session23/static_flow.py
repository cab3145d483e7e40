"""The BEV static raster S and the BEV flow O of 30 captured 32-agent windows of the bench recording: in
order and beside each other (core.helper_thread), OpenCV with 2 and with 1 thread, interleaved per window;
the rasters must come out identical.

    python docs/performance/session23/static_flow.py
"""
import time
from pathlib import Path

import cv2
import numpy as np
import torch

from crossmodal_ros.core.input_kinds import LIDAR, TRACKS
from crossmodal_ros.tools import bench
from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core.inputs import build_bev_static
from crossmodal_ros.core.box_raster import render_bev_boxes
from crossmodal_ros.core.flow import flow_sequence
from crossmodal_ros.inference.checkpoint import load_checkpoint, inputs_config_of
cfg = inputs_config_of(load_checkpoint('models/crossmodal_tracks_cam_v5.pt'))
torch.set_num_threads(1)
base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED, bench.CACHED_DURATION_S)[1])
tp = bench.DEFAULT_TOPICS
dense = [(t, bench.densify_cloud(m, 100_000, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
msgs = [(t, bench.replicate_tracks(m, 32) if t == tp[TRACKS] else m) for t, m in dense]
pred, icfg, _ = bench.make_predictor("lidar", {"lidar": Path("models/crossmodal_tracks_cam_v5.pt")}, 20, True)
wins = []
step = pred.step
def capture(window, branch):
    wins.append(window); del wins[:-30]
    return step(window, branch)
pred.step = capture
bench.run_cycles(msgs, "lidar", pred, icfg, 32, 40, 12)
H.set_helper_thread(True)
def static(w):
    return build_bev_static(w, cfg)
def flow(w):
    a = w.agents
    k, t = a.num_agents, w.num_steps
    boxes = render_bev_boxes(np.asarray(a.past_xy_m, np.float64), np.asarray(a.past_yaw_rad, np.float64),
                             np.asarray(a.past_valid, bool), np.asarray(a.extent_m, np.float64).reshape(k, 3),
                             np.asarray(a.class_ids, np.int64), cfg.bev)
    return flow_sequence(boxes, cfg.flow_method)[0]
res = {}
for rep in range(4):
    for w in wins:
        for threads in (2, 1):
            cv2.setNumThreads(threads)
            t0 = time.perf_counter(); s1 = static(w); f1 = flow(w); t1 = time.perf_counter()
            s2, f2 = H.beside(lambda: static(w), lambda: flow(w)); t2 = time.perf_counter()
            res.setdefault(f'in order, cv2 {threads}', []).append(t1 - t0)
            res.setdefault(f'beside, cv2 {threads}', []).append(t2 - t1)
            assert np.array_equal(s1, s2) and np.array_equal(f1, f2)
for k, v in res.items():
    print(f'{k:20s} p50 {1e3 * np.median(v):.2f} ms  mean {1e3 * np.mean(v):.2f}')
cv2.setNumThreads(2)
# identical across thread counts?
w = wins[5]
cv2.setNumThreads(1); a1, b1 = static(w), flow(w)
cv2.setNumThreads(2); a2, b2 = static(w), flow(w)
print('identical across cv2 thread counts:', np.array_equal(a1, a2), np.array_equal(b1, b2))
