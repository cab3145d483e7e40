"""Plain-dict checkpoints, loadable with ``torch.load(path, weights_only=True)``.

Keys:
- ``version`` (int, :data:`CHECKPOINT_VERSION`), ``variant`` (str)
- ``state_dict`` (model parameters)
- ``model_config`` (resolved :class:`ModelConfig` as a plain dict)
- ``inputs_config`` (:class:`InputsConfig` via ``config_to_dict``): the preprocessing the
  model was trained with; ``flow_method`` repeats its optical-flow method
- ``metrics`` (dict of floats), ``train_config`` (dict), ``step``/``epoch`` (ints), ``train_minutes``
  (float: training wall-clock minutes over all resumed sessions; 0 in older checkpoints)
- optional ``optimizer`` (state dict) and ``torch_rng_state`` (uint8 tensor) for resuming
- optional ``inference``: sampling settings fitted for this model on validation data
  (``latent_scale``, ``mode_temperature``, ``mode_samples``, numbers, and where they come from in
  ``fitted_on``, a string), written by ``crossmodal-calibration --store``; the node uses them where
  its ``model.latent_scale`` / ``model.mode_temperature`` / ``model.mode_samples`` are 0
  (:func:`resolve_inference`)
- optional ``name`` (str) and ``branch_sources`` (``{modality: file}``: branches lent by another
  checkpoint, ``inference.branch_merge``)
- optional ``handoff``: the kinematic handoff's per-class settings (``core.handoff``:
  ``{"meas_std_below_m": {class: metres}, "short_tracks": {class: bool}, "fitted_on": str}``), written by
  ``python -m crossmodal_ros.tools.fit_handoff --write``; :func:`model_from_checkpoint` applies them

:func:`check_preprocessing` compares a checkpoint's inputs configuration with the node's
and raises :class:`PreprocessingMismatchError` naming every differing key.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import torch

from crossmodal_ros.core.config_loading import config_from_dict, config_to_dict, flatten_dotted
from crossmodal_ros.core.handoff import handoff_from_checkpoint
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.config import ModelConfig, model_config_from_dict

LOG = logging.getLogger(__name__)

CHECKPOINT_VERSION = 1
#: Keys that :func:`make_checkpoint` writes with an optimizer, read only to resume a training.
RESUME_KEYS: tuple[str, ...] = ("optimizer", "torch_rng_state")


def without_resume_state(ckpt: dict[str, Any]) -> dict[str, Any]:
    """A shallow copy of ``ckpt`` without the :data:`RESUME_KEYS`: what a shipped (inference)
    checkpoint keeps; the optimizer state alone would about triple its size."""
    return {k: v for k, v in ckpt.items() if k not in RESUME_KEYS}
#: InputsConfig keys that do not change what one agent's inputs look like (runtime caps).
PREPROCESSING_IGNORED_KEYS: frozenset[str] = frozenset({"max_agents"})


#: The sampling settings a checkpoint may carry, and their value for one that carries none (the
#: model's own prior, uncalibrated probabilities, modes from the published samples).
#: ``mode_samples``: latent draws the modes are clustered from (0 = the node's ``num_samples``).
INFERENCE_DEFAULTS: dict[str, float] = {"latent_scale": 1.0, "mode_temperature": 1.0, "mode_samples": 0.0}


def inference_settings_of(ckpt: dict[str, Any]) -> dict[str, float]:
    """``{"latent_scale": s, "mode_temperature": T, "mode_samples": M}`` stored in ``ckpt``
    (``INFERENCE_DEFAULTS`` for each one it lacks)."""
    stored = ckpt.get("inference") or {}
    return {k: float(stored.get(k, v)) for k, v in INFERENCE_DEFAULTS.items()}


def resolve_inference(ckpt: dict[str, Any], latent_scale: float, mode_temperature: float, mode_samples: float = 0.0
                      ) -> tuple[dict[str, float], dict[str, str]]:
    """The settings to run ``ckpt`` with: a value > 0 is the caller's (a node parameter, a
    command-line option); 0 takes the checkpoint's (:func:`inference_settings_of`). Returns the
    values and, per setting, where it came from (``"parameter"`` or ``"checkpoint"``)."""
    stored = inference_settings_of(ckpt)
    given = {"latent_scale": float(latent_scale), "mode_temperature": float(mode_temperature),
             "mode_samples": float(mode_samples)}
    values = {k: (v if v > 0 else stored[k]) for k, v in given.items()}
    return values, {k: ("parameter" if v > 0 else "checkpoint") for k, v in given.items()}


class PreprocessingMismatchError(ValueError):
    """The node's preprocessing differs from the one the checkpoint was trained with."""


