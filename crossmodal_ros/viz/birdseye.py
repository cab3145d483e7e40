"""Bird's-eye PNG of one cycle: LiDAR points, past tracks, predicted modes and true futures (odom)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from crossmodal_ros.core.markers import probability_alpha


def plot_birdseye(path: Path, panels: list[dict], extent_m: float = 45.0) -> Path:
    """One subplot per panel. A panel has ``title``, ``ego_xy`` (2,), optional ``points_xy``
    (N, 2), ``past`` {track: (T, 2)}, ``predicted`` {track: (K, T, 2)}, ``truth`` {track: (T, 2)},
    optional ``probabilities`` {track: (K,)} (the modes are then drawn with alpha and width by
    probability, as the markers; probability-0 modes left out); all in the odometry frame, metres."""
    fig, axes = plt.subplots(1, len(panels), figsize=(7 * len(panels), 7), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        ex, ey = panel["ego_xy"]
        pts = panel.get("points_xy")
        if pts is not None and len(pts):
            ax.scatter(pts[:, 0], pts[:, 1], s=0.3, c="0.6", alpha=0.5, linewidths=0, label="LiDAR points")
        first = True
        probs = panel.get("probabilities") or {}
        for tid, modes in panel.get("predicted", {}).items():
            p = probs.get(tid)
            for n, mode in enumerate(modes):
                if p is not None and p[n] <= 0:
                    continue
                alpha = probability_alpha(p[n]) if p is not None else max(0.15, 0.9 - 0.04 * n)
                lw = 0.6 + 2.4 * np.sqrt(p[n]) if p is not None else 1.0
                ax.plot(mode[:, 0], mode[:, 1], "-", color="tab:red", lw=lw, alpha=alpha,
                        label=("predicted modes (alpha, width = probability)" if p is not None else "predicted")
                        if first else None)
                first = False
        for i, (tid, past) in enumerate(panel.get("past", {}).items()):
            ax.plot(past[:, 0], past[:, 1], "-o", color="tab:blue", ms=2, lw=1.5, label="past (tracks)" if i == 0 else None)
        for i, (tid, fut) in enumerate(panel.get("truth", {}).items()):
            ax.plot(fut[:, 0], fut[:, 1], "--", color="tab:green", lw=1.5, label="true future" if i == 0 else None)
        ax.plot([ex], [ey], marker="s", color="k", ms=8, label="ego")
        ax.set_xlim(ex - extent_m, ex + extent_m)
        ax.set_ylim(ey - extent_m, ey + extent_m)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m, odom)")
        ax.set_ylabel("y (m, odom)")
        ax.set_title(panel["title"])
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
