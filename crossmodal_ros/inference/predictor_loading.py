"""Choose and load the predictor the node runs, from ``model.checkpoint``."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.every_object import EveryObjectPredictor, class_ids_of
from crossmodal_ros.core.node_config import ModelSelectionConfig, PredictConfig
from crossmodal_ros.core.readers import MAX_TRACKED_OBJECTS
from crossmodal_ros.core.predictor import (BASELINE_PREDICTORS, CONSTANT_VELOCITY, ConstantVelocityPredictor, Predictor,
                                           baseline_predictor)

logger = logging.getLogger(__name__)

#: Where shipped checkpoints live in a source checkout (an installed package uses its share dir).
REPO_MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
REGISTRY_FILE = "registry.yaml"


class PredictorLoadError(RuntimeError):
    """The configured checkpoint is missing, corrupt or incompatible (one-line message)."""


def models_dir() -> Path:
    """The shipped models folder: the package share dir when installed with ament, else the repo's."""
    try:
        from ament_index_python.packages import get_package_share_directory  # optional at run time

        share = Path(get_package_share_directory("crossmodal_ros")) / "models"
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - not installed with ament: use the source tree
        return REPO_MODELS_DIR
    return REPO_MODELS_DIR


def _registry() -> dict:
    registry = models_dir() / REGISTRY_FILE
    if not registry.is_file():
        return {}
    import yaml

    return yaml.safe_load(registry.read_text()) or {}


def registry_model_file(name: str) -> Path | None:
    """The file of registry model ``name``, when the registry lists it and the file exists."""
    entry = (_registry().get("models") or {}).get(name, {})
    path = models_dir() / str(entry.get("file", ""))
    return path if entry.get("file") and path.is_file() else None


def default_checkpoint() -> Path | None:
    """The registry's ``default`` model file, when the registry and the file exist."""
    return registry_model_file(str(_registry().get("default", "")))


def default_motion_only() -> str:
    """The registry's ``motion_only`` choice: a registry model (tracks-only) or a baseline name;
    constant velocity when the registry says nothing."""
    return str(_registry().get("motion_only", CONSTANT_VELOCITY))


def load_predictor(model: ModelSelectionConfig, predict: PredictConfig | None = None
                   ) -> tuple[Predictor, str, InputsConfig]:
    """(predictor, model name for diagnostics, the inputs config it needs).

    The predictor is wrapped in ``EveryObjectPredictor`` (``predict`` section): the returned
    inputs config lets the window keep every tracked object (``max_agents`` = the reader's
    limit); the model still runs on at most its own ``max_agents`` (or ``predict.max_agents``)."""
    inner, name, inputs = _load_inner(model)
    predict = predict or PredictConfig()
    learned = name not in BASELINE_PREDICTORS
    max_agents = predict.max_agents or (inputs.max_agents if learned else MAX_TRACKED_OBJECTS)
    kinematic = baseline_predictor(predict.kinematic, inputs.predicted_steps)
    wrapped = EveryObjectPredictor(inner, kinematic, max_agents, class_ids_of(predict.classes))
    return wrapped, name, dataclasses.replace(inputs, max_agents=MAX_TRACKED_OBJECTS)


def _load_inner(model: ModelSelectionConfig) -> tuple[Predictor, str, InputsConfig]:
    spec = model.checkpoint.strip()
    if spec in BASELINE_PREDICTORS:  # a kinematic baseline by name (constant_velocity, kalman_cv, kalman_ctrv)
        return baseline_predictor(spec), spec, InputsConfig()
    path = (registry_model_file(spec) or Path(spec)) if spec else default_checkpoint()
    if path is None:
        logger.warning("no shipped checkpoint in %s: every branch is served by constant velocity", models_dir())
        return ConstantVelocityPredictor(), CONSTANT_VELOCITY, InputsConfig()
    if not path.is_file():
        raise PredictorLoadError(f"model.checkpoint '{path}' does not exist")
    predictor, name, inputs = _load_learned(path, model)
    if not predictor.tracks_only:
        predictor.motion_only = load_motion_only(model, inputs)
    return predictor, name, inputs


def _load_learned(path: Path, model: ModelSelectionConfig):
    """``learned_predictor.load_learned_predictor`` of ``path`` with the ``model.*`` settings."""
    from crossmodal_ros.inference.learned_predictor import load_learned_predictor

    return load_learned_predictor(path, num_samples=model.num_samples, num_modes=model.num_modes,
                                  mode_temperature=model.mode_temperature, latent_scale=model.latent_scale,
                                  mode_samples=model.mode_samples, kinematic_handoff=model.kinematic_handoff,
                                  torchscript=model.torchscript)


def sampling_settings_text(predictor: Predictor) -> str:
    """``"latent_scale 1, mode_temperature 1.23, modes from 40 draws, kinematic handoff: none,
    TorchScript: 12 networks; motion_only: ..."`` for the
    learned models behind ``predictor`` (as ``load_predictor`` returns it); empty for baselines."""
    parts = []
    inner = getattr(predictor, "inner", predictor)
    for label, p in (("", inner), ("motion_only: ", getattr(inner, "motion_only", None))):
        if p is not None and hasattr(p, "latent_scale"):
            traced = f", TorchScript: {len(p.traced_networks)} networks" if p.traced_networks else ""
            parts.append(f"{label}latent_scale {p.latent_scale:g}, mode_temperature {p.mode_temperature:g}, "
                         f"modes from {p.mode_draws} draws, kinematic handoff: {p.handoff_text}{traced}")
    return "; ".join(parts)


#: InputsConfig keys that shape a tracks-only model's window: they must match the node's windows.
TRACKS_WINDOW_KEYS: tuple[str, ...] = ("dt_s", "observed_steps", "predicted_steps", "num_neighbors")


def load_motion_only(model: ModelSelectionConfig, window_inputs: InputsConfig) -> Predictor:
    """The predictor of the ``motion_only`` branch (no LiDAR, no camera): ``model.motion_only``
    names a baseline, a registry model or a checkpoint file of a tracks-only model; empty = the
    registry's ``motion_only`` choice. ``window_inputs``: the inputs config the node's windows are
    built with (the main model's). Raises ``PredictorLoadError`` with one line."""
    spec = model.motion_only.strip() or default_motion_only()
    if spec in BASELINE_PREDICTORS:
        return baseline_predictor(spec, window_inputs.predicted_steps)
    path = registry_model_file(spec) or Path(spec)
    if not path.is_file():
        raise PredictorLoadError(f"model.motion_only '{spec}' is neither a baseline ({', '.join(BASELINE_PREDICTORS)}), "
                                 "a registry model nor a checkpoint file")
    predictor, _, inputs = _load_learned(path, model)
    if not predictor.tracks_only:
        raise PredictorLoadError(f"model.motion_only '{spec}' is not a tracks-only (trajectory_only) model")
    differ = [f"{k}: {getattr(inputs, k)} vs {getattr(window_inputs, k)}" for k in TRACKS_WINDOW_KEYS
              if getattr(inputs, k) != getattr(window_inputs, k)]
    if differ:
        raise PredictorLoadError(f"model.motion_only '{spec}' was trained on other windows than the node builds "
                                 f"({'; '.join(differ)})")
    return predictor
