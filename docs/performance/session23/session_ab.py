"""This session's two changes together against session 22's behaviour, in alternate whole bench cycles of one
process (32 agents, N = 20, 100 000-point sweeps; engine cycle + markers + PredictedObjects, without the
intake): session 22 = PredictedObjects from 9a72054's module and the BEV flow after the static raster;
session 23 = this tree. Argument: passes over the recording (default 3).

    python docs/performance/session23/session_ab.py 3
"""
import dataclasses
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core import inputs as I
from crossmodal_ros.core import predicted_objects as NEW
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, LIDAR, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.markers import line_strips
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.tools import bench

old_path = Path(tempfile.mkdtemp()) / "predicted_objects_s22.py"
old_path.write_text(subprocess.run(["git", "show", "9a72054:crossmodal_ros/core/predicted_objects.py"],
                                   capture_output=True, text=True, check=True).stdout)
spec = importlib.util.spec_from_file_location("predicted_objects_s22", old_path)
OLD = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = OLD
spec.loader.exec_module(OLD)

torch.set_num_threads(1)
H.set_helper_thread(True)
real_beside = I.beside
state = {"s23": True}
I.beside = lambda main, side: real_beside(main, side) if state["s23"] else (main(), side())
base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED, bench.CACHED_DURATION_S)[1])
tp = bench.DEFAULT_TOPICS
dense = [(t, bench.densify_cloud(m, 100_000, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
msgs = [(t, bench.replicate_tracks(m, 32) if t == tp[TRACKS] else m) for t, m in dense]
pred, icfg, _ = bench.make_predictor("lidar", {"lidar": Path("models/crossmodal_tracks_cam_v5.pt")}, 20, True)
icfg = dataclasses.replace(icfg, max_agents=max(icfg.max_agents, 32))
res = {False: [], True: []}
for _ in range(int(sys.argv[1]) if len(sys.argv) > 1 else 3):
    engine = PredictionEngine(NodeConfig(), pred, icfg)
    handlers = {tp[LIDAR]: engine.on_cloud, tp[CAMERA]: engine.on_image, tp[CAMERA_INFO]: engine.on_camera_info,
                tp[SEMANTIC]: engine.on_semantic, tp[ODOMETRY]: engine.on_odometry}
    n = 0
    for topic, msg in msgs:
        if topic != tp[TRACKS]:
            handler = handlers.get(topic)
            if handler:
                handler(msg)
            continue
        state["s23"] = n % 2 == 0
        M = NEW if state["s23"] else OLD
        t0 = time.perf_counter()
        r = engine.on_tracks(msg)
        if r is None or r.predictions is None:
            continue
        line_strips(r.predictions, 6, 0.3)
        got = M.cycle_tracks(engine.pipeline, r.predictions)
        if got is not None:
            M.predicted_objects_cdr(M.build_predicted_objects(r.predictions, got[0], T_out_from_tracks=got[1]))
        ms = (time.perf_counter() - t0) * 1e3
        n += 1
        if n > 12:
            res[state["s23"]].append(ms)
for s23, v in res.items():
    v = np.array(v)
    print(f"session {23 if s23 else 22}: {len(v)} cycles, p50 {np.median(v):.2f} mean {v.mean():.2f} "
          f"p90 {np.percentile(v, 90):.2f} p99 {np.percentile(v, 99):.2f} ms")
