"""The network stage (``predict_window_modes``) on the last 30 32-agent windows of the bench recording,
N = 20, with the helper thread off and on in turn (8 rounds), and whether the outputs are identical.

    python docs/performance/session22/ab_network_stage.py
"""
import sys, time, numpy as np, torch
from crossmodal_ros.networks import model as M
from crossmodal_ros.core import helper_thread as H
from crossmodal_ros.tools import bench
captured = []
orig = M.SharedCrossModalModel.predict_window_modes
def cap(self, inputs, *a, **kw):
    captured.append((self, inputs, a)); del captured[:-30]
    return orig(self, inputs, *a, **kw)
M.SharedCrossModalModel.predict_window_modes = cap
sys.argv = ["x", "--json", "/tmp/ab_network_stage.json", "--agents", "32", "--samples", "20", "--variants", "lidar", "--skip",
            "dds", "rss", "train", "failover", "--checkpoint", "models/crossmodal_tracks_cam_v5.pt", "--cycles", "40",
            "--helper-thread", "off"]
bench.main()
def run(fn):
    ts = []
    for model, inputs, a in captured:
        t0 = time.perf_counter(); fn(model, inputs, *a); ts.append((time.perf_counter() - t0) * 1e3)
    return ts
res = {"off": [], "on": []}
for r in range(8):
    H.set_helper_thread(False); res["off"] += run(orig)
    H.set_helper_thread(True); res["on"] += run(orig)
for k, v in res.items():
    print(f"{k:10s} p50 {np.median(v):.2f} mean {np.mean(v):.2f} p90 {np.percentile(v, 90):.2f}")
# same outputs?
model, inputs, a = captured[-1]
H.set_helper_thread(False)
o1 = orig(model, inputs, a[0], a[1], a[2], torch.Generator().manual_seed(3), *a[4:])
H.set_helper_thread(True)
o2 = orig(model, inputs, a[0], a[1], a[2], torch.Generator().manual_seed(3), *a[4:])
print("identical:", all(np.array_equal(x, y) for x, y in zip(o1, o2)))
