"""Constant-velocity Kalman baseline (``kalman_cv``): state (x, y, vx, vy), white-noise acceleration.

Process noise over a gap ``dt`` for acceleration spectral density ``q`` (m^2/s^3), per axis:
``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]`` (continuous white-noise acceleration, Bar-Shalom et al.
§6.2.2). Initialised from the first two valid positions (exact velocity); agents with one valid
position stay where they were. See ``core.kalman_filter`` for the loop.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.kalman_filter import filter_window, forecast
from crossmodal_ros.core.kalman_noise import CvNoiseByClass, class_rows, noise_table


class ConstantVelocityModel:
    """``MotionModel`` of the constant-velocity filter."""

    state_size = 4
    init_points = 2
    angle_indices: tuple[int, ...] = ()

    def init(self, xy: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        gap = np.maximum(t_s[:, 1] - t_s[:, 0], 1e-9)
        vel = (xy[:, 1] - xy[:, 0]) / gap[:, None]
        return np.concatenate([xy[:, 1], vel], axis=1)

    def init_jacobian(self, xy: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """d init / d (x0, y0, x1, y1) (A, 4, 4): position = the second point, velocity = the
        difference over the gap (linear, exact)."""
        inv_gap = 1.0 / np.maximum(t_s[:, 1] - t_s[:, 0], 1e-9)
        out = np.zeros((xy.shape[0], 4, 4))
        out[:, 0, 2] = out[:, 1, 3] = 1.0
        out[:, 2, 2] = out[:, 3, 3] = inv_gap
        out[:, 2, 0] = out[:, 3, 1] = -inv_gap
        return out

    def init_from_fewer(self, xy: np.ndarray, t_s: np.ndarray, count: np.ndarray) -> np.ndarray:
        return np.concatenate([xy[:, 0], np.zeros_like(xy[:, 0])], axis=1)

    def propagate(self, x: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
        dt = np.broadcast_to(np.asarray(dt_s, dtype=np.float64), x.shape[:1])[:, None]
        return np.concatenate([x[:, :2] + x[:, 2:4] * dt, x[:, 2:4]], axis=1)

    def jacobian(self, x: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
        """d propagate / d x (A, 4, 4): [[I, dt I], [0, I]] (linear, exact)."""
        dt = np.broadcast_to(np.asarray(dt_s, dtype=np.float64), x.shape[:1])
        out = np.broadcast_to(np.eye(4), (x.shape[0], 4, 4)).copy()
        out[:, 0, 2] = out[:, 1, 3] = dt
        return out

    def process_noise(self, x: np.ndarray, dt_s: np.ndarray, params: np.ndarray) -> np.ndarray:
        dt = np.broadcast_to(np.asarray(dt_s, dtype=np.float64), x.shape[:1])
        q = params[:, 0]
        out = np.zeros((x.shape[0], 4, 4))
        for i in range(2):
            out[:, i, i] = q * dt ** 3 / 3.0
            out[:, i, i + 2] = out[:, i + 2, i] = q * dt ** 2 / 2.0
            out[:, i + 2, i + 2] = q * dt
        return out


MODEL = ConstantVelocityModel()


def kalman_cv_forecast(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                       steps: int, noise: CvNoiseByClass) -> np.ndarray:
    """(A, 1, steps, 2) float32 forecast in the frame and unit of ``past_xy`` (A, T_obs, 2);
    step j is at ``(j + 1) dt_s`` after the window's last step (as ``constant_velocity_forecast``)."""
    meas_std, params = noise_table(noise, class_ids)
    state, _, last = filter_window(MODEL, past_xy, past_valid, dt_s, meas_std, params)
    return forecast(MODEL, state, last, np.asarray(past_xy).shape[1], dt_s, steps).astype(np.float32)


def kalman_cv_state(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                    noise: CvNoiseByClass) -> tuple[np.ndarray, np.ndarray]:
    """Filtered ``(position (A, 2), velocity (A, 2))`` at the window's last step (NaN without a
    valid step), in the frame and unit of ``past_xy`` (per second)."""
    meas_std, params = noise_table(noise, class_ids)
    state, _, last = filter_window(MODEL, past_xy, past_valid, dt_s, meas_std, params)
    lead_s = (np.asarray(past_xy).shape[1] - 1 - last) * dt_s
    state = np.where((last >= 0)[:, None], MODEL.propagate(np.nan_to_num(state), lead_s), np.nan)
    return state[:, :2], state[:, 2:4]


def kalman_cv_prior(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float, steps: int,
                    meas_std_by_class: np.ndarray, accel_psd_by_class: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Kalman CV forecast as a learned model's prior: ``(positions (A, steps, 2), velocity
    (A, 2) per second at the window's last step)``, both 0 for agents without a valid step.
    Noise per class as arrays in ``AGENT_CLASSES`` order (a checkpoint carries them); other ids get
    ``unknown``'s."""
    ids = class_rows(class_ids)
    state, _, last = filter_window(MODEL, past_xy, past_valid, dt_s, meas_std_by_class[ids],
                                   accel_psd_by_class[ids, None])
    future = forecast(MODEL, state, last, np.asarray(past_xy).shape[1], dt_s, steps)[:, 0]
    return np.nan_to_num(future), np.where((last >= 0)[:, None], np.nan_to_num(state[:, 2:4]), 0.0)
