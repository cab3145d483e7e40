"""Along- and cross-track parts of predicted positions, on the axes of a constant-velocity path.

A real car's error at 4 s can come from its speed (along the track) or from a turn or drift that
did not happen (across it). The axes are those of the constant-velocity forecast of the same row:
``x`` along its velocity, ``y`` 90° to the left, origin at the last observed position (the
forecast's first step minus one step of its velocity). Rows whose forecast moves less than
``min_step_m`` per step have no heading and get NaN.
"""

from __future__ import annotations

import numpy as np


def track_axes(cv_path_xy_m: np.ndarray, min_step_m: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(origin (A, 2) m, along (A, 2), left (A, 2))`` unit axes of the constant-velocity paths
    ``cv_path_xy_m`` (A, T, 2) (T >= 2, any planar frame); NaN rows where a step is shorter than
    ``min_step_m``."""
    cv = np.asarray(cv_path_xy_m, np.float64)
    step = cv[:, 1] - cv[:, 0]
    norm = np.linalg.norm(step, axis=1, keepdims=True)
    along = np.where(norm >= min_step_m, step / np.maximum(norm, 1e-12), np.nan)
    left = np.stack([-along[:, 1], along[:, 0]], axis=1)
    return cv[:, 0] - step, along, left


def along_cross_m(path_xy_m: np.ndarray, cv_path_xy_m: np.ndarray, min_step_m: float = 1e-3
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(along (A, T), cross (A, T))`` metres of ``path_xy_m`` (A, T, 2) from the last observed
    position, on the axes of :func:`track_axes` (cross > 0: to the left of the track)."""
    origin, along, left = track_axes(cv_path_xy_m, min_step_m)
    rel = np.asarray(path_xy_m, np.float64) - origin[:, None]
    return (rel * along[:, None]).sum(-1), (rel * left[:, None]).sum(-1)


def heading_change_deg(path_xy_m: np.ndarray, cv_path_xy_m: np.ndarray, min_step_m: float = 1e-3) -> np.ndarray:
    """(A,) absolute angle (degrees, 0-180) between the last step of ``path_xy_m`` (A, T, 2) and the
    constant-velocity heading."""
    _, along, left = track_axes(cv_path_xy_m, min_step_m)
    last = np.asarray(path_xy_m, np.float64)
    last = last[:, -1] - last[:, -2]
    return np.degrees(np.abs(np.arctan2((last * left).sum(-1), (last * along).sum(-1))))
