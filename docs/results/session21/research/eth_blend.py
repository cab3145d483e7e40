"""Research: ETH/UCY fold models, N=1 (z=0) blended toward constant velocity: fit w on the fold's val, score held-out."""

import numpy as np
import torch

from crossmodal_ros.core.predictor import constant_velocity_baseline
from crossmodal_ros.data.eth_ucy import (
    DT_S,
    target_mask,
    batch_windows,
    load_windows,
    split_files,
    heldout_files,
    default_data_root,
)
from crossmodal_ros.inference.checkpoint import load_checkpoint, model_from_checkpoint

torch.set_num_threads(1)

root = default_data_root()
W = np.round(np.linspace(0, 1, 21), 2)


def paths(model, files):
    ws = load_windows(files, 8, 12)
    Z, C, G = [], [], []
    for i in range(0, len(ws), 32):
        b = batch_windows(ws[i : i + 32], model.inputs_cfg.num_neighbors)
        m = target_mask(b["past_valid"].numpy(), b["future_valid"].numpy()) & b["agent_mask"].numpy()
        if not m.any():
            continue
        with torch.no_grad():
            pos, _ = model.predict(b, "bev", 1)
        Z.append(pos.numpy()[m][:, 0])
        G.append(b["bev_future_m"].numpy()[m])
        C.append(
            constant_velocity_baseline(
                b["bev_past_m"].numpy()[m], b["past_valid"].numpy()[m], b["class_ids"].numpy()[m], DT_S, 12
            )[:, 0]
        )
    return np.concatenate(Z), np.concatenate(C), np.concatenate(G)


def fde(p, g):
    return np.linalg.norm(p[:, -1] - g[:, -1], axis=-1)


tot = {"model": [], "cv": [], "blend": []}
for scene in ("eth", "hotel", "univ", "zara1", "zara2"):
    model = model_from_checkpoint(load_checkpoint(f"models/eth_ucy_8_12_{scene}.pt"))
    z, c, g = paths(model, split_files(root, scene, "val"))
    sc = [fde((1 - w) * z + w * c, g).mean() for w in W]
    w = W[int(np.argmin(sc))]
    zh, ch, gh = paths(model, heldout_files(root, scene))
    r = (fde(zh, gh).mean(), fde(ch, gh).mean(), fde((1 - w) * zh + w * ch, gh).mean())
    for k, v in zip(tot, r):
        tot[k].append(v)
    print(
        f"{scene}: val best w={w} (val model {sc[0]:.3f} -> {min(sc):.3f}, cv {sc[-1]:.3f}) | heldout model {r[0]:.3f} cv {r[1]:.3f} blend {r[2]:.3f}"
    )
print({k: round(float(np.mean(v)), 3) for k, v in tot.items()})
