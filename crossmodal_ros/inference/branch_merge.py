"""One checkpoint from the branches of two: each modality branch from the model that predicts it best.

At inference a modality branch of :class:`~crossmodal_ros.networks.model.SharedCrossModalModel`
predicts from its own inputs alone (its encoders, GNN, decoder and mode head; the cross-modal terms
act in training only), so two checkpoints of one architecture and one preprocessing can lend each
other branches. Session 11 ships the LiDAR branch of one training and the camera branch of another
this way (``docs/model.md`` 38).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from crossmodal_ros.inference.checkpoint import check_preprocessing, without_resume_state
from crossmodal_ros.networks.config import ModelConfig, model_config_from_dict


def merge_branches(base: dict[str, Any], donor: dict[str, Any], modalities: tuple[str, ...],
                   donor_label: str) -> dict[str, Any]:
    """A copy of checkpoint ``base`` whose ``branches.<m>.*`` weights, for each ``m`` in
    ``modalities``, are ``donor``'s; everything else (the other branches, the inference settings,
    the metrics and recipe) is ``base``'s, without its resume state. A modality ``base`` does not
    have is added (to its ``model_config["modalities"]`` too), as session 20 adds the camera branch
    in metres (``frontal_m``) to the default. ``branch_sources`` records ``{m: donor_label}``.
    Raises ``ValueError`` when the two differ in model configuration (but for the modalities) or
    preprocessing, or a branch is missing from the donor or has other tensors than base's. Each
    model config is read as ``model_config_from_dict`` reads it: a field one checkpoint predates
    takes its default."""
    a, b = model_config_from_dict(base["model_config"]), model_config_from_dict(donor["model_config"])
    diffs = sorted(f.name for f in dataclasses.fields(ModelConfig)
                   if f.name != "modalities" and getattr(a, f.name) != getattr(b, f.name))
    if diffs:
        raise ValueError(f"the two checkpoints' model configurations differ: {', '.join(diffs)}")
    check_preprocessing(base["inputs_config"], donor["inputs_config"])
    state = dict(base["state_dict"])
    added = []
    for m in modalities:
        prefix = f"branches.{m}."
        own = {k for k in state if k.startswith(prefix)}
        lent = {k: v for k, v in donor["state_dict"].items() if k.startswith(prefix)}
        if m not in b.modalities or not lent or (m in a.modalities and set(lent) != own):
            raise ValueError(f"branch {m!r} is not in both checkpoints with the same tensors")
        if m not in a.modalities:
            added.append(m)
        state.update({k: v.clone() for k, v in lent.items()})
    merged = without_resume_state(base)
    merged["state_dict"] = state
    if added:
        merged["model_config"] = {**base["model_config"], "modalities": [*a.modalities, *added]}
    merged["branch_sources"] = {**base.get("branch_sources", {}), **{m: donor_label for m in modalities}}
    return merged
