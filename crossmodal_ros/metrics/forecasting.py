"""Argoverse 2 motion-forecasting metrics on K published modes with probabilities.

For each agent, horizon ``t`` and K modes (``core.modes.select_modes``; a single-trajectory
baseline is K = 1 with probability 1):

- the *best* mode is the one with the smallest endpoint error at ``t`` (AV2 picks by FDE);
- ``minFDE_K@t`` = its endpoint error; ``minADE_K@t`` = its average error up to ``t``
  (``displacement.displacement_errors``: every step before ``t`` and the interpolated one at ``t``);
- ``MR@t`` (miss rate) = share of agents with ``minFDE_K@t`` > ``MISS_THRESHOLD_M`` (2 m);
- ``brier-minFDE_K@t`` = ``minFDE_K@t + (1 - p_best)^2`` (AV2's official ranking metric).

Errors use the same interpolation between prediction steps as the paper's metrics.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.metrics.displacement import HORIZONS_S, displacement_errors

#: AV2 miss threshold on the endpoint error (m).
MISS_THRESHOLD_M = 2.0
#: Number of published modes scored (AV2 and the node's default).
K_MODES = 6


def forecasting_errors(modes: np.ndarray, probabilities: np.ndarray, gt: np.ndarray, dt_s: float,
                       horizons_s: tuple[float, ...] = HORIZONS_S,
                       miss_threshold: float = MISS_THRESHOLD_M) -> dict[str, np.ndarray]:
    """``modes`` (A, K, T, 2), ``probabilities`` (A, K), ``gt`` (A, T, 2) -> per-agent arrays, each
    (A, H): ``minADE``, ``minFDE``, ``miss`` (0/1), ``brier_minFDE``; and ``best`` (A, H) the
    chosen mode index."""
    ade, fde = displacement_errors(modes, gt, dt_s, horizons_s)  # (A, K, H)
    a = ade.shape[0]
    if a == 0:
        empty = np.zeros((0, len(horizons_s)))
        return {"minADE": empty, "minFDE": empty, "miss": empty, "brier_minFDE": empty,
                "best": empty.astype(np.int64)}
    fde_for_choice = np.where(np.isfinite(fde), fde, np.inf)
    best = np.argmin(fde_for_choice, axis=1)  # (A, H)
    rows = np.arange(a)[:, None]
    cols = np.arange(len(horizons_s))[None, :]
    min_fde = fde[rows, best, cols]
    min_ade = ade[rows, best, cols]
    p_best = np.asarray(probabilities, dtype=np.float64)[rows, best]
    return {"minADE": min_ade, "minFDE": min_fde, "miss": (min_fde > miss_threshold).astype(np.float64),
            "brier_minFDE": min_fde + (1.0 - p_best) ** 2, "best": best}
