"""Constant-velocity forecast: the honest baseline and the ``motion_only`` fallback."""

from __future__ import annotations

import numpy as np


def constant_velocity_forecast(past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float, steps: int) -> np.ndarray:
    """Extrapolate each agent from its last two valid observed positions.

    ``past_xy`` (K, T_obs, 2) in any metric or pixel frame, ``past_valid`` (K, T_obs) bool.
    Returns (K, 1, steps, 2): positions at dt_s, 2 dt_s, ... after the last observed step.
    Agents with one valid position stay where they are.
    """
    K, T, _ = past_xy.shape
    out = np.zeros((K, 1, steps, 2), dtype=np.float32)
    if K == 0:
        return out
    t_idx = np.arange(T)
    valid = past_valid.astype(bool)
    last = np.where(valid, t_idx, -1).max(axis=1)
    prev = np.where(valid & (t_idx[None, :] < last[:, None]), t_idx, -1).max(axis=1)
    rows = np.arange(K)
    last_c = np.clip(last, 0, T - 1)
    p_last = past_xy[rows, last_c]
    has_prev = prev >= 0
    prev_c = np.where(has_prev, prev, last_c)
    gap = np.maximum(last_c - prev_c, 1)
    velocity = np.where(has_prev[:, None], (p_last - past_xy[rows, prev_c]) / (gap[:, None] * dt_s), 0.0)
    # positions are anchored at the final observed step (the last index), not the last valid one
    lead = (T - 1 - last_c)[:, None, None] + np.arange(1, steps + 1)[None, :, None]
    out[:, 0] = p_last[:, None, :] + velocity[:, None, :] * lead * dt_s
    return out
