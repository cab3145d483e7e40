"""Whole bench cycles (32 agents, N = 20, 100 000-point sweeps; engine cycle + markers + PredictedObjects,
without the intake) with the BEV flow drawn beside the static raster in every other cycle and in order in
the others, in one process, so that the machine's drift falls on both alike. Argument: passes over the
recording (default 3).

    python docs/performance/session23/interleaved.py 3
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
from crossmodal_ros.core.input_kinds import TRACKS, LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, ODOMETRY
torch.set_num_threads(1)
H.set_helper_thread(True)
real_beside = I.beside
state = {"on": True}
I.beside = lambda main, side: real_beside(main, side) if state["on"] else (main(), side())
base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED, bench.CACHED_DURATION_S)[1])
tp = bench.DEFAULT_TOPICS
dense = [(t, bench.densify_cloud(m, 100_000, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
msgs = [(t, bench.replicate_tracks(m, 32) if t == tp[TRACKS] else m) for t, m in dense]
pred, icfg, name = bench.make_predictor('lidar', {'lidar': Path('models/crossmodal_tracks_cam_v5.pt')}, 20, True)
icfg = dataclasses.replace(icfg, max_agents=max(icfg.max_agents, 32))
res = {True: [], False: []}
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
        state["on"] = n % 2 == 0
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
            res[state["on"]].append(dt)
for k in (False, True):
    v = np.array(res[k])
    print(f"pairing {'on ' if k else 'off'}: n {len(v)} p50 {np.median(v):.2f} p90 {np.percentile(v, 90):.2f} p99 {np.percentile(v, 99):.2f} mean {v.mean():.2f} ms")
