"""Constant turn-rate and velocity baseline (``kalman_ctrv``): state (x, y, yaw, v, yaw_rate), EKF.

The standard vehicle model (e.g. Schubert et al. 2008): the agent moves at speed ``v`` along
its heading ``yaw``, which turns at ``yaw_rate``. Process noise: white-noise acceleration of
``v`` (spectral density ``q_a``, m^2/s^3, acting along the heading) and of ``yaw_rate``
(``q_w``, rad^2/s^3), discretised to first order over each gap. Positions only are measured.
Initialised exactly from the circle through the first three valid positions (two: a straight
line, zero turn rate; one: standing still). See ``core.kalman_filter`` for the loop.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.core.kalman_filter import filter_window, forecast
from crossmodal_ros.core.kalman_noise import CtrvNoiseByClass, noise_table

#: Below this turn rate (rad/s) the straight-line limit of the motion equations is used.
STRAIGHT_YAW_RATE = 1e-6


def chord_speed(chord_m: np.ndarray, yaw_rate: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
    """Speed that covers a chord of ``chord_m`` in ``dt_s`` while turning at ``yaw_rate``."""
    half = 0.5 * yaw_rate * dt_s
    safe = np.where(np.abs(half) > 1e-9, half, 1.0)
    arc_over_chord = np.where(np.abs(half) > 1e-9, safe / np.sin(safe), 1.0)
    return chord_m * arc_over_chord / np.maximum(dt_s, 1e-9)


class CtrvModel:
    """``MotionModel`` of the CTRV filter."""

    state_size = 5
    init_points = 3
    angle_indices: tuple[int, ...] = (2,)

    def init(self, xy: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        d1, d2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 1]
        g1, g2 = t_s[:, 1] - t_s[:, 0], t_s[:, 2] - t_s[:, 1]
        h1, h2 = np.arctan2(d1[:, 1], d1[:, 0]), np.arctan2(d2[:, 1], d2[:, 0])
        # chord i points along the heading at its middle: h2 - h1 = yaw_rate (g1 + g2) / 2
        yaw_rate = wrap_angle(h2 - h1) / np.maximum(0.5 * (g1 + g2), 1e-9)
        speed = chord_speed(np.linalg.norm(d2, axis=1), yaw_rate, g2)
        yaw = h2 + 0.5 * yaw_rate * g2
        return np.column_stack([xy[:, 2], yaw, speed, yaw_rate])

    def init_from_fewer(self, xy: np.ndarray, t_s: np.ndarray, count: np.ndarray) -> np.ndarray:
        two = count >= 2
        d = np.where(two[:, None], xy[:, 1] - xy[:, 0], 0.0)
        gap = np.maximum(t_s[:, 1] - t_s[:, 0], 1e-9)
        pos = np.where(two[:, None], xy[:, 1], xy[:, 0])
        yaw = np.arctan2(d[:, 1], d[:, 0])
        speed = np.where(two, np.linalg.norm(d, axis=1) / gap, 0.0)
        return np.column_stack([pos, yaw, speed, np.zeros(len(xy))])

    def propagate(self, x: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
        dt = np.broadcast_to(np.asarray(dt_s, dtype=np.float64), x.shape[:1])
        px, py, yaw, v, w = x.T
        turning = np.abs(w) > STRAIGHT_YAW_RATE
        w_safe = np.where(turning, w, 1.0)
        yaw1 = yaw + w * dt
        nx = np.where(turning, px + v / w_safe * (np.sin(yaw1) - np.sin(yaw)), px + v * np.cos(yaw) * dt)
        ny = np.where(turning, py + v / w_safe * (np.cos(yaw) - np.cos(yaw1)), py + v * np.sin(yaw) * dt)
        return np.column_stack([nx, ny, yaw1, v, w])

    def process_noise(self, x: np.ndarray, dt_s: np.ndarray, params: np.ndarray) -> np.ndarray:
        dt = np.broadcast_to(np.asarray(dt_s, dtype=np.float64), x.shape[:1])
        qa, qw = params[:, 0], params[:, 1]
        c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
        out = np.zeros((x.shape[0], 5, 5))
        # acceleration along the heading drives (x, y) and v
        g = np.stack([c, s], axis=1)
        out[:, :2, :2] = (qa * dt ** 3 / 3.0)[:, None, None] * g[:, :, None] * g[:, None, :]
        out[:, :2, 3] = out[:, 3, :2] = (qa * dt ** 2 / 2.0)[:, None] * g
        out[:, 3, 3] = qa * dt
        # yaw acceleration drives yaw and yaw_rate
        out[:, 2, 2] = qw * dt ** 3 / 3.0
        out[:, 2, 4] = out[:, 4, 2] = qw * dt ** 2 / 2.0
        out[:, 4, 4] = qw * dt
        return out


MODEL = CtrvModel()


def kalman_ctrv_forecast(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                         steps: int, noise: CtrvNoiseByClass) -> np.ndarray:
    """(A, 1, steps, 2) float32 forecast in the frame and unit of ``past_xy`` (A, T_obs, 2);
    step j is at ``(j + 1) dt_s`` after the window's last step (as ``constant_velocity_forecast``)."""
    meas_std, params = noise_table(noise, class_ids)
    state, _, last = filter_window(MODEL, past_xy, past_valid, dt_s, meas_std, params)
    return forecast(MODEL, state, last, np.asarray(past_xy).shape[1], dt_s, steps).astype(np.float32)
