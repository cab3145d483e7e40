"""AV2 moving vehicles: FDE@4 s of each method's most probable path, and of oracles that pick the best
of several per row (a bound on what choosing among them could reach, not a predictor).

    for L in 7fab2350-7eaf-3b7e-a39d-6937a4c1bede adcf7d18-0510-35b0-a2fa-b4cea13a6d76; do
      crossmodal-import av2-score /tmp/av2_imp/$L --checkpoint models/crossmodal_tracks_cam_v5.pt \
        --name cam_v5 --json runs/s22/av2_${L:0:8}.json --paths runs/s22/av2_${L:0:8}_paths.npz
    done
    python docs/results/session22/av2_oracle.py
"""
import numpy as np, sys
from crossmodal_ros.tools.import_data import MOVING_MIN_DISPLACEMENT_M
for s in ["7fab2350", "adcf7d18"]:
    p = np.load(f"runs/s22/av2_{s}_paths.npz")
    cv = p["constant_velocity"]; now = 2 * cv[:, 0] - cv[:, 1]
    truth = p["truth"]
    ok = np.isfinite(truth[:, -1]).all(1)
    moving = ok & (np.hypot(*(truth[:, -1] - now).T) >= MOVING_MIN_DISPLACEMENT_M)
    veh = moving & np.isin(p["class_id"], [0, 1, 2])
    methods = ["cam_v5", "cam_v5/sample0", "constant_velocity", "kalman_cv", "kalman_ctrv", "kalman_cv_adaptive", "lane_following"]
    fde = {m: np.hypot(*(p[m][:, -1] - truth[:, -1]).T) for m in methods}
    print(s, "moving vehicles", veh.sum(), "moving all", moving.sum())
    for m in methods:
        print(f"  {m:20s} {np.nanmean(fde[m][veh]):.2f}  ({np.nanmean(fde[m][veh]) / np.nanmean(fde['constant_velocity'][veh]):.2f}x CV); all moving {np.nanmean(fde[m][moving]):.2f}")
    stack = np.stack([fde[m][veh] for m in methods], 1)
    print(f"  oracle over all       {np.nanmin(stack, 1).mean():.2f} ({np.nanmin(stack, 1).mean() / np.nanmean(fde['constant_velocity'][veh]):.2f}x)")
    kin = np.stack([fde[m][veh] for m in ["constant_velocity", "kalman_cv", "kalman_ctrv", "kalman_cv_adaptive"]], 1)
    print(f"  oracle kinematic only {np.nanmin(kin, 1).mean():.2f} ({np.nanmin(kin, 1).mean() / np.nanmean(fde['constant_velocity'][veh]):.2f}x)")
    two = np.stack([fde[m][veh] for m in ["cam_v5/sample0", "constant_velocity"]], 1)
    print(f"  oracle z0 or CV       {np.nanmin(two, 1).mean():.2f} ({np.nanmin(two, 1).mean() / np.nanmean(fde['constant_velocity'][veh]):.2f}x)")
