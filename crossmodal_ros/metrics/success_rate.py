"""Success rate (paper §4.1): the fraction of predictions whose final displacement error
(FDE at 4 s) is strictly below a threshold epsilon."""

from __future__ import annotations

import numpy as np

#: Thresholds reported in tables, in the view's units (metres for bev).
SR_THRESHOLDS_M: tuple[float, ...] = (1.0, 1.5, 2.0)


def success_rate(fde: np.ndarray, epsilon: float) -> float:
    """Fraction of ``fde`` (K,) < ``epsilon``; NaN for no samples."""
    fde = np.asarray(fde, dtype=np.float64)
    if fde.size == 0:
        return float("nan")
    return float(np.mean(fde < epsilon))


def success_rate_curve(fde: np.ndarray, eps_max: float = 5.0, num: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """(epsilons (num,), success rates (num,)) for epsilon in [0, eps_max]."""
    eps = np.linspace(0.0, eps_max, num)
    fde = np.asarray(fde, dtype=np.float64)
    if fde.size == 0:
        return eps, np.full(num, np.nan)
    return eps, (fde[None, :] < eps[:, None]).mean(axis=1)
