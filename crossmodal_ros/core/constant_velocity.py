"""Constant-velocity baseline (paper Tables 2-3 "Const-Vel"), pure numpy.

Also the node's ``motion_only`` fallback when no trajectory-only model is loaded.
"""

from __future__ import annotations

import numpy as np


def constant_velocity_forecast(past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float, steps: int) -> np.ndarray:
    """Extrapolate from the last two valid observed positions.

    ``past_xy`` (K, T_obs, 2) in any units (metres or pixels), ``past_valid`` (K, T_obs) bool,
    observations ``dt_s`` apart, the last one at step T_obs - 1. Returns (K, 1, steps, 2)
    float32: future step i (0-based) is at time (i + 1) * dt_s after the last observed step.
    The velocity uses the actual time between the two valid positions; an agent with one
    valid step stays where it was; an agent with none gets NaN.
    """
    past_xy = np.asarray(past_xy, dtype=np.float64)
    valid = np.asarray(past_valid, dtype=bool)
    k, t_obs, _ = past_xy.shape
    out = np.full((k, 1, steps, 2), np.nan, dtype=np.float64)
    steps_idx = np.arange(t_obs)
    for_time = (np.arange(steps) + 1) * dt_s
    any_valid = valid.any(axis=1)
    # index of the last and second-to-last valid step (-1 when absent)
    last = np.where(any_valid, t_obs - 1 - np.argmax(valid[:, ::-1], axis=1), -1)
    masked = valid & (steps_idx[None, :] < last[:, None])
    has_prev = masked.any(axis=1)
    prev = np.where(has_prev, t_obs - 1 - np.argmax(masked[:, ::-1], axis=1), -1)
    rows = np.arange(k)
    x_last = past_xy[rows, np.maximum(last, 0)]
    x_prev = past_xy[rows, np.maximum(prev, 0)]
    gap_s = np.maximum(last - prev, 1) * dt_s
    vel = np.where(has_prev[:, None], (x_last - x_prev) / gap_s[:, None], 0.0)
    lead_s = (t_obs - 1 - last) * dt_s  # time from the last valid step to the window's last step
    times = lead_s[:, None] + for_time[None, :]  # (K, steps)
    pred = x_last[:, None, :] + vel[:, None, :] * times[:, :, None]
    out[any_valid, 0] = pred[any_valid]
    return out.astype(np.float32)
