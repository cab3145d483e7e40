import numpy as np
from crossmodal_ros.core.types import AGENT_CLASSES

S = {v: dict(np.load(f"runs/s21/paths_v{v}val.npz")) for v in (2, 3, 4, 5)}
W = np.linspace(0, 1, 21)
H = [1, 4, 6, 9]


def fde(p, gt):
    return np.linalg.norm(p - gt, axis=-1)


for c in (0, 1, 3, 4):
    print("==", AGENT_CLASSES[c])
    for v, r in S.items():
        sel = r["cls"] == c
        top, kcv, gt, modes, pr = r["top"][sel], r["kcv"][sel], r["gt"][sel], r["modes"][sel], r["probs"][sel]
        mean = (pr[:, :, None, None] * modes).sum(1) / pr.sum(1)[:, None, None]

        def best(a, b):
            sc = [fde((1 - w) * a + w * b, gt).mean() for w in W]
            i = int(np.argmin(sc))
            return W[i], fde((1 - W[i]) * a + W[i] * b, gt).mean(0)

        wk, ek = best(top, kcv)
        wm, em = best(top, mean)
        wmk, emk = best(mean, kcv)

        def f(e):
            return " ".join(f"{x:.3f}" for x in e[H])

        print(f" v{v} top {f(fde(top, gt).mean(0))} | kcv {f(fde(kcv, gt).mean(0))} | mean {f(fde(mean, gt).mean(0))}")
        print(f"     top~kcv w={wk:.2f} {f(ek)} | top~mean w={wm:.2f} {f(em)} | mean~kcv w={wmk:.2f} {f(emk)}")
