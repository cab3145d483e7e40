"""Architecture configuration of the networks: a frozen dataclass loaded from YAML (the ``model``
section of ``config/train/<name>.yaml``) and stored in every checkpoint.

Units: every ``*_scale_m`` / ``*_scale_px`` divides positions before they enter a network
(metres for the top-down "bev" view, pixels for the frontal view).
"""

from __future__ import annotations

from dataclasses import dataclass

from crossmodal_ros.core.config_loading import config_from_dict
from crossmodal_ros.core.types import AGENT_CLASSES

#: The paper's two views: the default ``modalities``.
MODALITIES: tuple[str, ...] = ("bev", "frontal")
#: Every view a branch can have. ``frontal_m`` is the camera branch in metres: the frontal view's
#: rasters (sampled at each agent's pixel position), its agents' positions and futures in the
#: window frame's metres, as the top-down view (``networks/model.py``).
KNOWN_MODALITIES: tuple[str, ...] = (*MODALITIES, "frontal_m")


@dataclass(frozen=True)
class ModelConfig:
    """Architecture. ``variant`` (see :mod:`crossmodal_ros.networks.registry`) decides which
    components exist (Env, Soc, fusion, trajectory-only) and which loss terms are used."""

    variant: str = "full"
    modalities: tuple[str, ...] = MODALITIES
    # Input channels of the static maps; 0 = derive from the InputsConfig (see registry).
    bev_static_channels: int = 0
    frontal_static_channels: int = 0
    # External-feature CNNs: channels of the 4 [conv - 1x1 conv] sets; the last is d_E.
    cnn_channels: tuple[int, ...] = (8, 16, 32, 64)
    cnn_kernel: int = 5
    cnn_strides: tuple[int, ...] = (3, 3, 2, 2)
    # Average-pool both rasters by this factor before the CNNs (1 = full resolution).
    cnn_input_pool: int = 1
    # Node features (d_V = node_dim; d_E must equal d_V because the GNN adds h + f).
    node_dim: int = 64
    node_mlp_layers: int = 2
    # GNN: message MLP layers (all gnn_dim wide), L message-passing rounds, readout to c.
    gnn_dim: int = 64
    gnn_mlp_layers: int = 3
    gnn_rounds: int = 2
    cond_dim: int = 64
    # CVAE (every hidden layer is conditioned on c by concatenation).
    latent_dim: int = 16
    encoder_hidden: tuple[int, ...] = (128, 128, 128)
    decoder_hidden: tuple[int, ...] = (128, 128, 128)
    # Normalisation of the inputs/outputs of the networks.
    bev_scale_m: float = 10.0
    frontal_scale_px: float = 20.0
    flow_scale_px: float = 4.0
    # Decoder output = offset from the last observed position minus a kinematic prior's offset
    # (``cv_residual``; off = raw offsets). The prior is a straight line at constant speed:
    # ``prior: constant_velocity`` from the last two valid observations (session 1-2 models),
    # ``least_squares`` a line fitted to the last ``prior_fit_steps`` valid observations (it
    # smooths tracker noise), ``kalman_cv`` the constant-velocity Kalman baseline with per-class
    # noise (the views in metres, top-down and ``frontal_m``; the pixel frontal view then uses
    # ``least_squares``). The Kalman noise per class (``AGENT_CLASSES`` order) is filled in from
    # ``config/kalman_noise.yaml`` (fitted on the train split) when the model is built, and travels
    # in the checkpoint.
    # ``prior_kalman_adaptive_floor_m`` > 0: each agent's measurement std is estimated from its own
    # history instead (core/kalman_cv.py ``history_meas_std_m``, at least this, at most the class's);
    # 0 keeps the class's value (every model before session 13).
    cv_residual: bool = True
    prior: str = "constant_velocity"
    prior_fit_steps: int = 5
    prior_kalman_accel_psd_m2ps3: tuple[float, ...] = ()
    prior_kalman_meas_std_m: tuple[float, ...] = ()
    prior_kalman_adaptive_floor_m: float = 0.0
    # Agent-centric frame (the views in metres only): each target's inputs, neighbours and future are
    # rotated into the heading of its prior velocity (identity below ``agent_frame_min_speed_mps``).
    agent_frame: bool = False
    agent_frame_min_speed_mps: float = 0.5
    # Decoder output basis: ``steps`` (one free offset per future step, as the paper) or
    # ``polynomial`` (coefficients of (t/T)^1..(t/T)^degree per axis: smooth by construction).
    decoder_basis: str = "steps"
    decoder_poly_degree: int = 4
    # Mode-probability head (networks/cvae.py ModeScorer): scores candidate trajectories given
    # c_m; the node's mode probabilities are its softmax over the published modes.
    mode_scorer: bool = False
    # The candidates the head ranks (SharedCrossModalModel.mode_candidates): z = 0 and the
    # centres of a k-means over the other draws. "free": an ordinary k-means (one centre usually
    # lands next to z = 0); "around_z0": z = 0 is a fixed centre of the k-means, so the others
    # cover the rest of the distribution. A head is fitted for one of them (tools/refit_scorer.py).
    mode_centres: str = "free"


PRIORS: tuple[str, ...] = ("constant_velocity", "least_squares", "kalman_cv")
DECODER_BASES: tuple[str, ...] = ("steps", "polynomial")
MODE_CENTRES: tuple[str, ...] = ("free", "around_z0")


def validate_model_config(cfg: ModelConfig) -> ModelConfig:
    """Raise ``ValueError`` naming the key when a choice or size is out of range; returns ``cfg``."""
    if cfg.prior not in PRIORS:
        raise ValueError(f"model.prior must be one of {PRIORS}, got {cfg.prior!r}")
    if cfg.decoder_basis not in DECODER_BASES:
        raise ValueError(f"model.decoder_basis must be one of {DECODER_BASES}, got {cfg.decoder_basis!r}")
    if cfg.mode_centres not in MODE_CENTRES:
        raise ValueError(f"model.mode_centres must be one of {MODE_CENTRES}, got {cfg.mode_centres!r}")
    if cfg.prior_fit_steps < 2:
        raise ValueError(f"model.prior_fit_steps must be >= 2, got {cfg.prior_fit_steps}")
    if cfg.prior == "kalman_cv" and not (
            len(cfg.prior_kalman_accel_psd_m2ps3) == len(cfg.prior_kalman_meas_std_m) == len(AGENT_CLASSES)):
        raise ValueError(f"model.prior kalman_cv needs prior_kalman_accel_psd_m2ps3 and prior_kalman_meas_std_m "
                         f"with one value per class {AGENT_CLASSES}")
    if cfg.prior_kalman_adaptive_floor_m < 0:
        raise ValueError(f"model.prior_kalman_adaptive_floor_m must be >= 0, got {cfg.prior_kalman_adaptive_floor_m}")
    if cfg.decoder_poly_degree < 1:
        raise ValueError(f"model.decoder_poly_degree must be >= 1, got {cfg.decoder_poly_degree}")
    return cfg


def model_config_from_dict(data: dict) -> ModelConfig:
    """Rebuild a :class:`ModelConfig` from a checkpoint's plain dict."""
    return config_from_dict(ModelConfig, data, where="checkpoint.model_config")
