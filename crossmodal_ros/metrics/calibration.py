"""Calibration of the published mode probabilities (issue: "K modes with real probabilities").

Per agent: K modes with probabilities (``core.modes``), the true future. The *best* mode is the
one whose endpoint at 4 s is closest to the truth (minFDE's choice, as Argoverse 2's
brier-minFDE). Measured here:

- ``top1``: how often the most probable mode is the best one (beside the chance rate
  1 / number of published modes);
- brier-minFDE_K = minFDE + (1 - p_best)^2 with the model's probabilities against the same modes
  with uniform probabilities over the published (probability > 0) modes; the relative
  improvement carries a recording-level bootstrap interval (``scipy.stats.bootstrap``);
- a reliability table: every published mode is a (predicted probability, was-it-the-best) pair;
  per probability bin the mean prediction and the observed frequency, and each bin's share of
  the modes (the issue's target: within 0.1 of the diagonal in every bin holding >= 5 %);
- ``fit_temperature``: the temperature on the cluster mass (``core.modes.probabilities_from_mass``)
  that minimises the mean (1 - p_best)^2 (= the brier part of brier-minFDE) on validation data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.modes import probabilities_from_mass
from crossmodal_ros.metrics.forecasting import forecasting_errors

#: Temperatures tried by ``fit_temperature`` (log-spaced, 1 included).
TEMPERATURE_GRID = np.round(np.geomspace(0.25, 4.0, 41), 4)
RELIABILITY_BINS = np.linspace(0.0, 1.0, 11)


@dataclass
class ModeSet:
    """Rows of agents: ``modes`` (A, K, T, 2), ``mass`` (A, K) cluster shares, ``gt`` (A, T, 2),
    ``recording`` (A,) names for the bootstrap, ``class_ids`` (A,)."""

    modes: np.ndarray
    mass: np.ndarray
    gt: np.ndarray
    recording: np.ndarray
    class_ids: np.ndarray

    @property
    def published(self) -> np.ndarray:
        """(A, K) modes that would be published (probability > 0, finite)."""
        return (self.mass > 0) & np.isfinite(self.modes).all(axis=(2, 3))


def _best_and_fde(ms: ModeSet, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    modes = np.where(ms.published[:, :, None, None], ms.modes, np.nan)
    uniform = ms.published / np.maximum(ms.published.sum(axis=1, keepdims=True), 1)
    e = forecasting_errors(modes, uniform, ms.gt, dt_s)
    return e["best"][:, -1], e["minFDE"][:, -1]


def brier_part(probs: np.ndarray, best: np.ndarray) -> np.ndarray:
    """(1 - p_best)^2 per agent."""
    return (1.0 - probs[np.arange(len(best)), best]) ** 2


def fit_temperature(ms: ModeSet, dt_s: float, grid: np.ndarray = TEMPERATURE_GRID,
                    objective: str = "brier_minFDE") -> tuple[float, dict]:
    """The grid temperature that minimises ``objective`` on ``ms``: ``brier_minFDE`` = the mean
    (1 - p_best)^2 (the metric's own term; not a proper scoring rule, it rewards over-confidence),
    or ``nll`` = the mean -log p_best (proper: a calibrated model keeps T = 1). Returns it and
    {temperature: mean} for the record."""
    best, _ = _best_and_fde(ms, dt_s)
    rows = np.arange(len(best))

    def score(t: float) -> float:
        p = probabilities_from_mass(ms.mass, t)
        if objective == "nll":
            return float(-np.log(np.maximum(p[rows, best], 1e-12)).mean())
        return float(brier_part(p, best).mean())

    scores = {float(t): score(float(t)) for t in grid}
    t_best = min(scores, key=lambda t: (scores[t], abs(np.log(t))))
    return t_best, scores


def reliability(probs: np.ndarray, published: np.ndarray, best: np.ndarray,
                bins: np.ndarray = RELIABILITY_BINS) -> list[dict]:
    """Per probability bin: mean predicted probability, observed frequency of being the best mode,
    the number of modes and their share, and |observed - predicted|."""
    A, K = probs.shape
    is_best = np.zeros((A, K), bool)
    is_best[np.arange(A), best] = True
    p = probs[published]
    hit = is_best[published]
    idx = np.clip(np.digitize(p, bins[1:-1], right=True), 0, len(bins) - 2)
    out = []
    for b in range(len(bins) - 1):
        sel = idx == b
        n = int(sel.sum())
        row = {"bin": [float(bins[b]), float(bins[b + 1])], "count": n, "share": n / max(len(p), 1)}
        if n:
            row.update(predicted=float(p[sel].mean()), observed=float(hit[sel].mean()))
            row["gap"] = abs(row["observed"] - row["predicted"])
        out.append(row)
    return out


def bootstrap_improvement(model: np.ndarray, uniform: np.ndarray, recording: np.ndarray, seed: int = 0,
                          n_resamples: int = 2000) -> tuple[float, float, float]:
    """Relative improvement 1 - sum(model) / sum(uniform) of per-agent brier-minFDE, and its 95 %
    recording-level bootstrap interval (recordings resampled with replacement)."""
    from scipy.stats import bootstrap

    names, inv = np.unique(recording.astype(str), return_inverse=True)
    s_model = np.bincount(inv, weights=model, minlength=len(names))
    s_uniform = np.bincount(inv, weights=uniform, minlength=len(names))
    point = 1.0 - s_model.sum() / s_uniform.sum()
    if len(names) < 2:
        return float(point), float("nan"), float("nan")

    def stat(i):
        i = np.asarray(i, dtype=int)
        return 1.0 - s_model[i].sum() / s_uniform[i].sum()

    res = bootstrap((np.arange(len(names)),), stat, vectorized=False, n_resamples=n_resamples, method="percentile",
                    random_state=np.random.default_rng(seed))
    return float(point), float(res.confidence_interval.low), float(res.confidence_interval.high)


def calibration_report(ms: ModeSet, dt_s: float, temperature: float = 1.0) -> dict:
    """Every figure of the module docstring for the probabilities at ``temperature``."""
    best, min_fde = _best_and_fde(ms, dt_s)
    pub = ms.published
    probs = np.where(pub, probabilities_from_mass(ms.mass, temperature), 0.0)
    probs = probs / np.maximum(probs.sum(axis=1, keepdims=True), 1e-12)
    uniform = pub / np.maximum(pub.sum(axis=1, keepdims=True), 1)
    b_model = min_fde + brier_part(probs, best)
    b_uniform = min_fde + brier_part(uniform, best)
    point, lo, hi = bootstrap_improvement(b_model, b_uniform, ms.recording)
    top = np.argmax(probs, axis=1)
    rel = reliability(probs, pub, best)
    big = [r for r in rel if r["share"] >= 0.05 and r["count"]]
    return {
        "agents": len(best), "recordings": len(np.unique(ms.recording.astype(str))),
        "temperature": float(temperature),
        "published_modes_mean": float(pub.sum(axis=1).mean()),
        "top1_is_best": float((top == best).mean()),
        "top1_chance": float((1.0 / np.maximum(pub.sum(axis=1), 1)).mean()),
        "mean_top_probability": float(probs.max(axis=1).mean()),
        "minFDE": float(min_fde.mean()),
        "brier_minFDE": float(b_model.mean()),
        "brier_minFDE_uniform": float(b_uniform.mean()),
        "brier_improvement": point, "brier_improvement_ci95": [lo, hi],
        "reliability": rel,
        "max_gap_bins_over_5pct": max((r["gap"] for r in big), default=float("nan")),
        "ece": float(sum(r["share"] * r["gap"] for r in rel if r["count"])),
    }


def plot_reliability(path, reports: dict[str, dict], title: str) -> str:
    """Reliability diagram(s): observed frequency of being the best mode against the predicted
    probability, per bin (marker size = the bin's share of the modes), the diagonal and +-0.1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    ax.plot([0, 1], [0, 1], color="black", lw=1)
    ax.fill_between([0, 1], [-0.1, 0.9], [0.1, 1.1], color="grey", alpha=0.15, label="diagonal +- 0.1")
    for (name, rep), colour in zip(reports.items(), ("tab:blue", "tab:orange", "tab:green", "tab:red")):
        rows = [r for r in rep["reliability"] if r["count"]]
        x = [r["predicted"] for r in rows]
        y = [r["observed"] for r in rows]
        ax.plot(x, y, "-", color=colour, lw=1.2)
        ax.scatter(x, y, s=[30 + 600 * r["share"] for r in rows], color=colour, alpha=0.8,
                   label=f"{name} (ECE {rep['ece']:.3f})")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("predicted mode probability")
    ax.set_ylabel("observed frequency of being the best mode (FDE @ 4 s)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)
