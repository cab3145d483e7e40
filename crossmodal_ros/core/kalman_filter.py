"""A batched extended Kalman filter over an observed window of positions (the Kalman baselines).

Both Kalman baselines (``kalman_cv``, ``kalman_ctrv``) share this loop; a ``MotionModel`` says
what the state is, how it is initialised from the first few valid observations, how it
propagates, and what process noise it gets. Measurements are positions only (metres, any
frame), so the same filter runs on the synthetic tracker, AV2 and ETH/UCY.

Procedure per agent (A agents filtered at once, numpy only):

1. Initialise exactly from the first ``model.init_points`` valid observations (two points give a
   constant velocity, three a circle); the initial covariance is the measurement noise pushed
   through the initialisation (numerical Jacobian), so no arbitrary prior pulls the estimate.
   Agents with fewer valid observations fall back to the model's ``init_from_fewer``.
2. At every later valid step: predict over the time since the previous valid step (process
   noise ``Q``), update with the position (noise ``r^2 I``).
3. The state at the last valid step is the estimate. A Rauch-Tung-Striebel smoother would return
   exactly this state at the last step (it only revises the earlier ones), so no smoother pass is
   run: the prediction is the same.

Because initialisation is exact and the motion models are exact for their own motion, a
noise-free track that follows the model gives zero innovations and is predicted exactly.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle

#: Relative step of the numerical Jacobians.
JACOBIAN_EPS = 1e-6


class MotionModel(Protocol):
    """State layout, initialisation, propagation and process noise of one motion model."""

    state_size: int
    init_points: int
    angle_indices: tuple[int, ...]  # state entries that are angles (rad)

    def init(self, xy: np.ndarray, t_s: np.ndarray) -> np.ndarray:
        """States (A, n) at ``t_s[:, -1]`` from ``init_points`` positions (A, P, 2) at times (A, P)."""

    def init_from_fewer(self, xy: np.ndarray, t_s: np.ndarray, count: np.ndarray) -> np.ndarray:
        """States (A, n) for agents with 1 <= ``count`` < ``init_points`` valid observations
        (``xy`` (A, P, 2) and ``t_s`` (A, P) hold them first, the rest is padding)."""

    def propagate(self, x: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
        """States (A, n) advanced by ``dt_s`` (A,) seconds."""

    def process_noise(self, x: np.ndarray, dt_s: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Q (A, n, n) over ``dt_s`` (A,) for per-agent noise ``params`` (A, p)."""


def propagation_jacobian(model: MotionModel, x: np.ndarray, dt_s: np.ndarray) -> np.ndarray:
    """d propagate / d x (A, n, n): the model's own ``jacobian`` when it has one (a linear model's
    is constant), else central differences."""
    own = getattr(model, "jacobian", None)
    if own is not None:
        return own(x, dt_s)
    return numerical_jacobian(lambda s: model.propagate(s, dt_s), x, model.angle_indices)


