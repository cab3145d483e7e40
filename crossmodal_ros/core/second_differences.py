"""Second differences of a track: the roughness measure shared by forecast smoothness
(``metrics.smoothness``), observed-track jitter (``metrics.history_jitter``) and the adaptive
Kalman filter's noise estimate (``core.kalman_cv.history_meas_std_m``).

For positions ``p_1 .. p_T`` one step apart, the second difference at ``t`` is
``p_{t+1} - 2 p_t + p_{t-1}`` (metres per step^2); it is only defined where all three steps
were observed.
"""

from __future__ import annotations

import numpy as np


def second_differences(p: np.ndarray) -> np.ndarray:
    """``p`` (..., T, 2) positions (m) -> (..., T - 2, 2) second differences (m/step^2)."""
    p = np.asarray(p, dtype=np.float64)
    return p[..., 2:, :] - 2.0 * p[..., 1:-1, :] + p[..., :-2, :]


def observed_triples(valid: np.ndarray) -> np.ndarray:
    """``valid`` (..., T) -> (..., T - 2) bool: the second difference at each step has all three of
    its steps observed."""
    v = np.asarray(valid, bool)
    return v[..., 2:] & v[..., 1:-1] & v[..., :-2]
