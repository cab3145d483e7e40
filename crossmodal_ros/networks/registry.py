"""Build a model from its configuration by variant name.

``build_model(model_cfg, inputs_cfg)`` resolves the variant (networks/variants.py), derives
the static-map channel counts from the inputs configuration when the model config leaves
them at 0, and returns an ``nn.Module`` with a ``predict(inputs, modality, num_samples)``
method. ``resolve_model_config`` returns the config actually used (channel counts filled in,
modalities forced to ("bev",) for the trajectory-only variant, the ``kalman_cv`` prior's
noise from ``config/kalman_noise.yaml``); checkpoints store it.
"""

from __future__ import annotations

import dataclasses
import logging

from crossmodal_ros.core.bev import BASE_CHANNELS
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.kalman_noise import KalmanNoiseConfig, load_kalman_noise
from crossmodal_ros.core.types import AGENT_CLASSES, STATIC_LABELS
from crossmodal_ros.networks.model import SharedCrossModalModel, TrajectoryOnlyModel
from crossmodal_ros.networks.variants import variant_spec
from crossmodal_ros.networks.config import KNOWN_MODALITIES, ModelConfig, validate_model_config

LOG = logging.getLogger(__name__)

#: Point-cloud channels of the BEV static map before the semantic labels (occupancy, height, ground).
BEV_GEOMETRY_CHANNELS = len(BASE_CHANNELS)


def bev_static_channels(inputs_cfg: InputsConfig) -> int:
    """C_bev of ``bev_static``: 3 point-cloud channels (+ one per static label)."""
    return BEV_GEOMETRY_CHANNELS + (len(STATIC_LABELS) if inputs_cfg.bev.semantic_channels else 0)


def frontal_static_channels(inputs_cfg: InputsConfig) -> int:
    """C_fr of ``frontal_static``: one per static label, or 3 for the RGB image."""
    return len(STATIC_LABELS) if inputs_cfg.frontal.static_source == "labels" else 3


def kalman_prior_noise(noise: KalmanNoiseConfig) -> dict[str, tuple[float, ...]]:
    """``ModelConfig`` fields of a ``kalman_cv`` prior: the Kalman CV noise per class."""
    cells = [getattr(noise.kalman_cv, name) for name in AGENT_CLASSES]
    return {"prior_kalman_accel_psd_m2ps3": tuple(float(c.accel_psd_m2ps3) for c in cells),
            "prior_kalman_meas_std_m": tuple(float(c.meas_std_m) for c in cells)}


def resolve_model_config(cfg: ModelConfig, inputs_cfg: InputsConfig) -> ModelConfig:
    """Fill in derived fields and validate."""
    spec = variant_spec(cfg.variant)
    changes = {}
    if spec.trajectory_only and tuple(cfg.modalities) != ("bev",):
        LOG.info("trajectory_only variant: modalities %s -> ('bev',)", cfg.modalities)
        changes["modalities"] = ("bev",)
    unknown = set(changes.get("modalities", cfg.modalities)) - set(KNOWN_MODALITIES)
    if unknown:
        raise ValueError(f"unknown modalities {sorted(unknown)}; known: {KNOWN_MODALITIES}")
    if cfg.prior == "kalman_cv" and not cfg.prior_kalman_meas_std_m:
        changes.update(kalman_prior_noise(load_kalman_noise()))
    if not spec.trajectory_only:
        if cfg.bev_static_channels == 0:
            changes["bev_static_channels"] = bev_static_channels(inputs_cfg)
        if cfg.frontal_static_channels == 0:
            changes["frontal_static_channels"] = frontal_static_channels(inputs_cfg)
    return validate_model_config(dataclasses.replace(cfg, **changes) if changes else cfg)


def build_model(cfg: ModelConfig, inputs_cfg: InputsConfig) -> SharedCrossModalModel:
    """The model of ``cfg.variant`` (untrained)."""
    cfg = resolve_model_config(cfg, inputs_cfg)
    spec = variant_spec(cfg.variant)
    channels = {"bev": cfg.bev_static_channels, "frontal": cfg.frontal_static_channels,
                "frontal_m": cfg.frontal_static_channels}
    cls = TrajectoryOnlyModel if spec.trajectory_only else SharedCrossModalModel
    model = cls(cfg, inputs_cfg, spec, channels)
    LOG.info("built %s (%s): %.2f M parameters", cfg.variant, cls.__name__,
             sum(p.numel() for p in model.parameters()) / 1e6)
    return model
