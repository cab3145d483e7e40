"""ADE / FDE at 1, 2, 3, 4 s with linear interpolation between prediction steps, and the
best-of-N selection of the paper (min ADE at 4 s).

Future step i (0-based) is at time (i + 1) * dt after the last observation; at dt = 0.4 s,
1 s lies between steps 1 and 2 (0.8 s and 1.2 s, "steps 2 and 3" counted from 1).
Positions (prediction and ground truth) are interpolated linearly at the horizon time.

- FDE@t = || y_hat(t) - y(t) ||
- ADE@t = mean of the errors at every prediction step with time < t and the (interpolated)
  error at t. At 2 s and 4 s this is the plain mean over steps 1..5 / 1..10.
"""

from __future__ import annotations

import numpy as np

HORIZONS_S: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0)


def horizon_label(t_s: float) -> str:
    """1.0 -> "1s"."""
    return f"{t_s:g}s"


def interpolate_at(traj: np.ndarray, dt_s: float, t_s: float) -> np.ndarray:
    """Position at time ``t_s`` of (..., T, 2) trajectories whose step i is at (i + 1) dt."""
    x = t_s / dt_s - 1.0  # fractional step index
    t = traj.shape[-2]
    if x < -1e-9 or x > t - 1 + 1e-9:
        raise ValueError(f"horizon {t_s} s outside the predicted steps ({dt_s} .. {t * dt_s} s)")
    lo = int(np.clip(np.floor(x + 1e-9), 0, t - 1))
    hi = min(lo + 1, t - 1)
    w = float(np.clip(x - lo, 0.0, 1.0))
    return (1.0 - w) * traj[..., lo, :] + w * traj[..., hi, :]


def displacement_errors(pred: np.ndarray, gt: np.ndarray, dt_s: float,
                        horizons_s: tuple[float, ...] = HORIZONS_S) -> tuple[np.ndarray, np.ndarray]:
    """``pred`` (K, N, T, 2), ``gt`` (K, T, 2) -> (ADE, FDE) each (K, N, H)."""
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)[:, None]
    step_err = np.linalg.norm(pred - gt, axis=-1)  # (K, N, T)
    step_times = (np.arange(pred.shape[-2]) + 1) * dt_s
    ade, fde = [], []
    for t_s in horizons_s:
        end_err = np.linalg.norm(interpolate_at(pred, dt_s, t_s) - interpolate_at(gt, dt_s, t_s), axis=-1)
        before = step_times < t_s - 1e-9
        total = step_err[..., before].sum(-1) + end_err
        ade.append(total / (before.sum() + 1))
        fde.append(end_err)
    return np.stack(ade, -1), np.stack(fde, -1)


def best_of_n(ade: np.ndarray, fde: np.ndarray, select_horizon: int = -1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per agent, the sample with the smallest ADE at ``horizons[select_horizon]`` (4 s).
    (K, N, H) -> (minADE (K, H), minFDE (K, H) of that sample, chosen index (K,))."""
    idx = np.argmin(ade[:, :, select_horizon], axis=1)
    rows = np.arange(ade.shape[0])
    return ade[rows, idx], fde[rows, idx], idx
