"""Model and training configuration: frozen dataclasses loaded from YAML.

One YAML file (``config/train/<name>.yaml``) holds an :class:`ExperimentConfig` with two
sections, ``model`` (:class:`ModelConfig`) and ``train`` (:class:`TrainConfig`). Unknown keys
are rejected by :func:`crossmodal_ros.core.config_loading.config_from_dict`.

Units: every ``*_scale_m`` / ``*_scale_px`` divides positions before they enter a network
(metres for the top-down "bev" view, pixels for the frontal view); ``sigma_g`` is in those
normalised units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from crossmodal_ros.core.config_loading import config_from_dict, load_yaml_config

MODALITIES: tuple[str, ...] = ("bev", "frontal")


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
    # Decoder output = offset from the last observed position minus the constant-velocity offset.
    cv_residual: bool = True


@dataclass(frozen=True)
class TrainConfig:
    """Loss weights and the optimisation loop."""

    seed: int = 0
    train_data: str = "datasets/synth/train"
    val_data: str = "datasets/synth/val"
    out_dir: str = "runs/compact"
    epochs: int = 20
    max_steps: int = 0  # 0 = no limit
    batch_size: int = 8
    lr: float = 1e-3
    weight_decay: float = 0.0
    grad_clip: float = 5.0
    num_workers: int = 0
    torch_threads: int = 0  # intra-op threads; 0 = torch's default (1 is faster on a busy shared machine)
    val_every_steps: int = 500
    val_max_batches: int = 0  # 0 = the whole validation set
    resume: bool = True  # continue from <out_dir>/last.pt when it exists
    log_every_steps: int = 50
    max_minutes: float = 0.0  # 0 = no wall-clock limit
    # Loss.
    train_samples: int = 10  # N posterior samples per target (best-of-N + diversity; 1 for no_reg)
    kl_weight: float = 1.0
    recon_weight: float = 1.0
    diversity_weight: float = 10.0  # lambda (paper: 10)
    sigma_g: float = 0.02  # Gaussian-kernel width, normalised units (0.2 m top-down at bev_scale_m = 10)
    zero_z_weight: float = 1.0  # reconstruction at z = 0, the N = 1 prediction (not in the paper)
    cross_weight: float = 1.0
    modality_weights: tuple[float, ...] = (1.0, 1.0)  # per ModelConfig.modalities
    val_samples: int = 10  # N for the validation minADE used to pick the best checkpoint


@dataclass(frozen=True)
class ExperimentConfig:
    """One training configuration file."""

    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


def load_experiment_config(path: str | Path, overrides: list[str] | None = None) -> ExperimentConfig:
    """Load ``config/train/<name>.yaml`` with ``section.key=value`` overrides."""
    return load_yaml_config(ExperimentConfig, path, overrides)


def model_config_from_dict(data: dict) -> ModelConfig:
    """Rebuild a :class:`ModelConfig` from a checkpoint's plain dict."""
    return config_from_dict(ModelConfig, data, where="checkpoint.model_config")
