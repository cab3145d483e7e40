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

and a third, for the agents it does not hand off:

- ``toward_filter``: a fraction in [0, 1]; the agent's most probable mode is moved that fraction
  of the way to the filter's path, step by step ((1 - w) model + w filter). The model's top mode
  and the filter's errors are far from perfectly correlated, so on the validation splits a
  cyclist's midpoint beats both (``docs/results/session21/toward_filter_rule.md``).

A handed-off agent's most probable mode becomes the ``kalman_cv_adaptive`` forecast; its other
modes, its samples and the mode probabilities stay the model's
(``SharedCrossModalModel.apply_handoff``; moving them all with the top mode was measured and cost
best-of-20 accuracy, ``docs/results/session14/selection_rule.md``). A checkpoint carries the
settings (``ckpt["handoff"]``), fitted on validation splits only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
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
    """Per-class settings in ``AGENT_CLASSES`` order: ``below_m`` (float64, metres),
    ``short_tracks`` (bool) and ``toward_filter`` (float64 in [0, 1]; zeros when not given)."""

    below_m: np.ndarray
    short_tracks: np.ndarray
    toward_filter: np.ndarray = field(default_factory=lambda: np.zeros(len(AGENT_CLASSES)))

    def __post_init__(self):
        w = np.asarray(self.toward_filter, np.float64)
        if w.shape != (len(AGENT_CLASSES),) or not np.all((w >= 0) & (w <= 1)):
            raise ValueError(f"toward_filter must hold one fraction in [0, 1] per class, got {w.tolist()}")

    @staticmethod
    def from_classes(below_m: dict[str, float], short_tracks: dict[str, bool] | None = None,
                     toward_filter: dict[str, float] | None = None) -> "Handoff":
        """From ``{class: value}`` dicts; classes not named get 0 / False / 0 (no handoff)."""
        short_tracks, toward_filter = short_tracks or {}, toward_filter or {}
        unknown = sorted((set(below_m) | set(short_tracks) | set(toward_filter)) - set(AGENT_CLASSES))
        if unknown:
            raise ValueError(f"handoff names unknown classes {unknown}; known: {list(AGENT_CLASSES)}")
        return Handoff(np.array([float(below_m.get(n, 0.0)) for n in AGENT_CLASSES], np.float64),
                       np.array([bool(short_tracks.get(n, False)) for n in AGENT_CLASSES], bool),
                       np.array([float(toward_filter.get(n, 0.0)) for n in AGENT_CLASSES], np.float64))

    def as_classes(self) -> tuple[dict[str, float], dict[str, bool], dict[str, float]]:
        """``(below_m, short_tracks, toward_filter)`` as ``{class: value}`` dicts."""
        return ({n: float(v) for n, v in zip(AGENT_CLASSES, self.below_m)},
                {n: bool(v) for n, v in zip(AGENT_CLASSES, self.short_tracks)},
                {n: float(v) for n, v in zip(AGENT_CLASSES, self.toward_filter)})

    def describe(self) -> str:
        """``"pedestrian: below 0.03 m, short tracks; cyclist: top mode 0.5 of the way to the filter"``
        (classes with a handoff)."""
        below, short, toward = self.as_classes()
        parts = []
        for name in AGENT_CLASSES:
            if np.isinf(below[name]):
                parts.append(f"{name}: every agent")
                continue
            what = ([f"below {below[name]:g} m"] if below[name] > 0 else []) + (["short tracks"] if short[name] else [])
            what += [f"top mode {toward[name]:g} of the way to the filter"] if toward[name] > 0 else []
            if what:
                parts.append(f"{name}: {', '.join(what)}")
        return "; ".join(parts) or "none"

    @property
    def active(self) -> bool:
        return bool(np.any(self.below_m > 0) or np.any(self.short_tracks) or np.any(self.toward_filter > 0))


def handoff_entry(handoff: Handoff, fitted_on: str) -> dict[str, Any]:
    """The checkpoint entry (plain types; ``inf`` stays a float)."""
    below_m, short_tracks, toward_filter = handoff.as_classes()
    return {"meas_std_below_m": below_m, "short_tracks": short_tracks, "top_mode_toward_filter": toward_filter,
            "fitted_on": str(fitted_on)}


def handoff_from_checkpoint(ckpt: dict[str, Any]) -> Handoff | None:
    """The checkpoint's handoff, or ``None`` when it has none (an entry written before
    ``top_mode_toward_filter`` existed moves no top mode)."""
    entry = ckpt.get(CHECKPOINT_KEY)
    if not entry:
        return None
    return Handoff.from_classes(entry.get("meas_std_below_m", {}), entry.get("short_tracks", {}),
                                entry.get("top_mode_toward_filter", {}))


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


def moved_top_modes(top: np.ndarray, filter_paths: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Most probable modes (n, T, 2) moved ``weight`` (n,) of the way to the filter's paths (n, T, 2),
    step by step: ``(1 - w) top + w filter`` (w = 1: handed off). What the model publishes
    (``SharedCrossModalModel.apply_handoff``) and what ``tools/fit_handoff`` scores."""
    w = np.asarray(weight, np.float64)[:, None, None]
    return (1.0 - w) * top + w * filter_paths


def kinematic_handoff(past_xy_m: np.ndarray, past_valid: np.ndarray, class_ids: np.ndarray, dt_s: float,
                      steps: int, meas_std_by_class: np.ndarray, accel_psd_by_class: np.ndarray,
                      handoff: Handoff) -> tuple[np.ndarray, np.ndarray]:
    """How far each agent's most probable mode goes toward the filter's path, and those paths.

    ``past_xy_m`` (A, T, 2) metres in any planar frame, ``past_valid`` (A, T), ``class_ids`` (A,),
    the filter's per-class noise in ``AGENT_CLASSES`` order (a checkpoint's prior noise). Returns
    ``(weight (A,) float64, future (n_moved, steps, 2) float64)``: ``weight`` is 1 for a handed-off
    agent, its class's ``toward_filter`` for the others with a valid step, else 0; ``future`` is the
    ``kalman_cv_adaptive`` path of each agent with ``weight > 0`` (in that order), in the frame of
    ``past_xy_m``, step j at (j + 1) ``dt_s`` after the window's last step. Only those are filtered."""
    past = np.asarray(past_xy_m, np.float64)
    valid = np.asarray(past_valid, bool)
    ids = np.asarray(class_ids)
    weight = np.zeros(len(ids))
    if handoff.active:
        estimate, short = track_noise(past, valid, ids, dt_s, meas_std_by_class, accel_psd_by_class)
        any_valid = valid.any(axis=1)
        take = handed_off(estimate, short, ids, any_valid, handoff)
        weight = np.where(take, 1.0, np.where(any_valid, handoff.toward_filter[class_rows(ids)], 0.0))
    moved = weight > 0
    if not moved.any():
        return weight, np.zeros((0, steps, 2))
    return weight, adaptive_paths(past[moved], valid[moved], ids[moved], dt_s, steps, estimate[moved],
                                  accel_psd_by_class)
