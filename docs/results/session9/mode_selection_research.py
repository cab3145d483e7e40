"""Session 9 research (not part of the package): other ways to pick the K = 6 published modes,
scored by crossmodal-eval with every other setting unchanged (the same draws, seed 0).

    STRATEGY=<s> python docs/results/session9/mode_selection_research.py <crossmodal-eval arguments>

<s>: ``base`` (the shipped predict_modes: z = 0 + k-means centres, head softmax);
``nms:R[:rel][:z0][:sel]``: greedy non-maximum suppression over the draws ranked by the head's
logits, endpoints closer than R m (``rel``: R x the z = 0 travel, at least 0.5 m) suppressed,
``z0`` keeps z = 0 first; probabilities = each draw's head softmax over all draws summed onto its
nearest mode (``sel``: the head's softmax over the six picks instead); ``cls:Rp:Rc:Rv``: the same
with a radius per class (pedestrians, cyclists, vehicles), z = 0 first; ``kagg``: the k-means modes
with the summed draw probabilities. Results: docs/results.md "Session 9".
"""
import os
import sys
import numpy as np
import torch
from crossmodal_ros.networks import model as M
from crossmodal_ros.core.modes import select_modes
from crossmodal_ros.tools.evaluate import main

STRAT = os.environ.get("STRATEGY", "base")

def nms_pick(end, order, radius, k):
    """end (A, M, 2), order (A, M) candidate indices by score desc -> (A, k) picks."""
    A, Mn, _ = end.shape
    picks = np.zeros((A, k), np.int64)
    for a in range(A):
        chosen = []
        sup = np.zeros(Mn, bool)
        for j in order[a]:
            if sup[j]:
                continue
            chosen.append(j)
            if len(chosen) == k:
                break
            d = np.linalg.norm(end[a] - end[a, j], axis=-1)
            sup |= d < radius[a]
        if len(chosen) < k:  # too few apart: the best remaining by score
            rest = [j for j in order[a] if j not in chosen]
            chosen += rest[:k - len(chosen)]
        picks[a] = chosen
    return picks

orig = M.SharedCrossModalModel.predict_modes

@torch.no_grad()
def predict_modes(self, inputs, modality, num_samples, num_modes, generator=None, latent_scale=1.0, mode_samples=0):
    if STRAT == "base":
        return orig(self, inputs, modality, num_samples, num_modes, generator, latent_scale, mode_samples)
    steps = self.inputs_cfg.predicted_steps
    b, k = inputs["past_valid"].shape[:2]
    branch = self.branches[modality]
    mode_samples = int(mode_samples) or num_samples
    c, last, mask, frame = self.conditions(inputs, (modality,))[modality]
    draws = max(num_samples, mode_samples)
    z = latent_scale * torch.randn(b, k, draws, self.latent_dim, generator=generator, device=c.device)
    z[..., 0, :] = 0
    dec = branch.decoder(z, c)
    drawn = branch.positions(dec, last, frame).cpu().numpy().astype(np.float32)
    samples = drawn[:, :, :num_samples]
    cand = drawn[:, :, :mode_samples]  # (b, k, M, T, 2)
    logits_all = branch.scorer(dec[:, :, :mode_samples], c).cpu().numpy()  # (b,k,M)
    A = b * k
    X = cand.reshape(A, mode_samples, steps, 2)
    L = logits_all.reshape(A, mode_samples)
    parts = STRAT.split(":")
    if parts[0] == "kagg":
        cl = select_modes(X[:, 1:], num_modes - 1)
        modes = np.concatenate([X[:, :1], cl.trajectories], axis=1)  # (A, 6, T, 2)
    else:
        r = float(parts[1]) if parts[0] == "nms" else 0.0
        end = X[:, :, -1]
        if parts[0] == "cls":  # radius per class: ped, cyc, vehicles
            cid = inputs["class_ids"].reshape(-1).numpy()
            rp, rc, rv = (float(x) for x in parts[1:4])
            radius = np.where(cid == 3, rp, np.where(cid == 4, rc, rv)).astype(float)
        elif "rel" in parts:  # radius relative to the z=0 travel at 4 s
            travel = np.linalg.norm(X[:, 0, -1] - X[:, 0, 0], axis=-1)
            radius = np.maximum(0.5, r * travel)
        else:
            radius = np.full(A, r)
        if "z0" in parts or parts[0] == "cls":
            order = np.argsort(-L[:, 1:], axis=1, kind="stable") + 1
            order = np.concatenate([np.zeros((A, 1), np.int64), order], axis=1)
        else:
            order = np.argsort(-L, axis=1, kind="stable")
        picks = nms_pick(end, order, radius, num_modes)
        modes = X[np.arange(A)[:, None], picks]
    # probabilities
    if "sel" in parts:
        mt = torch.from_numpy(modes.reshape(b, k, num_modes, steps, 2))
        lg = branch.scorer(branch.decoded(mt, last, frame), c)
        probs = torch.softmax(lg, -1).numpy().reshape(A, num_modes)
    else:  # aggregate each draw's softmax over all M onto its nearest mode (endpoints)
        p = np.exp(L - L.max(1, keepdims=True))
        p /= p.sum(1, keepdims=True)
        d = np.linalg.norm(X[:, :, None, -1] - modes[:, None, :, -1], axis=-1)  # (A, M, 6)
        near = np.argmin(d, axis=2)
        probs = np.zeros((A, num_modes))
        np.add.at(probs, (np.repeat(np.arange(A), mode_samples), near.reshape(-1)), p.reshape(-1))
        probs = np.maximum(probs, 1e-6)
        probs /= probs.sum(1, keepdims=True)
    order = np.argsort(-probs, axis=1, kind="stable")
    modes = np.take_along_axis(modes, order[..., None, None], axis=1)
    probs = np.take_along_axis(probs, order, axis=1)
    return samples, modes.reshape(b, k, num_modes, steps, 2).astype(np.float32), probs.reshape(b, k, num_modes).astype(np.float32)

M.SharedCrossModalModel.predict_modes = predict_modes
sys.exit(main(sys.argv[1:]))
