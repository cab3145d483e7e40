"""Unbatched synthetic windows and their collate function, for tests that run the training loop
(importable: pythonpath = test)."""

from __future__ import annotations

import numpy as np
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.training.synthetic_batch import synthetic_batch


class WindowList(torch.utils.data.Dataset):
    """``n`` unbatched numpy windows of 4 agents cut from one synthetic batch of ``seed``; tracks only
    unless ``rasters`` (then both views' rasters too)."""

    def __init__(self, n: int, seed: int, rasters: bool = False, inputs: InputsConfig = InputsConfig()):
        kinds = dict(modalities=("bev", "frontal"), with_rasters=True) if rasters else \
            dict(modalities=("bev",), with_rasters=False)
        b = synthetic_batch(inputs, batch_size=n, num_agents=4, seed=seed, **kinds)
        self.items = [{k: v[i].numpy() for k, v in b.items()} for i in range(n)]

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        return self.items[i]


def collate(items):
    """Stack unbatched numpy windows into a batch of tensors."""
    return {k: torch.from_numpy(np.stack([it[k] for it in items])) for k in items[0]}
