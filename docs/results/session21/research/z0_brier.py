import numpy as np
from crossmodal_ros.core.types import AGENT_CLASSES

S = {v: dict(np.load(f"runs/s21/paths_v{v}val.npz")) for v in (2, 3, 4, 5)}
TW = {3: 0.4, 4: 0.5}
AZ = {0: 0.8, 1: 0.7, 2: 0.9, 3: 0.3, 4: 0.5}  # toward z0, from z0_study (pooled-ish)


def brier(modes, probs, gt):
    e = np.linalg.norm(modes[:, :, -1] - gt[:, None, -1], axis=-1)
    i = e.argmin(1)
    return e[np.arange(len(e)), i] + (1 - probs[np.arange(len(e)), i]) ** 2


for v, r in S.items():
    line = []
    for c in (0, 1, 2, 3, 4):
        sel = r["cls"] == c
        top, kcv, gt, z0, hd, modes, pr = (r[k][sel] for k in ("top", "kcv", "gt", "z0", "handed", "modes", "probs"))
        w = TW.get(c, 0.0)
        a = AZ[c]
        b = min(w, 1 - a)
        ship = modes.copy()
        ship[:, 0] = np.where(hd[:, None, None], top, (1 - w) * top + w * kcv)
        new = modes.copy()
        new[:, 0] = np.where(hd[:, None, None], top, (1 - a - b) * top + a * z0 + b * kcv)
        line.append(f"{AGENT_CLASSES[c]} {brier(ship, pr, gt).mean():.3f}->{brier(new, pr, gt).mean():.3f}")
    print(v, " | ".join(line))
