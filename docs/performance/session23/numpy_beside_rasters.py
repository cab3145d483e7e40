"""Whole bench cycles, alternating in one process: A as shipped (the BEV flow O beside the static raster S);
B the same plus the Kalman prior and the handoff's filter of the window's tracks, duplicated (results dropped),
after O on the helper thread. If B cost no more than A, moving those two there would hide them.

    python docs/performance/session23/numpy_beside_rasters.py 3
"""
import sys, time, dataclasses, numpy as np, torch
from pathlib import Path
from crossmodal_ros.tools import bench
from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core import inputs as I
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.markers import line_strips
from crossmodal_ros.core.predicted_objects import cycle_predicted_objects, predicted_objects_cdr
from crossmodal_ros.core.kalman_cv import kalman_cv_prior
from crossmodal_ros.core.handoff import kinematic_handoff
from crossmodal_ros.core.input_kinds import TRACKS, LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, ODOMETRY
torch.set_num_threads(1)
H.set_helper_thread(True)
pred, icfg, name = bench.make_predictor('lidar', {'lidar': Path('models/crossmodal_tracks_cam_v5.pt')}, 20, True)
br = pred.model.branches['bev']
meas, psd = br.kalman_noise
real_beside = I.beside
state = {"mode": "A", "window": None}
real_build = I.build_model_inputs
def numpy_work():
    a = state["window"].agents
    past = np.asarray(a.past_xy_m, np.float64); valid = np.asarray(a.past_valid, bool); ids = np.asarray(a.class_ids)
    kalman_cv_prior(past, valid, ids, 0.4, 10, meas, psd, 0.0)
    kinematic_handoff(past, valid, ids, 0.4, 10, meas, psd, pred.model.handoff)
def patched(main, side):
    if state["mode"] == "B":
        return real_beside(main, lambda: (side(), numpy_work())[0])
    return real_beside(main, side)
I.beside = patched
base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED, bench.CACHED_DURATION_S)[1])
tp = bench.DEFAULT_TOPICS
dense = [(t, bench.densify_cloud(m, 100_000, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
msgs = [(t, bench.replicate_tracks(m, 32) if t == tp[TRACKS] else m) for t, m in dense]
icfg = dataclasses.replace(icfg, max_agents=max(icfg.max_agents, 32))
step = pred.step
def st(window, branch):
    state["window"] = window
    return step(window, branch)
pred.step = st
res = {"A": [], "B": []}
seq = []
for rep in range(int(sys.argv[1]) if len(sys.argv) > 1 else 3):
    engine = PredictionEngine(NodeConfig(), pred, icfg)
    handlers = {tp[LIDAR]: engine.on_cloud, tp[CAMERA]: engine.on_image, tp[CAMERA_INFO]: engine.on_camera_info,
                tp[SEMANTIC]: engine.on_semantic, tp[ODOMETRY]: engine.on_odometry}
    n = 0
    for topic, msg in msgs:
        if topic != tp[TRACKS]:
            h = handlers.get(topic)
            if h: h(msg)
            continue
        state["mode"] = "AB"[n % 2]
        t0 = time.perf_counter()
        r = engine.on_tracks(msg)
        if r is None or r.predictions is None:
            continue
        line_strips(r.predictions, 6, 0.3)
        o = cycle_predicted_objects(engine.pipeline, r.predictions)
        if o is not None: predicted_objects_cdr(o)
        dt = (time.perf_counter() - t0) * 1e3
        n += 1
        if n > 12:
            res[state["mode"]].append(dt)
            if state["window"] is not None and n % 10 == 0:
                t1 = time.perf_counter(); numpy_work(); seq.append((time.perf_counter() - t1) * 1e3)
for k, v in res.items():
    v = np.array(v)
    print(f"{k}: n {len(v)} p50 {np.median(v):.2f} mean {v.mean():.2f} p99 {np.percentile(v, 99):.2f}")
print(f"the numpy work alone: p50 {np.median(seq):.2f} ms")
