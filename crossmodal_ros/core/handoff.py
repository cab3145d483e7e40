"""The kinematic handoff: agents the learned model serves worse than a filter get the filter's path.

A learned model that adds a residual to a Kalman prior is far better than any filter for vehicles,
and on the simulator's validation splits worse than the noise-adaptive Kalman filter for
pedestrians seen for too short a time to estimate their noise or with very clean tracks
(``docs/results/session14/selection_rule.md``, ``python -m crossmodal_ros.tools.fit_handoff``).
The handoff keeps the model where it wins. Per class it has two settings:

- ``below_m``: a threshold on the filter's measurement-noise estimate of the agent's own track
  (:func:`crossmodal_ros.core.kalman_cv.history_meas_std_m`, metres); agents below it are handed
  off. ``inf`` hands off every agent of the class, ``0`` none;
- ``short_tracks``: also hand off the agents whose history has fewer than
  ``ADAPTIVE_MIN_TRIPLES`` fully observed step triples (too short for an estimate; the filter
  uses the class's fitted noise for them).

A handed-off agent's most probable mode becomes the ``kalman_cv_adaptive`` forecast; its other
modes, its samples and the mode probabilities stay the model's
(``SharedCrossModalModel.apply_handoff``; moving them all with the top mode was measured and cost
best-of-20 accuracy, ``docs/results/session14/selection_rule.md``). A checkpoint carries the
settings (``ckpt["handoff"]``), fitted on validation splits only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from crossmodal_ros.core.kalman_cv import ADAPTIVE_MIN_TRIPLES, cv_paths, history_meas_std_m
from crossmodal_ros.core.kalman_noise import class_rows
from crossmodal_ros.core.second_differences import observed_triples
from crossmodal_ros.core.types import AGENT_CLASSES

#: The checkpoint key.
CHECKPOINT_KEY = "handoff"


@dataclass(frozen=True)
class Handoff:
    """Per-class settings in ``AGENT_CLASSES`` order: ``below_m`` (float64, metres) and
    ``short_tracks`` (bool)."""

    below_m: np.ndarray
    short_tracks: np.ndarray

    @staticmethod
    def from_classes(below_m: dict[str, float], short_tracks: dict[str, bool] | None = None) -> "Handoff":
        """From ``{class: value}`` dicts; classes not named get 0 / False (no handoff)."""
        short_tracks = short_tracks or {}
        unknown = sorted((set(below_m) | set(short_tracks)) - set(AGENT_CLASSES))
        if unknown:
            raise ValueError(f"handoff names unknown classes {unknown}; known: {list(AGENT_CLASSES)}")
        return Handoff(np.array([float(below_m.get(n, 0.0)) for n in AGENT_CLASSES], np.float64),
                       np.array([bool(short_tracks.get(n, False)) for n in AGENT_CLASSES], bool))

    def as_classes(self) -> tuple[dict[str, float], dict[str, bool]]:
        return ({n: float(v) for n, v in zip(AGENT_CLASSES, self.below_m)},
                {n: bool(v) for n, v in zip(AGENT_CLASSES, self.short_tracks)})

    def describe(self) -> str:
        """``"pedestrian: below 0.03 m, short tracks; cyclist: every agent"`` (classes with a handoff)."""
        below, short = self.as_classes()
        parts = []
        for name in AGENT_CLASSES:
            if np.isinf(below[name]):
                parts.append(f"{name}: every agent")
            elif below[name] > 0 or short[name]:
                what = ([f"below {below[name]:g} m"] if below[name] > 0 else []) + (["short tracks"] if short[name] else [])
                parts.append(f"{name}: {', '.join(what)}")
        return "; ".join(parts) or "none"

    @property
    def active(self) -> bool:
        return bool(np.any(self.below_m > 0) or np.any(self.short_tracks))


def handoff_entry(handoff: Handoff, fitted_on: str) -> dict[str, Any]:
    """The checkpoint entry (plain types; ``inf`` stays a float)."""
    below_m, short_tracks = handoff.as_classes()
    return {"meas_std_below_m": below_m, "short_tracks": short_tracks, "fitted_on": str(fitted_on)}


def handoff_from_checkpoint(ckpt: dict[str, Any]) -> Handoff | None:
    """The checkpoint's handoff, or ``None`` when it has none."""
    entry = ckpt.get(CHECKPOINT_KEY)
    if not entry:
        return None
    return Handoff.from_classes(entry.get("meas_std_below_m", {}), entry.get("short_tracks", {}))


