"""The traced and the eager predictor give identical Predictions on the bench recording's 32-agent windows
(lidar and rgb branches): trajectories, probabilities, samples.

    python docs/performance/session22/torchscript_identity.py
"""
import sys, numpy as np, torch
from pathlib import Path
from crossmodal_ros.inference import learned_predictor as LP
from crossmodal_ros.tools import bench
windows = []
orig = LP.LearnedPredictor.step
def step(self, window, branch):
    if len(windows) < 40 and window.agents.num_agents > 2:
        windows.append(window)
    return orig(self, window, branch)
LP.LearnedPredictor.step = step
sys.argv = ["x", "--json", "/tmp/torchscript_identity.json", "--agents", "32", "--samples", "20", "--variants", "lidar", "--skip",
            "dds", "rss", "train", "failover", "--checkpoint", "models/crossmodal_tracks_cam_v5.pt", "--cycles", "40"]
bench.main()
LP.LearnedPredictor.step = orig
ck = Path("models/crossmodal_tracks_cam_v5.pt")
traced, _, _ = LP.load_learned_predictor(ck, 20, torchscript=True)
eager, _, _ = LP.load_learned_predictor(ck, 20, torchscript=False)
same = True
for w in windows:
    for branch in ("lidar", "rgb"):
        traced.generator.manual_seed(5); eager.generator.manual_seed(5)
        a, b = traced.step(w, branch), eager.step(w, branch)
        for f in ("trajectories", "scores", "samples"):
            x, y = getattr(a, f), getattr(b, f)
            same &= (x is None and y is None) or np.array_equal(x, y)
print("windows", len(windows), "identical:", same)
