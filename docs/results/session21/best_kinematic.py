"""Target 1 on every synthetic test split: the published top mode against the best kinematic
baseline per class and horizon (the lowest mean of constant_velocity, kalman_cv and kalman_ctrv
on that split), minFDE with a recording-level bootstrap interval (``crossmodal-compare``).

    python docs/results/session21/best_kinematic.py OUT_DIR METHOD > TABLE.md

Reads ``OUT_DIR/<split>_<METHOD>.json`` (``docs/results/session21/test_splits.sh``)."""

import json
import sys
from pathlib import Path

from crossmodal_ros.tools.compare import compare

SPLITS = ("test_v2", "test_v3", "test_v4", "test_v5", "fresh_v2", "fresh_v3", "fresh_v5")
KINEMATIC = ("constant_velocity", "kalman_cv", "kalman_ctrv")
CLASSES = ("all", "car", "truck", "bus", "pedestrian", "cyclist")
HORIZONS = ("1s", "2s", "3s", "4s")


def main(out_dir: str, method: str) -> None:
    print(f"# `{method}`'s most probable mode against the best kinematic baseline, every synthetic test split\n\n"
          "minFDE at the horizon (m), model − best kinematic [95 % bootstrap interval over recordings]; best = "
          "per split, class and horizon the lowest of constant_velocity, kalman_cv, kalman_ctrv. "
          f"`python docs/results/session21/best_kinematic.py {out_dir} {method}`.\n")
    print(f"| split | class | {' | '.join(HORIZONS)} |\n|---|---|" + "---|" * len(HORIZONS))
    behind = []
    for split in SPLITS:
        path = Path(out_dir) / f"{split}_{method}.json"
        d = json.loads(path.read_text())
        cells = {c: [] for c in CLASSES}
        for h in HORIZONS:
            best = {c: min(KINEMATIC, key=lambda m: d[m]["N=1"]["bev"]["per_class"][c]["minFDE"][h]) for c in CLASSES}
            results = {m: compare(str(path), str(path), method, m, "minFDE", h, "top", "N=1", by_class=True)
                       for m in set(best.values())}
            for c in CLASSES:
                g = results[best[c]]["groups"][c]
                cells[c].append(f"{g['difference']:+.3f} [{g['ci_low']:+.3f}, {g['ci_high']:+.3f}] vs {best[c]}")
                if g["difference"] >= 0 or g["ci_high"] >= 0:
                    behind.append(f"{split} {c} {h}: {cells[c][-1]}")
        for c in CLASSES:
            print(f"| {split} | {c} | " + " | ".join(cells[c]) + " |")
    print("\nNot ahead beyond the noise (difference >= 0 or interval reaching zero):\n")
    print("\n".join(f"- {b}" for b in behind) or "- none")


if __name__ == "__main__":
    main(*sys.argv[1:3])
