"""The predictor interface: ``step(window, branch) -> Predictions``, pure, time from stamps only.

Backends produce trajectories in the window frame (ego frame at the first observed step);
``to_output_frame`` moves them to the window's odometry frame for publishing.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.geometry import transform_points_2d
from crossmodal_ros.core.types import Predictions, Window

CONSTANT_VELOCITY = "constant_velocity"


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


class ConstantVelocityPredictor:
    """Constant velocity from the last two valid observed positions, for every branch."""

    def __init__(self, predicted_steps: int = 10):
        self.predicted_steps = predicted_steps

    def backend_name(self, branch: str) -> str:
        return CONSTANT_VELOCITY

    def step(self, window: Window, branch: str) -> Predictions:
        t0 = time.perf_counter()
        a = window.agents
        traj = constant_velocity_forecast(a.past_xy_m, a.past_valid, window.dt_s, self.predicted_steps)
        out = to_output_frame(traj, window)
        return Predictions(
            stamp_ns=window.stamp_ns, frame_id=window.odom_frame_id, track_ids=a.track_ids,
            class_ids=a.class_ids, trajectories=out, scores=np.ones((a.num_agents, 1), np.float32),
            branch=branch, backend=CONSTANT_VELOCITY, dt_s=window.dt_s,
            current_xy=current_positions(window),
            stage_ms={"network": (time.perf_counter() - t0) * 1e3},
        )
