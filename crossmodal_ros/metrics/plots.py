"""Success-rate curves as PNG (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_success_rate_curves(curves: dict[str, tuple[np.ndarray, np.ndarray]], path: str | Path,
                             unit: str = "m", title: str = "") -> Path:
    """``curves``: label -> (epsilons, success rates). Writes ``path`` and returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4), dpi=100)
    for label, (eps, rate) in curves.items():
        ax.plot(eps, rate, label=label)
    ax.set_xlabel(f"threshold epsilon ({unit})")
    ax.set_ylabel("success rate (FDE@4s < epsilon)")
    ax.set_ylim(0.0, 1.0)
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