def handed_off(meas_std_m: np.ndarray, short: np.ndarray, class_ids: np.ndarray, any_valid: np.ndarray,
               handoff: Handoff) -> np.ndarray:
    """(A,) bool: agents with a valid step whose noise estimate (A,) m is below their class's
    threshold (an infinite one takes every agent of the class), or whose history is ``short``
    (A,) where their class hands off short tracks."""
    rows = class_rows(class_ids)
    below = handoff.below_m[rows]
    take = (np.asarray(meas_std_m) < below) | np.isinf(below) | (np.asarray(short, bool) & handoff.short_tracks[rows])
    return np.asarray(any_valid, bool) & take


def track_noise(past_xy_m: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                meas_std_by_class: np.ndarray, accel_psd_by_class: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What the handoff decides on: each agent's measurement-noise estimate (A,) m (the adaptive
    filter's, :func:`history_meas_std_m` with ``ADAPTIVE_MEAS_FLOOR_M``, capped at its class's value)
    and whether its history is too short for one (A,) bool."""
    rows = class_rows(class_ids)
    estimate = history_meas_std_m(past_xy_m, past_valid, dt_s, accel_psd_by_class[rows], meas_std_by_class[rows])
    return estimate, observed_triples(past_valid).sum(axis=1) < ADAPTIVE_MIN_TRIPLES


def adaptive_paths(past_xy_m: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float, steps: int,
                   meas_std_m: np.ndarray, accel_psd_by_class: np.ndarray) -> np.ndarray:
    """The ``kalman_cv_adaptive`` forecast (A, steps, 2) given the agents' noise estimates (A,) from
    :func:`track_noise` (0 for agents without a valid step)."""
    future, _, _ = cv_paths(past_xy_m, past_valid, dt_s, steps, meas_std_m, accel_psd_by_class[class_rows(class_ids)])
    return np.nan_to_num(future)


def kinematic_handoff(past_xy_m: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                      steps: int, meas_std_by_class: np.ndarray, accel_psd_by_class: np.ndarray,
                      handoff: Handoff) -> tuple[np.ndarray, np.ndarray]:
    """Which agents are handed off and their ``kalman_cv_adaptive`` paths.

    ``past_xy_m`` (A, T, 2) metres in any planar frame, ``past_valid`` (A, T), ``class_ids`` (A,),
    the filter's per-class noise in ``AGENT_CLASSES`` order (a checkpoint's prior noise). Returns
    ``(take (A,) bool, future (n_taken, steps, 2) float64)`` in the frame of ``past_xy_m``, step j
    at (j + 1) ``dt_s`` after the window's last step. Only the taken agents are filtered."""
    past = np.asarray(past_xy_m, np.float64)
    valid = np.asarray(past_valid, bool)
    ids = np.asarray(class_ids)
    take = np.zeros(len(ids), bool)
    if handoff.active:
        estimate, short = track_noise(past, valid, ids, dt_s, meas_std_by_class, accel_psd_by_class)
        take = handed_off(estimate, short, ids, valid.any(axis=1), handoff)
    if not take.any():
        return take, np.zeros((0, steps, 2))
    return take, adaptive_paths(past[take], valid[take], ids[take], dt_s, steps, estimate[take], accel_psd_by_class)
