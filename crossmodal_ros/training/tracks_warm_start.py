"""Warm-start a model with rasters from a tracks-only model, its environment terms at zero.

On the v2 corpus the tracks-only model (``trajectory_only``) has beaten every LiDAR model trained
from scratch (`docs/results.md`): the rasters did not add what they cost. This gives the LiDAR branch
the tracks-only solution as its starting point. The bev branch's trajectory parts (node encoders,
GNN, CVAE, mode head) are copied from the tracks-only checkpoint, and every way the environment
reaches them starts at zero:

- ``F`` (Eq. 6, added to the GNN's node states): the CNNs' last layers, the 2-D CNN's last 1x1
  convolution and the 3-D CNN's ``merge_time``, weights and biases zeroed;
- ``Omega`` (Eq. 4, added to the target's step embeddings): ``omega_proj`` zeroed;
- the absolute raster position, a step feature the tracks-only model sees as zero: its columns of
  the target encoder's first layer zeroed.

So at step 0 the bev branch predicts exactly what the tracks-only model predicts, and training moves
the environment terms away from zero only as far as the loss pays for them (the zero-initialised
residual of ControlNet's "zero convolutions"). The other branches (the camera's) start from their
initialisation.

:func:`freeze_tracks_parts` (``train.freeze_tracks``) goes one step further: the copied weights stay
fixed for the whole training, so the environment can only add to the tracks-only solution (through
``F`` and ``Omega``), never move it (session 10's phase 2 trained them and drifted off it).
"""

from __future__ import annotations

import torch

from crossmodal_ros.networks.config import ModelConfig, model_config_from_dict
from crossmodal_ros.networks.node_encoders import TARGET_ABSOLUTE_COLUMNS

#: ``ModelConfig`` fields that change what the copied weights mean without changing a tensor's shape
#: (the kinematic prior the residual is added to, the frame, the decoder's basis, the scale).
MEANING_FIELDS: tuple[str, ...] = (
    "cv_residual", "prior", "prior_fit_steps", "prior_kalman_accel_psd_m2ps3", "prior_kalman_meas_std_m",
    "prior_kalman_adaptive_floor_m", "agent_frame", "agent_frame_min_speed_mps", "decoder_basis",
    "decoder_poly_degree", "bev_scale_m")


def check_same_meaning(tracks_model_config: dict, cfg: ModelConfig) -> None:
    """Raise ``ValueError`` naming the fields where the tracks-only checkpoint's model config (a
    checkpoint's plain dict, read as ``model_config_from_dict`` reads it: keys it predates take
    their defaults) and ``cfg`` differ in a ``MEANING_FIELDS`` entry: the weights would load and
    predict something else. An empty Kalman noise is filled in from the same file when either model
    is built, so it matches any."""
    theirs_cfg = model_config_from_dict(tracks_model_config)
    differ = []
    for name in MEANING_FIELDS:
        theirs, ours = getattr(theirs_cfg, name), getattr(cfg, name)
        if theirs != ours and theirs != () and ours != ():
            differ.append(f"{name}: checkpoint {theirs!r} != config {ours!r}")
    if differ:
        raise ValueError("train.init_tracks_from: the tracks-only model was trained with another " + "; ".join(differ))


def warm_start_from_tracks(model: torch.nn.Module, tracks_state_dict: dict[str, torch.Tensor],
                           modality: str = "bev") -> list[str]:
    """Copy ``tracks_state_dict``'s ``branches.bev.*`` weights (the tracks-only model's one branch)
    into ``model``'s ``branches.<modality>.*`` (a branch in metres: "bev" or "frontal_m"; the same
    sizes required) and zero the branch's environment terms (module docstring). Returns the
    model's names that were copied into. Raises ``ValueError`` when the checkpoint has no bev
    branch, a tensor's shape differs, or the model's branch has no environment encoder (use
    ``train.init_from`` for same-architecture starts)."""
    source_prefix, prefix = "branches.bev.", f"branches.{modality}."
    source = {prefix + k[len(source_prefix):]: v for k, v in tracks_state_dict.items() if k.startswith(source_prefix)}
    if not source:
        raise ValueError(f"the tracks-only checkpoint has no {source_prefix}* weights")
    branch = model.branches[modality]
    if branch.external is None:
        raise ValueError(f"the model's {modality} branch has no environment encoder to start at zero")
    own = model.state_dict()
    for name, tensor in source.items():
        if name not in own:
            raise ValueError(f"{name} of the tracks-only checkpoint is not in the model")
        if own[name].shape != tensor.shape:
            raise ValueError(f"{name}: checkpoint {tuple(tensor.shape)} != model {tuple(own[name].shape)}")
    with torch.no_grad():
        for name, tensor in source.items():
            own[name].copy_(tensor)
        for layer in (branch.external.cnn2d.sets[-1][-1], branch.external.cnn3d.merge_time,
                      branch.target_encoder.omega_proj):
            layer.weight.zero_()
            layer.bias.zero_()
        branch.target_encoder.mlp[0].weight[:, TARGET_ABSOLUTE_COLUMNS] = 0.0
    return sorted(source)


def freeze_tracks_parts(model: torch.nn.Module, modality: str = "bev") -> list[str]:
    """Set ``requires_grad = False`` on every parameter of the ``modality`` branch that the tracks-only
    model has, that is every one except the environment encoder's (``external``) and the ``Omega``
    projection's, so training changes only the environment's terms (and the other branches). The
    absolute raster position's columns stay at zero with the rest of the target encoder. Returns the
    frozen names (``branches.<modality>.*``). Raises ``ValueError`` when the branch has no
    environment encoder (nothing would be left to train in it)."""
    branch = model.branches[modality]
    if branch.external is None:
        raise ValueError(f"the model's {modality} branch has no environment encoder: nothing to train with the rest frozen")
    trainable = {id(p) for module in (branch.external, branch.target_encoder.omega_proj) for p in module.parameters()}
    frozen = []
    for name, param in branch.named_parameters():
        if id(param) not in trainable:
            param.requires_grad_(False)
            frozen.append(f"branches.{modality}.{name}")
    return sorted(frozen)
