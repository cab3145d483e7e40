"""Constant-velocity Kalman baseline (``kalman_cv``): state (x, y, vx, vy), white-noise acceleration.

Process noise over a gap ``dt`` for acceleration spectral density ``q`` (m^2/s^3), per axis:
``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]`` (continuous white-noise acceleration, Bar-Shalom et al.
§6.2.2). Initialised from the first two valid positions (exact velocity); agents with one valid
position stay where they were. The loop is ``core.kalman_filter``'s, specialised to two decoupled
axes in :func:`filter_window_cv`.

``kalman_cv_adaptive`` is the same filter with each agent's measurement std estimated from its own
observed history (``history_meas_std_m``) instead of the class's fitted value: a clean track
(annotations, a good tracker) is then not smoothed as if it carried the simulator's 0.15 m noise,
which makes the fixed-noise filter lag (it loses to constant velocity on Argoverse 2).
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.kalman_noise import CvNoiseByClass, class_rows, noise_table
from crossmodal_ros.core.second_differences import observed_triples, second_differences


#: Smallest measurement std (m) the adaptive filter assumes. A parked agent's annotated track in
#: Argoverse 2 jitters 0.011-0.025 m per step^2 (``metrics.history_jitter``), about 0.005 m of noise;
#: the floor keeps the filter from trusting three second differences completely.
ADAPTIVE_MEAS_FLOOR_M = 0.02
#: Fewest fully observed triples (three consecutive valid steps) an estimate needs; fewer keep the
#: class's fitted value.
ADAPTIVE_MIN_TRIPLES = 2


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


def filter_window_cv(past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float, meas_std: np.ndarray,
                     accel_psd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``core.kalman_filter.filter_window`` for :class:`ConstantVelocityModel`, specialised.

    The same filter with the same inputs and outputs (``(state (A, 4), last_valid_step (A,))``; the
    covariance is not returned). Under isotropic noise the 4x4 covariance stays two equal 2x2
    blocks, one per axis, and the filter never couples x and y. So this runs one 2x2 covariance
    per agent, in closed form, with no Jacobians and no matrix inverse: 0.41 ms against 1.12 ms
    for 32 agents, in every cycle (the model's prior, the handoff). It equals the generic loop to
    rounding; a test checks that."""
    xy = np.asarray(past_xy, dtype=np.float64)
    valid = np.asarray(past_valid, dtype=bool) & np.isfinite(xy).all(-1)
    a, t_obs, _ = xy.shape
    r2 = np.asarray(meas_std, dtype=np.float64) ** 2
    q = np.broadcast_to(np.asarray(accel_psd, dtype=np.float64).reshape(-1), (a,))
    count = valid.sum(axis=1)
    steps = np.arange(t_obs)
    first = np.where(count > 0, np.argmax(valid, axis=1), -1)
    second = np.argmax(valid & (steps[None, :] > first[:, None]), axis=1)
    last = np.where(count > 0, t_obs - 1 - np.argmax(valid[:, ::-1], axis=1), -1)
    rows = np.arange(a)
    pos = np.full((a, 2), np.nan)
    vel = np.full((a, 2), np.nan)
    one = count == 1
    pos[one], vel[one] = xy[rows[one], first[one]], 0.0
    full = count >= 2
    p00 = p01 = p11 = np.zeros(a)
    if full.any():
        gap = np.where(full, (second - first) * dt_s, 1.0)
        pos[full] = xy[rows[full], second[full]]
        vel[full] = (xy[rows[full], second[full]] - xy[rows[full], first[full]]) / gap[full, None]
        p00, p01, p11 = r2.copy(), r2 / gap, 2.0 * r2 / gap ** 2
        prev = np.where(full, second, -1)
        for step in range(t_obs):
            upd = full & valid[:, step] & (step > prev)
            if not upd.any():
                continue
            dt = np.where(upd, (step - prev) * dt_s, 0.0)
            # predict: F P F^T + Q, F = [[1, dt], [0, 1]], Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]
            a00 = p00 + 2.0 * dt * p01 + dt ** 2 * p11 + q * dt ** 3 / 3.0
            a01 = p01 + dt * p11 + q * dt ** 2 / 2.0
            a11 = p11 + q * dt
            pred = pos + vel * dt[:, None]
            s_inv = 1.0 / (a00 + r2)
            k0, k1 = a00 * s_inv, a01 * s_inv
            innov = np.where(upd[:, None], xy[:, step] - pred, 0.0)
            pos = np.where(upd[:, None], pred + k0[:, None] * innov, pos)
            vel = np.where(upd[:, None], vel + k1[:, None] * innov, vel)
            p00 = np.where(upd, a00 - k0 * a00, p00)
            p01 = np.where(upd, a01 - k0 * a01, p01)
            p11 = np.where(upd, a11 - k1 * a01, p11)
            prev = np.where(upd, step, prev)
    return np.concatenate([pos, vel], axis=1), last


