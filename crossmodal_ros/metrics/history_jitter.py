"""How noisy an agent's observed track is: the input side of "at which tracker noise does a method win".

The jitter of a history of positions ``p_1 .. p_T`` (metres, one per observed step, any fixed
frame) is the mean over steps of ``|| p_{t+1} - 2 p_t + p_{t-1} ||`` (m per step^2), the measure
``second_difference_m_per_step2`` that ``metrics.smoothness`` reports for forecasts. For a
standing or steadily moving agent it is the tracker's noise alone: white position noise of
standard deviation ``s`` per axis gives ``s * sqrt(6) * sqrt(pi / 2)`` (about 3.07 s). A parked
agent's track in the Argoverse 2 annotations measures 0.011-0.025 m per 0.4 s step, corpus v2's
simulated tracker (0.15 m) 0.46 m.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.second_differences import observed_triples
from crossmodal_ros.metrics.smoothness import second_differences_m

#: Bin edges (m per step^2) of ``jitter_bin_labels``: annotation-clean, a good tracker, corpus v2's.
JITTER_BIN_EDGES_M = (0.0, 0.05, 0.1, 0.2, 0.35, np.inf)


def history_jitter_m(past_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """``past_m`` (..., T, 2) observed positions (m), ``valid`` (..., T) -> (...,) jitter (m per
    step^2): the mean over the second differences whose three steps are all observed (a missed
    detection leaves its neighbours' out, not the whole track); NaN where there is none."""
    second = second_differences_m(past_m)
    ok = observed_triples(valid)
    count = ok.sum(axis=-1)
    with np.errstate(invalid="ignore"):
        return np.where(count > 0, np.where(ok, second, 0.0).sum(axis=-1) / np.maximum(count, 1), np.nan)


def jitter_bin_labels(jitter_m: np.ndarray, edges_m=JITTER_BIN_EDGES_M) -> np.ndarray:
    """(A,) label of each value's bin, ``"[lo, hi)"`` in metres; ``""`` for NaN."""
    jitter_m = np.asarray(jitter_m, dtype=np.float64)
    names = bin_names(edges_m)
    idx = np.digitize(np.where(np.isfinite(jitter_m), jitter_m, -1.0), edges_m[1:-1])
    return np.where(np.isfinite(jitter_m), np.asarray(names, dtype=object)[idx], "")


def bin_names(edges_m=JITTER_BIN_EDGES_M) -> list[str]:
    """The labels ``jitter_bin_labels`` gives, in order."""
    return [f"[{lo:g}, {hi:g})" if np.isfinite(hi) else f">= {lo:g}" for lo, hi in zip(edges_m[:-1], edges_m[1:])]
