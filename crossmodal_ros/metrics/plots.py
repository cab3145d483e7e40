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


def plot_fde_per_horizon(results: dict, view: str, path: str | Path, block_styles: dict[str, str] | None = None,
                         unit: str = "m") -> Path:
    """One panel per class ("all" first): FDE against the horizon for every method, N = 1 solid and
    the K-mode minFDE dashed (``block_styles`` maps block -> line style). Writes ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = block_styles or {"N=1": "-", "K=6": "--"}
    methods = [m for m in results if not m.startswith("_") and isinstance(results[m], dict)]
    classes: list[str] = []
    for m in methods:
        for c in ((results[m].get("N=1") or {}).get(view) or {}).get("per_class", {"all": None}):
            if c not in classes:
                classes.append(c)
    cols = min(3, max(1, len(classes)))
    rows = (len(classes) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), dpi=100, squeeze=False)
    colours = {m: f"C{i}" for i, m in enumerate(methods)}
    for ax, c in zip(axes.flat, classes):
        count = None
        for m in methods:
            for block, style in styles.items():
                cell = ((results[m].get(block) or {}).get(view) or {})
                cell = cell.get("per_class", {}).get(c) if "per_class" in cell else (cell if c == "all" else None)
                if not cell or not cell.get("count"):
                    continue
                hs = list(cell["minFDE"])
                vals = [cell["minFDE"][h] for h in hs]
                if any(v is None for v in vals):
                    continue
                ax.plot([float(h.rstrip("s")) for h in hs], vals, style, color=colours[m], label=f"{m} {block}")
                count = cell["count"]
        ax.set_title(f"{c} ({count} agents)" if count else c, fontsize=9)
        ax.set_xlabel("horizon (s)")
        ax.set_ylabel(f"FDE ({unit})")
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(classes):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=7)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
