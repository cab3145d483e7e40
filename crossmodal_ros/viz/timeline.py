"""Branch and cycle-latency timeline PNG of a run."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from crossmodal_ros.core.types import BRANCHES


def plot_timeline(path: Path, t_s: np.ndarray, branches: list[str], latency_ms: np.ndarray,
                  mutes: list[tuple[float, float]], title: str) -> Path:
    """Top: active branch per cycle, muted LiDAR spans shaded. Bottom: cycle latency (ms)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 5), sharex=True, gridspec_kw={"height_ratios": [1, 1.3]})
    level = {b: i for i, b in enumerate(reversed(BRANCHES))}
    ax1.step(t_s, [level.get(b, -1) for b in branches], where="post", color="tab:purple")
    ax1.set_yticks(list(level.values()), list(level.keys()))
    ax1.set_ylim(-0.5, len(level) - 0.5)
    for a, b in mutes:
        for ax in (ax1, ax2):
            ax.axvspan(a, b, color="tab:orange", alpha=0.2, label="LiDAR muted" if ax is ax1 else None)
    ax1.set_title(title)
    if mutes:
        ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(t_s, latency_ms, ".", ms=3, color="tab:blue")
    ax2.set_ylabel("cycle latency (ms)")
    ax2.set_xlabel("time from recording start (s)")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
