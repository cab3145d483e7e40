"""PredictedObjects build + CDR, session 22's module against this one, alternated on the same 40 captured
32-agent cycles of the bench recording (N = 20, traces and helper on); and whether the bytes are identical.

    python docs/performance/session23/predicted_objects_ab.py
"""
import importlib.util, subprocess, sys, tempfile, time
from pathlib import Path

import numpy as np
import torch

from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core import predicted_objects as NEW
from crossmodal_ros.core.input_kinds import LIDAR, TRACKS
from crossmodal_ros.tools import bench

old_src = subprocess.run(["git", "show", "9a72054:crossmodal_ros/core/predicted_objects.py"], capture_output=True,
                         text=True, check=True).stdout
old_path = Path(tempfile.mkdtemp()) / "predicted_objects_s22.py"
old_path.write_text(old_src)
spec = importlib.util.spec_from_file_location("predicted_objects_s22", old_path)
OLD = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = OLD  # dataclasses look their module up
spec.loader.exec_module(OLD)

torch.set_num_threads(1)
H.set_helper_thread(True)
captured = []
build = NEW.build_predicted_objects
def capture(pred, tracks, **kw):
    captured.append((pred, tracks, kw)); del captured[:-40]
    return build(pred, tracks, **kw)
NEW.build_predicted_objects = capture
base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED, bench.CACHED_DURATION_S)[1])
tp = bench.DEFAULT_TOPICS
dense = [(t, bench.densify_cloud(m, 100_000, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
msgs = [(t, bench.replicate_tracks(m, 32) if t == tp[TRACKS] else m) for t, m in dense]
pred, icfg, _ = bench.make_predictor("lidar", {"lidar": Path("models/crossmodal_tracks_cam_v5.pt")}, 20, True)
bench.run_cycles(msgs, "lidar", pred, icfg, 32, 60, 12)
NEW.build_predicted_objects = build
H.set_helper_thread(False)

same = all(OLD.predicted_objects_cdr(OLD.build_predicted_objects(p, t, **k)) ==
           NEW.predicted_objects_cdr(NEW.build_predicted_objects(p, t, **k)) for p, t, k in captured)
print(f"{len(captured)} cycles, bytes identical: {same}")
times = {"session 22": ([], []), "session 23": ([], [])}
for _ in range(10):
    for name, M in (("session 22", OLD), ("session 23", NEW)):
        for p, t, k in captured:
            t0 = time.perf_counter(); data = M.build_predicted_objects(p, t, **k); t1 = time.perf_counter()
            M.predicted_objects_cdr(data); t2 = time.perf_counter()
            times[name][0].append(t1 - t0); times[name][1].append(t2 - t1)
for name, (b, c) in times.items():
    print(f"{name}: build p50 {1e3 * np.median(b):.3f} ms, CDR p50 {1e3 * np.median(c):.3f} ms, "
          f"both p50 {1e3 * np.median(np.add(b, c)):.3f} ms")
sys.exit(0 if same else 1)
