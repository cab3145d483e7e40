import numpy as np
from crossmodal_ros.core.types import AGENT_CLASSES

S = {v: dict(np.load(f"runs/s21/paths_v{v}val.npz")) for v in (2, 3, 4, 5)}
H = [1, 4, 6, 9]
G = np.round(np.linspace(0, 1, 11), 2)
TW = {3: 0.4, 4: 0.5}


def fde(p, gt):
    return np.linalg.norm(p - gt, axis=-1)


for c in (0, 1, 2, 3, 4):
    print("==", AGENT_CLASSES[c])
    for v, r in S.items():
        sel = r["cls"] == c
        top, kcv, gt, z0, hd = r["top"][sel], r["kcv"][sel], r["gt"][sel], r["z0"][sel], r["handed"][sel]
        w = TW.get(c, 0.0)
        pub = np.where(hd[:, None, None], top, (1 - w) * top + w * kcv)  # shipped
        best = None
        for a in G:  # toward z0 (on the not-handed-off), then toward filter as shipped
            for b in G:
                if a + b > 1:
                    continue
                p = np.where(hd[:, None, None], top, (1 - a - b) * top + a * z0 + b * kcv)
                e = fde(p, gt).mean()
                if best is None or e < best[0]:
                    best = (e, a, b, fde(p, gt).mean(0))

        def f(e):
            return " ".join(f"{x:.3f}" for x in e[H])

        print(
            f" v{v} shipped {f(fde(pub, gt).mean(0))} z0 {f(fde(z0, gt).mean(0))} | best a(z0)={best[1]} b(kcv)={best[2]} {f(best[3])}"
        )
