"""A: shipped. B (estimate of moving the label projection to the helper): the helper projects the labels after O,
the cycle thread renders S without labels (the label scatter, ~0.2 ms, left out)."""
import sys, time, dataclasses, numpy as np, torch
from pathlib import Path
from crossmodal_ros.tools import bench
from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core import inputs as I
from crossmodal_ros.core import bev as B
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.markers import line_strips
from crossmodal_ros.core.predicted_objects import cycle_predicted_objects, predicted_objects_cdr
from crossmodal_ros.core.input_kinds import TRACKS, LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, ODOMETRY
torch.set_num_threads(1)
H.set_helper_thread(True)
pred, icfg, name = bench.make_predictor('lidar', {'lidar': Path('models/crossmodal_tracks_cam_v5.pt')}, 20, True)
state = {"mode": "A", "window": None}
real_labels = B.point_labels_from_camera
real_beside = I.beside
def labels_patch(points, camera, image):
    if state["mode"] == "B":
        return None  # render without labels on the cycle thread
    return real_labels(points, camera, image)
I.point_labels_from_camera = labels_patch
def beside_patch(main, side):
    if state["mode"] == "B":
        w = state["window"]
        def side2():
            r = side()
            cloud = w.clouds[0]
            pts = B.lidar_points_in_window(cloud.points_in_lidar, np.asarray(w.T_ego_from_lidar), np.zeros(3))
            real_labels(pts, w.camera, w.labels[0].pixels)
            return r
        return real_beside(main, side2)
    return real_beside(main, side)
I.beside = beside_patch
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
for k, v in res.items():
    v = np.array(v)
    print(f"{k}: n {len(v)} p50 {np.median(v):.2f} mean {v.mean():.2f} p99 {np.percentile(v, 99):.2f}")
