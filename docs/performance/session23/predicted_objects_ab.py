"""PredictedObjects build + CDR, session 22's module against this one, alternated on the same 40 captured
32-agent cycles of the bench recording (N = 20, traces and helper on); and whether the bytes are identical.

    python docs/performance/session23/predicted_objects_ab.py
"""
import sys
import time

import alternate_cycles as A
import numpy as np

from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.core import predicted_objects as NEW
from crossmodal_ros.tools import bench

OLD = A.session22_module("crossmodal_ros/core/predicted_objects.py")
pred, inputs = A.shipped_predictor()
captured = []
build = NEW.build_predicted_objects


def capture(pred, tracks, **kw):
    captured.append((pred, tracks, kw))
    del captured[:-40]
    return build(pred, tracks, **kw)


NEW.build_predicted_objects = capture
bench.run_cycles(A.bench_messages(), "lidar", pred, inputs, A.AGENTS, 60, A.WARMUP_CYCLES)
NEW.build_predicted_objects = build
H.set_helper_thread(False)

same = all(OLD.predicted_objects_cdr(OLD.build_predicted_objects(p, t, **k)) ==
           NEW.predicted_objects_cdr(NEW.build_predicted_objects(p, t, **k)) for p, t, k in captured)
print(f"{len(captured)} cycles, bytes identical: {same}")
times = {"session 22": ([], []), "session 23": ([], [])}
for _ in range(10):
    for name, M in (("session 22", OLD), ("session 23", NEW)):
        for p, t, k in captured:
            t0 = time.perf_counter()
            data = M.build_predicted_objects(p, t, **k)
            t1 = time.perf_counter()
            M.predicted_objects_cdr(data)
            t2 = time.perf_counter()
            times[name][0].append(t1 - t0)
            times[name][1].append(t2 - t1)
for name, (b, c) in times.items():
    print(f"{name}: build p50 {1e3 * np.median(b):.3f} ms, CDR p50 {1e3 * np.median(c):.3f} ms, "
          f"both p50 {1e3 * np.median(np.add(b, c)):.3f} ms")
sys.exit(0 if same else 1)
