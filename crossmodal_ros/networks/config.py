"""Architecture configuration of the networks: a frozen dataclass loaded from YAML (the ``model``
section of ``config/train/<name>.yaml``) and stored in every checkpoint.

Units: every ``*_scale_m`` / ``*_scale_px`` divides positions before they enter a network
(metres for the top-down "bev" view, pixels for the frontal view).
"""

from __future__ import annotations

from dataclasses import dataclass

from crossmodal_ros.core.config_loading import config_from_dict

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


def model_config_from_dict(data: dict) -> ModelConfig:
    """Rebuild a :class:`ModelConfig` from a checkpoint's plain dict."""
    return config_from_dict(ModelConfig, data, where="checkpoint.model_config")
