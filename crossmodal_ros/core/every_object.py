"""Every tracked object in every output: the model for the nearest, kinematics for the rest.

``EveryObjectPredictor`` wraps the node's predictor. Per cycle:

- agents of a class switched off in ``predict.classes`` get a stationary path (probability 1);
- of the others, the ``max_agents`` nearest to the ego run the wrapped predictor (the model);
  the rest get the kinematic predictor (``predict.kinematic``: constant velocity, kalman_cv,
  kalman_ctrv or kalman_cv_adaptive, ``core.predictor``);
- an agent observed at one step only, whose tracker sends a velocity (Autoware TrackedObjects
  does), is extrapolated with that velocity instead of being held still (a single position
  carries no motion; the model and constant velocity would keep it in place).

Kinematic and stationary agents have one mode of probability 1; their other mode slots repeat
that path with probability 0 (consumers skip probability-0 modes). ``Predictions.kinematic``
marks them (the node's diagnostics count them); ``stage_ms["kinematic"]`` is the time spent here
beyond the wrapped predictor.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from crossmodal_ros.core.predictor import Predictor, current_positions, to_output_frame
from crossmodal_ros.core.types import CLASS_ID, Predictions, Window
from crossmodal_ros.core.windows import nearest_neighbors


def subset_window(window: Window, idx: np.ndarray) -> Window:
    """The window with only the agents ``idx`` (neighbours recomputed among them)."""
    a = window.agents
    m = a.neighbor_idx.shape[1] if a.neighbor_idx.ndim == 2 else 0
    agents = dataclasses.replace(
        a, track_ids=a.track_ids[idx], class_ids=a.class_ids[idx], past_xy_m=a.past_xy_m[idx],
        past_yaw_rad=a.past_yaw_rad[idx], past_valid=a.past_valid[idx], extent_m=a.extent_m[idx], z_m=a.z_m[idx],
        neighbor_idx=nearest_neighbors(a.past_xy_m[idx, -1], m),
        velocity_mps=None if a.velocity_mps is None else a.velocity_mps[idx])
    return dataclasses.replace(window, agents=agents)


def class_ids_of(names) -> frozenset:
    """Class ids of the class names in ``names`` (unknown names raise ``KeyError``)."""
    return frozenset(CLASS_ID[str(n)] for n in names)


class EveryObjectPredictor:
    """``inner`` for the ``max_agents`` nearest agents of the ``enabled_classes`` (class ids),
    ``kinematic`` for the other enabled ones, stationary for the rest (see the module docstring)."""

    def __init__(self, inner: Predictor, kinematic: Predictor, max_agents: int, enabled_classes: frozenset):
        self.inner, self.kinematic = inner, kinematic
        self.max_agents = int(max_agents)
        self.enabled_classes = frozenset(int(c) for c in enabled_classes)

    def backend_name(self, branch: str) -> str:
        return self.inner.backend_name(branch)

    def step(self, window: Window, branch: str) -> Predictions:
        a = window.agents
        A = a.num_agents
        enabled = np.isin(a.class_ids, np.fromiter(self.enabled_classes, np.int64, len(self.enabled_classes)))
        dist = np.linalg.norm(a.past_xy_m[:, -1] - window.ego_xyyaw_in_window[-1, :2], axis=1) if A else np.zeros(0)
        cand = np.nonzero(enabled)[0]
        by_dist = cand[np.argsort(dist[cand], kind="stable")]
        model_idx = np.sort(by_dist[: self.max_agents])
        kin_idx = np.sort(by_dist[self.max_agents:])
        still_idx = np.nonzero(~enabled)[0]
        seen_once = a.past_valid.sum(axis=1) == 1 if A else np.zeros(0, bool)
        has_vel = np.all(np.isfinite(a.velocity_mps), axis=1) if a.velocity_mps is not None and A \
            else np.zeros(A, bool)
        twist_idx = np.nonzero(seen_once & has_vel & enabled)[0]
        if model_idx.size == A and twist_idx.size == 0:
            return self.inner.step(window, branch)  # the common case: nothing to merge
        main = self.inner.step(subset_window(window, model_idx) if model_idx.size < A else window, branch)
        t0 = time.perf_counter()
        rows = model_idx if model_idx.size < A else np.arange(A)
        K = max(main.num_modes, 1)
        T = int(np.asarray(main.trajectories).shape[2]) if main.num_agents else \
            int(getattr(self.kinematic, "predicted_steps", 10))
        traj = np.full((A, K, T, 2), np.nan, np.float32)
        probs = np.zeros((A, K), np.float32)
        kinematic = np.zeros(A, bool)
        if main.num_agents:
            traj[rows] = np.asarray(main.trajectories).reshape(main.num_agents, -1, T, 2)[:, :K]
            probs[rows] = np.asarray(main.probabilities).reshape(main.num_agents, -1)[:, :K]
        frontal = None
        if main.frontal_px is not None:
            frontal = np.full((A, K, T, 2), np.nan, np.float32)
            frontal[rows] = main.frontal_px

        def spread(mask: np.ndarray | None) -> np.ndarray | None:  # the model's (n,) mask on all A agents
            if mask is None:
                return None
            out = np.zeros(A, bool)
            out[rows] = mask
            return out

        handed_off, moved, motion_only = spread(main.handed_off), spread(main.moved_toward_filter), spread(main.motion_only)
        samples = None
        if main.samples is not None:
            samples = np.repeat(traj[:, :1], main.samples.shape[1], axis=1)
            samples[rows] = main.samples

        def put(idx: np.ndarray, one_path: np.ndarray) -> None:  # one path (n, T, 2) per agent
            traj[idx] = one_path[:, None]
            probs[idx] = 0.0
            probs[idx, 0] = 1.0
            kinematic[idx] = True
            for mask in (handed_off, moved, motion_only):  # a kinematic path is none of these
                if mask is not None:
                    mask[idx] = False
            if samples is not None:
                samples[idx] = one_path[:, None]
            if frontal is not None:
                frontal[idx] = np.nan

        if kin_idx.size:
            kp = self.kinematic.step(subset_window(window, kin_idx), branch)
            put(kin_idx, np.asarray(kp.trajectories)[:, 0, :T])
        now_xy = current_positions(window)
        if still_idx.size:
            put(still_idx, np.repeat(now_xy[still_idx][:, None], T, axis=1))
        if twist_idx.size:
            times = (np.arange(1, T + 1) * window.dt_s)[None, :, None]
            future = a.past_xy_m[twist_idx, -1][:, None] + a.velocity_mps[twist_idx][:, None] * times
            put(twist_idx, to_output_frame(future[:, None], window)[:, 0])
        stage = dict(main.stage_ms)
        stage["kinematic"] = (time.perf_counter() - t0) * 1e3
        return Predictions(
            stamp_ns=window.stamp_ns, frame_id=window.odom_frame_id, track_ids=a.track_ids, class_ids=a.class_ids,
            trajectories=traj, scores=probs, branch=branch, backend=main.backend, dt_s=window.dt_s,
            frontal_px=frontal, current_xy=now_xy, stage_ms=stage, probabilities=probs, samples=samples,
            kinematic=kinematic, handed_off=handed_off, moved_toward_filter=moved, motion_only=motion_only)
