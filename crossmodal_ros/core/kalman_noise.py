"""Per-class noise of the Kalman baselines (``config/kalman_noise.yaml``), as frozen dataclasses.

The shipped values are chosen on the training split by ``python -m crossmodal_ros.tools.fit_kalman``
(docs/evaluation.md says how); the defaults below are only what an agent class gets when no
file is found, and a warning says so.

Units: ``accel_psd_m2ps3`` is the spectral density of white-noise acceleration (m^2/s^3),
``yaw_accel_psd_rad2ps3`` that of white-noise yaw acceleration (rad^2/s^3), ``meas_std_m`` the
standard deviation of a tracked position (m; pixels or scene units where the filter runs on
those).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from crossmodal_ros.core.config_loading import config_from_dict
from crossmodal_ros.core.types import AGENT_CLASSES

LOG = logging.getLogger(__name__)

#: The shipped file in a source checkout (an installed package finds it in its share dir's config/).
DEFAULT_NOISE_FILE = Path(__file__).resolve().parents[2] / "config" / "kalman_noise.yaml"


@dataclass(frozen=True)
class CvNoise:
    """Constant-velocity filter noise of one class."""

    accel_psd_m2ps3: float = 1.0
    meas_std_m: float = 0.2


@dataclass(frozen=True)
class CtrvNoise:
    """Constant turn-rate and velocity filter noise of one class."""

    accel_psd_m2ps3: float = 1.0
    yaw_accel_psd_rad2ps3: float = 0.1
    meas_std_m: float = 0.2


@dataclass(frozen=True)
class CvNoiseByClass:
    car: CvNoise = CvNoise()
    truck: CvNoise = CvNoise()
    bus: CvNoise = CvNoise()
    pedestrian: CvNoise = CvNoise()
    cyclist: CvNoise = CvNoise()
    unknown: CvNoise = CvNoise()


@dataclass(frozen=True)
class CtrvNoiseByClass:
    car: CtrvNoise = CtrvNoise()
    truck: CtrvNoise = CtrvNoise()
    bus: CtrvNoise = CtrvNoise()
    pedestrian: CtrvNoise = CtrvNoise()
    cyclist: CtrvNoise = CtrvNoise()
    unknown: CtrvNoise = CtrvNoise()


@dataclass(frozen=True)
class KalmanNoiseConfig:
    """Noise of both Kalman baselines per agent class (``AGENT_CLASSES``); ``fit`` records how the
    values were chosen (data, objective, grid), as written by the fitting command."""

    kalman_cv: CvNoiseByClass = CvNoiseByClass()
    kalman_ctrv: CtrvNoiseByClass = CtrvNoiseByClass()
    fit: dict = field(default_factory=dict)


def class_rows(class_ids: np.ndarray) -> np.ndarray:
    """Class ids -> rows of a per-class table in ``AGENT_CLASSES`` order (out-of-range ids get
    ``unknown``)."""
    ids = np.asarray(class_ids, dtype=np.int64)
    return np.where((ids >= 0) & (ids < len(AGENT_CLASSES)), ids, AGENT_CLASSES.index("unknown"))


def noise_table(by_class, class_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-agent ``(measurement std (A,), process-noise parameters (A, p))`` of a ``*NoiseByClass``
    for class ids indexing ``AGENT_CLASSES`` (out-of-range ids get ``unknown``)."""
    rows_meas, rows_proc = [], []
    for name in AGENT_CLASSES:
        cell = getattr(by_class, name)
        rows_meas.append(cell.meas_std_m)
        rows_proc.append([getattr(cell, f.name) for f in fields(cell) if f.name != "meas_std_m"])
    meas, proc = np.asarray(rows_meas), np.asarray(rows_proc)
    ids = class_rows(class_ids)
    return meas[ids], proc[ids]


def load_kalman_noise(path: str | Path | None = None) -> KalmanNoiseConfig:
    """The noise config from ``path`` (default: the shipped ``config/kalman_noise.yaml``)."""
    import yaml

    candidate = Path(path) if path is not None else DEFAULT_NOISE_FILE
    if not candidate.is_file():
        if path is not None:
            raise FileNotFoundError(f"Kalman noise file {candidate} does not exist")
        LOG.warning("no %s: the Kalman baselines use untuned default noise", candidate)
        return KalmanNoiseConfig()
    data = yaml.safe_load(candidate.read_text()) or {}
    return config_from_dict(KalmanNoiseConfig, data, where=str(candidate))

