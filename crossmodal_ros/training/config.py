"""Model and training configuration: frozen dataclasses loaded from YAML.

One YAML file (``config/train/<name>.yaml``) holds an :class:`ExperimentConfig` with two
sections, ``model`` (:class:`crossmodal_ros.networks.config.ModelConfig`) and ``train``
(:class:`TrainConfig`). Unknown keys are rejected by :func:`crossmodal_ros.core.config_loading.config_from_dict`.

Units: every ``*_scale_m`` / ``*_scale_px`` divides positions before they enter a network
(metres for the top-down "bev" view, pixels for the frontal view); ``sigma_g`` is in those
normalised units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from crossmodal_ros.core.config_loading import load_yaml_config
from crossmodal_ros.networks.config import ModelConfig


@dataclass(frozen=True)
class TrainConfig:
    """Loss weights and the optimisation loop."""

    seed: int = 0
    train_data: str = "datasets/synth/train"
    # More training datasets of the same preprocessing, read as one with train_data (e.g. the same
    # seeds at another tracker noise: corpus v2 and v3).
    extra_train_data: tuple[str, ...] = ()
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
    # Start from this checkpoint's weights (same architecture; a changed prior or loss is fine), not
    # its optimiser or step count; ignored when resuming.
    init_from: str = ""
    # Start the bev branch from this tracks-only (trajectory_only) checkpoint's weights with the
    # environment's terms at zero (``training.tracks_warm_start``); other branches start fresh.
    # Ignored when resuming; not together with init_from.
    init_tracks_from: str = ""
    # With init_tracks_from: keep the copied tracks-only weights fixed for the whole training (also
    # after a resume), so only the environment's terms and the other branches learn.
    freeze_tracks: bool = False
    log_every_steps: int = 50
    max_minutes: float = 0.0  # training minutes, counted across resumes; 0 = no wall-clock limit
    # Learning-rate schedule over the budget (``training.lr_schedule``): "constant" or "cosine"
    # (to lr * lr_final_fraction at the end of max_steps / max_minutes, whichever comes first).
    lr_schedule: str = "constant"
    lr_final_fraction: float = 0.05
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
    # Probability that a training window's BEV semantic-label channels are zeroed, as they are
    # on a stack without a semantic-label topic (most real stacks): the LiDAR branch learns
    # to work with and without them.
    semantic_dropout: float = 0.0
    # Mode-probability head (ModelConfig.mode_scorer): cross-entropy over ``mode_candidates``
    # decoded candidates (z = 0 and prior draws), target = the one closest to the truth at the
    # horizon; weight ``mode_score_weight``.
    mode_candidates: int = 6
    mode_score_weight: float = 1.0
    # Per-class weight of every loss term (AGENT_CLASSES order: car, truck, bus, pedestrian,
    # cyclist, unknown; empty = 1 for all). Pedestrians' errors are a few decimetres in a loss
    # dominated by cars' metres; weights ~ 1 / the class's Kalman-CV FDE make each class count by
    # its error relative to its kinematic baseline.
    class_loss_weights: tuple[float, ...] = ()
    # Where to train: "auto" (CUDA when available, else CPU), "cpu" or "cuda". Under torchrun the
    # backend is NCCL on CUDA and gloo on the CPU. ``mixed_precision`` (CUDA only): bfloat16 autocast.
    device: str = "auto"
    mixed_precision: bool = False


@dataclass(frozen=True)
class ExperimentConfig:
    """One training configuration file."""

    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


def load_experiment_config(path: str | Path, overrides: list[str] | None = None) -> ExperimentConfig:
    """Load ``config/train/<name>.yaml`` with ``section.key=value`` overrides."""
    return load_yaml_config(ExperimentConfig, path, overrides)
