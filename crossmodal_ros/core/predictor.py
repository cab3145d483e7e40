"""The predictor interface: ``step(window, branch) -> Predictions``, pure, time from stamps only.

Backends produce trajectories in the window frame (ego frame at the first observed step);
``to_output_frame`` moves them to the window's odometry frame for publishing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial
from typing import Protocol

import numpy as np

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.geometry import transform_points_2d
from crossmodal_ros.core.kalman_ctrv import kalman_ctrv_forecast
from crossmodal_ros.core.kalman_cv import ADAPTIVE_MEAS_FLOOR_M, kalman_cv_forecast
from crossmodal_ros.core.kalman_noise import KalmanNoiseConfig, load_kalman_noise
from crossmodal_ros.core.types import Predictions, Window

CONSTANT_VELOCITY = "constant_velocity"
KALMAN_CV = "kalman_cv"
KALMAN_CTRV = "kalman_ctrv"
KALMAN_CV_ADAPTIVE = "kalman_cv_adaptive"


class Predictor(Protocol):
    """Anything that turns a window into predictions for the requested branch."""

    def backend_name(self, branch: str) -> str:
        """What serves ``branch`` (reported in diagnostics every cycle)."""

    def step(self, window: Window, branch: str) -> Predictions:
        """Predictions for every agent of ``window`` in the window's odometry frame."""


def to_output_frame(trajectories_in_window: np.ndarray, window: Window) -> np.ndarray:
    """(K, N, T, 2) window-frame metres -> the window's odometry frame."""
    if trajectories_in_window.size == 0:
        return trajectories_in_window.astype(np.float32)
    return transform_points_2d(window.T_odom_from_window, trajectories_in_window).astype(np.float32)


def current_positions(window: Window) -> np.ndarray:
    """(K, 2) last observed agent positions in the window's odometry frame."""
    return transform_points_2d(window.T_odom_from_window, window.agents.past_xy_m[:, -1]).astype(np.float32)


class KinematicPredictor:
    """A single-trajectory kinematic baseline served on every branch: ``forecast(past_xy (A, T, 2),
    past_valid (A, T), class_ids (A,), dt_s, steps) -> (A, 1, steps, 2)`` in the window frame."""

    def __init__(self, name: str, forecast: Callable[..., np.ndarray], predicted_steps: int = 10):
        self.name = name
        self.forecast = forecast
        self.predicted_steps = predicted_steps

    def backend_name(self, branch: str) -> str:
        return self.name

    def step(self, window: Window, branch: str) -> Predictions:
        t0 = time.perf_counter()
        a = window.agents
        traj = self.forecast(a.past_xy_m, a.past_valid, a.class_ids, window.dt_s, self.predicted_steps)
        out = to_output_frame(traj, window)
        return Predictions(
            stamp_ns=window.stamp_ns, frame_id=window.odom_frame_id, track_ids=a.track_ids,
            class_ids=a.class_ids, trajectories=out, scores=np.ones((a.num_agents, 1), np.float32),
            branch=branch, backend=self.name, dt_s=window.dt_s,
            current_xy=current_positions(window),
            stage_ms={"network": (time.perf_counter() - t0) * 1e3},
        )


class ConstantVelocityPredictor(KinematicPredictor):
    """Constant velocity from the last two valid observed positions, for every branch."""

    def __init__(self, predicted_steps: int = 10):
        super().__init__(CONSTANT_VELOCITY, constant_velocity_baseline, predicted_steps)


def constant_velocity_baseline(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                               steps: int) -> np.ndarray:
    """``constant_velocity_forecast`` with the baselines' signature (the class is not used)."""
    return constant_velocity_forecast(past_xy, past_valid, dt_s, steps)


def baseline_forecasts(noise: KalmanNoiseConfig | None = None) -> dict[str, Callable[..., np.ndarray]]:
    """Name -> forecast function ``(past_xy, past_valid, class_ids, dt_s, steps) -> (A, 1, steps, 2)``
    of every kinematic baseline, the Kalman ones with ``noise`` (default: the shipped file)."""
    noise = noise if noise is not None else load_kalman_noise()
    return {
        CONSTANT_VELOCITY: constant_velocity_baseline,
        KALMAN_CV: partial(_cv, noise=noise.kalman_cv),
        KALMAN_CTRV: partial(_ctrv, noise=noise.kalman_ctrv),
        KALMAN_CV_ADAPTIVE: partial(_cv, noise=noise.kalman_cv, adaptive_floor_m=ADAPTIVE_MEAS_FLOOR_M),
    }


def _cv(past_xy, past_valid, class_ids, dt_s, steps, noise, adaptive_floor_m=0.0):
    return kalman_cv_forecast(past_xy, past_valid, class_ids, dt_s, steps, noise, adaptive_floor_m)


def _ctrv(past_xy, past_valid, class_ids, dt_s, steps, noise):
    return kalman_ctrv_forecast(past_xy, past_valid, class_ids, dt_s, steps, noise)


#: Names ``model.checkpoint`` may give instead of a checkpoint path.
BASELINE_PREDICTORS: tuple[str, ...] = (CONSTANT_VELOCITY, KALMAN_CV, KALMAN_CTRV, KALMAN_CV_ADAPTIVE)


def baseline_predictor(name: str, predicted_steps: int = 10, noise: KalmanNoiseConfig | None = None) -> Predictor:
    """The kinematic baseline ``name`` (one of ``BASELINE_PREDICTORS``) as a ``Predictor``."""
    if name == CONSTANT_VELOCITY:
        return ConstantVelocityPredictor(predicted_steps)
    forecasts = baseline_forecasts(noise)
    if name not in forecasts:
        raise KeyError(f"unknown baseline '{name}'; known: {list(BASELINE_PREDICTORS)}")
    return KinematicPredictor(name, forecasts[name], predicted_steps)