def init_jacobian(model: MotionModel, xy: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """d init / d (the ``init_points`` positions, flattened x0, y0, x1, ...) (A, n, 2P): the
    model's own ``init_jacobian`` when it has one (a linear initialisation's, exact, without the
    differences' 4P calls of ``init``), else central differences."""
    own = getattr(model, "init_jacobian", None)
    if own is not None:
        return own(xy, t_s)
    p = xy.shape[1]
    return numerical_jacobian(lambda m: model.init(m.reshape(-1, p, 2), t_s), xy.reshape(len(xy), -1),
                              model.angle_indices)


def numerical_jacobian(fn, x: np.ndarray, angle_outputs: tuple[int, ...] = ()) -> np.ndarray:
    """d fn(x) / dx for batched ``x`` (A, m) -> (A, n, m), central differences; differences of the
    outputs listed in ``angle_outputs`` are wrapped to [-pi, pi) (a heading near +-pi)."""
    x = np.asarray(x, dtype=np.float64)
    cols = []
    for j in range(x.shape[1]):
        h = JACOBIAN_EPS * np.maximum(1.0, np.abs(x[:, j]))
        xp, xm = x.copy(), x.copy()
        xp[:, j] += h
        xm[:, j] -= h
        diff = fn(xp) - fn(xm)
        for k in angle_outputs:
            diff[:, k] = wrap_angle(diff[:, k])
        cols.append(diff / (2.0 * h)[:, None])
    return np.stack(cols, axis=-1)


def valid_step_indices(valid: np.ndarray) -> np.ndarray:
    """(A, T) bool -> (A, T) int: the valid step indices of each agent first, in order, -1 after."""
    valid = np.asarray(valid, dtype=bool)
    t = valid.shape[1]
    key = np.where(valid, np.arange(t)[None, :], t + np.arange(t)[None, :])
    order = np.argsort(key, axis=1, kind="stable")
    return np.where(np.take_along_axis(valid, order, axis=1), order, -1)


def filter_window(model: MotionModel, past_xy: np.ndarray, past_valid: np.ndarray, dt_s: float,
                  meas_std: np.ndarray, noise_params: np.ndarray, innovations: dict | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filter each agent's observed positions (see the module docstring).

    ``past_xy`` (A, T, 2) positions at steps ``dt_s`` apart, ``past_valid`` (A, T) bool,
    ``meas_std`` (A,) position noise std (same unit as ``past_xy``), ``noise_params`` (A, p)
    process-noise parameters of ``model``. Returns ``(state (A, n), covariance (A, n, n),
    last_valid_step (A,))``; agents without any valid step have NaN states and step -1.
    ``innovations``, when given, receives per agent the sum of the normalised innovation squares
    ``nu^T S^-1 nu`` (``"nis"`` (A,)) and the number of updates (``"updates"`` (A,)), for the
    maximum-likelihood noise scale (``tools/fit_kalman.py``).
    """
    xy = np.asarray(past_xy, dtype=np.float64)
    valid = np.asarray(past_valid, dtype=bool) & np.isfinite(xy).all(-1)
    a, t_obs, _ = xy.shape
    n, p = model.state_size, model.init_points
    meas_var = np.asarray(meas_std, dtype=np.float64) ** 2
    params = np.asarray(noise_params, dtype=np.float64).reshape(a, -1)
    idx = valid_step_indices(valid)
    count = valid.sum(axis=1)
    x = np.full((a, n), np.nan)
    cov = np.full((a, n, n), np.nan)
    last = np.where(count > 0, idx[np.arange(a), np.maximum(count - 1, 0)], -1)

    take = np.maximum(idx[:, :p], 0)
    init_xy = np.take_along_axis(xy, take[:, :, None], axis=1)  # (A, P, 2)
    init_t = take * dt_s
    full = count >= p
    if full.any():
        sel = np.flatnonzero(full)
        x[sel] = model.init(init_xy[sel], init_t[sel])
        jac = init_jacobian(model, init_xy[sel], init_t[sel])  # (S, n, 2P)
        cov[sel] = meas_var[sel, None, None] * np.einsum("sij,skj->sik", jac, jac)
    few = (count > 0) & ~full
    if few.any():
        sel = np.flatnonzero(few)
        x[sel] = model.init_from_fewer(init_xy[sel], init_t[sel], count[sel])
        cov[sel] = 0.0
    if innovations is not None:
        innovations["nis"], innovations["updates"] = np.zeros(a), np.zeros(a, np.int64)
    if not full.any():
        return x, cov, last

    h = np.zeros((2, n))
    h[0, 0] = h[1, 1] = 1.0
    prev = np.where(full, idx[np.arange(a), p - 1], -1)
    for step in range(t_obs):
        upd = np.flatnonzero(full & valid[:, step] & (step > prev))
        if upd.size == 0:
            continue
        gap_s = (step - prev[upd]) * dt_s
        xs = x[upd]
        f = propagation_jacobian(model, xs, gap_s)
        xs = model.propagate(xs, gap_s)
        ps = np.einsum("aij,ajk,alk->ail", f, cov[upd], f) + model.process_noise(xs, gap_s, params[upd])
        innov = xy[upd, step] - xs[:, :2]
        s_mat = ps[:, :2, :2] + meas_var[upd, None, None] * np.eye(2)
        s_inv = np.linalg.inv(s_mat)
        gain = np.einsum("aij,ajk->aik", ps[:, :, :2], s_inv)  # (U, n, 2)
        if innovations is not None:
            innovations["nis"][upd] += np.einsum("ai,aij,aj->a", innov, s_inv, innov)
            innovations["updates"][upd] += 1
        x[upd] = xs + np.einsum("aij,aj->ai", gain, innov)
        ikh = np.eye(n)[None] - gain @ h
        ps = np.einsum("aij,ajk->aik", ikh, ps)
        cov[upd] = 0.5 * (ps + np.swapaxes(ps, 1, 2))
        prev[upd] = step
    return x, cov, last


def forecast(model: MotionModel, state: np.ndarray, last_valid_step: np.ndarray, observed_steps: int,
             dt_s: float, steps: int) -> np.ndarray:
    """Positions (A, 1, steps, 2) at ``(j + 1) dt_s`` after the window's last step, propagated from
    each agent's state at its last valid step; NaN for agents without one."""
    a = state.shape[0]
    out = np.full((a, 1, steps, 2), np.nan)
    ok = last_valid_step >= 0
    if not ok.any():
        return out
    lead_s = (observed_steps - 1 - last_valid_step[ok]) * dt_s
    ahead_s = lead_s[:, None] + dt_s * np.arange(1, steps + 1)[None, :]  # (A_ok, steps)
    x = np.repeat(state[ok], steps, axis=0)  # one propagate call for every agent and step
    out[ok, 0] = model.propagate(x, ahead_s.reshape(-1))[:, :2].reshape(-1, steps, 2)
    return out