def history_meas_std_m(past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float, accel_psd_m2ps3: np.ndarray,
                       cap_m: np.ndarray, floor_m: float = ADAPTIVE_MEAS_FLOOR_M,
                       min_triples: int = ADAPTIVE_MIN_TRIPLES) -> np.ndarray:
    """(A,) measurement std (m) of each agent's observed positions ``past_xy`` (A, T, 2), metres.

    Under white position noise ``s`` and white-noise acceleration of density ``q`` (m^2/s^3), the
    second difference ``p[t+1] - 2 p[t] + p[t-1]`` over steps ``dt_s`` apart has, per axis, variance
    ``6 s^2 + (2/3) q dt_s^3``. So ``s`` is estimated from the mean square over the fully observed
    triples and both axes, clipped to ``[floor_m, cap_m]`` (``cap_m`` (A,): the class's fitted value,
    which agents with fewer than ``min_triples`` triples keep). Manoeuvres count as noise here: the
    estimate is capped, never raised above the fitted value."""
    cap = np.asarray(cap_m, dtype=np.float64)
    second = second_differences(past_xy)
    ok = observed_triples(past_valid)
    count = ok.sum(axis=1)
    mean_square = np.where(ok[..., None], second ** 2, 0.0).sum(axis=(1, 2)) / np.maximum(2 * count, 1)
    noise_var = (mean_square - (2.0 / 3.0) * np.asarray(accel_psd_m2ps3, np.float64) * dt_s ** 3) / 6.0
    estimate = np.sqrt(np.clip(noise_var, floor_m ** 2, cap ** 2))
    return np.where(count >= min_triples, estimate, cap)


def cv_paths(past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float, steps: int, meas_std: np.ndarray,
             accel_psd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filter each agent (:func:`filter_window_cv`, per-agent noise (A,)) and extrapolate at constant
    velocity from its last valid step: ``(future (A, steps, 2), state (A, 4), last_valid_step (A,))``;
    step j of the future is at ``(j + 1) dt_s`` after the window's last step; NaN for agents without a
    valid step."""
    state, last = filter_window_cv(past_xy, past_valid, dt_s, meas_std, accel_psd)
    ahead_s = (np.asarray(past_xy).shape[1] - 1 - last)[:, None] * dt_s + dt_s * np.arange(1, steps + 1)[None, :]
    return state[:, None, :2] + state[:, None, 2:4] * ahead_s[..., None], state, last


def kalman_cv_forecast(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                       steps: int, noise: CvNoiseByClass, adaptive_floor_m: float = 0.0) -> np.ndarray:
    """(A, 1, steps, 2) float32 forecast in the frame and unit of ``past_xy`` (A, T_obs, 2);
    step j is at ``(j + 1) dt_s`` after the window's last step (as ``constant_velocity_forecast``).
    ``adaptive_floor_m`` > 0: each agent's measurement std from its history (``history_meas_std_m``
    with that floor; ``kalman_cv_adaptive`` uses ``ADAPTIVE_MEAS_FLOOR_M``), at most the class's."""
    meas_std, params = noise_table(noise, class_ids)
    if adaptive_floor_m > 0:
        meas_std = history_meas_std_m(past_xy, past_valid, dt_s, params[:, 0], meas_std, adaptive_floor_m)
    future, _, _ = cv_paths(past_xy, past_valid, dt_s, steps, meas_std, params[:, 0])
    return future[:, None].astype(np.float32)


def kalman_cv_state(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                    noise: CvNoiseByClass) -> tuple[np.ndarray, np.ndarray]:
    """Filtered ``(position (A, 2), velocity (A, 2))`` at the window's last step (NaN without a
    valid step), in the frame and unit of ``past_xy`` (per second)."""
    meas_std, params = noise_table(noise, class_ids)
    state, last = filter_window_cv(past_xy, past_valid, dt_s, meas_std, params[:, 0])
    lead_s = (np.asarray(past_xy).shape[1] - 1 - last) * dt_s
    state = np.where((last >= 0)[:, None], MODEL.propagate(np.nan_to_num(state), lead_s), np.nan)
    return state[:, :2], state[:, 2:4]


def kalman_cv_prior(past_xy: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float, steps: int,
                    meas_std_by_class: np.ndarray, accel_psd_by_class: np.ndarray,
                    adaptive_floor_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The Kalman CV forecast as a learned model's prior: ``(positions (A, steps, 2), velocity
    (A, 2) per second at the window's last step)``, both 0 for agents without a valid step.
    Noise per class as arrays in ``AGENT_CLASSES`` order (a checkpoint carries them); other ids get
    ``unknown``'s. ``adaptive_floor_m`` > 0: each agent's measurement std from its history
    (``history_meas_std_m`` with that floor), at most the class's."""
    ids = class_rows(class_ids)
    meas_std, accel_psd = meas_std_by_class[ids], accel_psd_by_class[ids]
    if adaptive_floor_m > 0:
        meas_std = history_meas_std_m(past_xy, past_valid, dt_s, accel_psd, meas_std, adaptive_floor_m)
    future, state, last = cv_paths(past_xy, past_valid, dt_s, steps, meas_std, accel_psd)
    return np.nan_to_num(future), np.where((last >= 0)[:, None], np.nan_to_num(state[:, 2:4]), 0.0)
