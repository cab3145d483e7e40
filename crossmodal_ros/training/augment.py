"""Training-time input augmentation."""

from __future__ import annotations

import torch

from crossmodal_ros.networks.registry import BEV_GEOMETRY_CHANNELS


def drop_semantic_channels(batch: dict[str, torch.Tensor], probability: float,
                           generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
    """A copy of ``batch`` whose ``bev_static`` semantic-label channels (those after the
    point-cloud geometry channels) are zero for each window with ``probability``: what the
    node builds when no semantic-label topic exists. The batch is returned unchanged when
    ``probability`` is 0 or it has no such channels."""
    static = batch.get("bev_static")
    if probability <= 0 or static is None or static.shape[1] <= BEV_GEOMETRY_CHANNELS:
        return batch
    drop = torch.rand(static.shape[0], generator=generator) < probability
    if not bool(drop.any()):
        return batch
    static = static.clone()
    static[drop, BEV_GEOMETRY_CHANNELS:] = 0
    return {**batch, "bev_static": static}
