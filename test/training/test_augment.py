"""Semantic-channel dropout: what the node builds without a semantic-label topic."""

import torch

from crossmodal_ros.networks.registry import BEV_GEOMETRY_CHANNELS
from crossmodal_ros.training.augment import drop_semantic_channels


def _batch():
    return {"bev_static": torch.ones(4, BEV_GEOMETRY_CHANNELS + 2, 3, 3), "past_valid": torch.ones(4, 1, 5, dtype=torch.bool)}


def test_probability_one_zeroes_every_semantic_channel_and_keeps_geometry():
    out = drop_semantic_channels(_batch(), 1.0)["bev_static"]
    assert torch.all(out[:, BEV_GEOMETRY_CHANNELS:] == 0)
    assert torch.all(out[:, :BEV_GEOMETRY_CHANNELS] == 1)


def test_probability_zero_returns_the_batch_itself():
    batch = _batch()
    assert drop_semantic_channels(batch, 0.0) is batch


def test_the_input_batch_is_not_modified():
    batch = _batch()
    drop_semantic_channels(batch, 1.0)
    assert torch.all(batch["bev_static"] == 1)


def test_half_of_many_windows_are_dropped():
    batch = {"bev_static": torch.ones(2000, BEV_GEOMETRY_CHANNELS + 1, 1, 1)}
    out = drop_semantic_channels(batch, 0.5, torch.Generator().manual_seed(0))["bev_static"]
    dropped = (out[:, BEV_GEOMETRY_CHANNELS] == 0).float().mean()
    assert 0.45 < float(dropped) < 0.55
