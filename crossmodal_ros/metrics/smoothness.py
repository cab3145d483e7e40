"""Smoothness of trajectories: how much a forecast jerks, beside the true futures' values.

For a trajectory of T positions ``p_1 .. p_T`` (one per prediction step, metres):

- ``second_difference_m_per_step2``: the mean over steps of ``|| p_{t+1} - 2 p_t + p_{t-1} ||``
  (m/step^2; divide by dt^2 for m/s^2), steps 2 .. T-1;
- ``heading_change_rad_per_step``: the mean over steps of the absolute wrapped change of the step
  direction ``atan2(p_{t+1} - p_t)``; steps shorter than ``MIN_STEP_M`` have no direction
  and are left out (a standing agent has no heading to change).

Only the predicted steps enter (not the jump from the last observed position), so a method
and the ground truth are measured on the same footing.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.core.second_differences import second_differences

#: Shortest step (m) whose direction counts for the heading change.
MIN_STEP_M = 0.05
SMOOTHNESS_KEYS = ("second_difference_m_per_step2", "heading_change_rad_per_step")


def second_differences_m(p: np.ndarray) -> np.ndarray:
    """``p`` (..., T, 2) positions (m) -> (..., T - 2) ``|| p_{t+1} - 2 p_t + p_{t-1} ||`` (m/step^2)."""
    return np.linalg.norm(second_differences(p), axis=-1)


def smoothness(traj: np.ndarray, min_step_m: float = MIN_STEP_M) -> dict[str, np.ndarray]:
    """``traj`` (..., T, 2) -> per-trajectory means (...,) of both measures (NaN where undefined:
    fewer than 3 positions, or fewer than two steps longer than ``min_step_m``)."""
    p = np.asarray(traj, dtype=np.float64)
    second = second_differences_m(p)
    with np.errstate(invalid="ignore"):
        second_mean = second.mean(axis=-1) if second.shape[-1] else np.full(p.shape[:-2], np.nan)
    step = np.diff(p, axis=-2)
    length = np.linalg.norm(step, axis=-1)
    heading = np.arctan2(step[..., 1], step[..., 0])
    turn = np.abs(wrap_angle(np.diff(heading, axis=-1)))
    ok = (length[..., 1:] > min_step_m) & (length[..., :-1] > min_step_m)
    count = ok.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        turn_mean = np.where(count > 0, np.where(ok, turn, 0.0).sum(axis=-1) / np.maximum(count, 1), np.nan)
    return {"second_difference_m_per_step2": second_mean, "heading_change_rad_per_step": turn_mean}