def make_checkpoint(model: torch.nn.Module, model_cfg: ModelConfig, inputs_cfg: InputsConfig,
                    metrics: dict[str, float] | None = None, train_cfg: Any | None = None, step: int = 0,
                    epoch: int = 0, optimizer: torch.optim.Optimizer | None = None,
                    flow_method: str | None = None, train_minutes: float = 0.0) -> dict[str, Any]:
    """The checkpoint dict (see module docstring). ``flow_method``: the label the dataset
    recorded (e.g. ``"dis:ultrafast"``); default the inputs config's ``flow_method``.
    ``train_minutes``: wall-clock training minutes so far, all resumed sessions together."""
    ckpt: dict[str, Any] = {
        "version": CHECKPOINT_VERSION,
        "variant": model_cfg.variant,
        "state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        "model_config": config_to_dict(model_cfg),
        "inputs_config": config_to_dict(inputs_cfg),
        "flow_method": flow_method or inputs_cfg.flow_method,
        "metrics": {k: float(v) for k, v in (metrics or {}).items()},
        "train_config": config_to_dict(train_cfg) if train_cfg is not None else {},
        "step": int(step),
        "epoch": int(epoch),
        "train_minutes": float(train_minutes),
    }
    if optimizer is not None:
        ckpt["optimizer"] = optimizer.state_dict()
        ckpt["torch_rng_state"] = torch.get_rng_state()
    return ckpt


def save_checkpoint(path: str | Path, ckpt: dict[str, Any]) -> Path:
    """Write atomically (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(ckpt, tmp)
    tmp.replace(path)
    return path


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """``torch.load(weights_only=True)`` and a version check."""
    ckpt = torch.load(Path(path), map_location="cpu", weights_only=True)
    version = ckpt.get("version")
    if version != CHECKPOINT_VERSION:
        raise ValueError(f"checkpoint {path} has version {version!r}; this code reads version {CHECKPOINT_VERSION}")
    return ckpt


def inputs_config_of(ckpt: dict[str, Any]) -> InputsConfig:
    """The :class:`InputsConfig` a checkpoint was trained with."""
    return config_from_dict(InputsConfig, ckpt["inputs_config"], where="checkpoint.inputs_config")


def model_from_checkpoint(ckpt_or_path: dict[str, Any] | str | Path, node_inputs_cfg: InputsConfig | None = None
                          ) -> torch.nn.Module:
    """Rebuild the model in eval mode. With ``node_inputs_cfg``, first check that the node's
    preprocessing matches the checkpoint's (:func:`check_preprocessing`)."""
    from crossmodal_ros.networks.registry import build_model  # networks import training.config

    ckpt = ckpt_or_path if isinstance(ckpt_or_path, dict) else load_checkpoint(ckpt_or_path)
    inputs_cfg = inputs_config_of(ckpt)
    if node_inputs_cfg is not None:
        check_preprocessing(inputs_cfg, node_inputs_cfg)
    model = build_model(model_config_from_dict(ckpt["model_config"]), inputs_cfg)
    model.load_state_dict(ckpt["state_dict"])
    model.handoff = handoff_from_checkpoint(ckpt)
    return model.eval()


def check_preprocessing(checkpoint_inputs_cfg: InputsConfig | dict[str, Any],
                        node_inputs_cfg: InputsConfig | dict[str, Any]) -> None:
    """Raise :class:`PreprocessingMismatchError` when the two inputs configurations differ in
    anything that changes the model's inputs (all keys but :data:`PREPROCESSING_IGNORED_KEYS`)."""
    a = flatten_dotted(checkpoint_inputs_cfg if isinstance(checkpoint_inputs_cfg, dict) else config_to_dict(checkpoint_inputs_cfg))
    b = flatten_dotted(node_inputs_cfg if isinstance(node_inputs_cfg, dict) else config_to_dict(node_inputs_cfg))
    diffs = []
    for key in sorted(set(a) | set(b)):
        if key.split(".")[-1] in PREPROCESSING_IGNORED_KEYS and "." not in key:
            continue
        va, vb = a.get(key, "<missing>"), b.get(key, "<missing>")
        if isinstance(va, (int, float)) and isinstance(vb, (int, float)) and not isinstance(va, bool):
            same = abs(float(va) - float(vb)) <= 1e-9 * max(1.0, abs(float(va)))
        else:
            same = va == vb
        if not same:
            diffs.append(f"{key}: checkpoint={va!r} node={vb!r}")
    if diffs:
        raise PreprocessingMismatchError(
            "the model checkpoint was trained with different preprocessing than the node is configured for; "
            "fix the node's inputs parameters or use a matching checkpoint. Differences: " + "; ".join(diffs))
