"""A tiny generated split and a tiny model with a mode head, for tests of the tools that read
both (importable: pythonpath = test)."""

from __future__ import annotations

import shutil
from pathlib import Path

import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.networks.registry import build_model, resolve_model_config
from crossmodal_ros.sim.generation import GenerationConfig, generate_split

TINY = ModelConfig(cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                   encoder_hidden=(32,), decoder_hidden=(32,), mode_scorer=True)


def tiny_splits_and_checkpoint(root: Path, first: str, second: str, seed: int, inference: dict | None = None
                               ) -> Path:
    """One 7.2 s recording of ``seed`` (outside every corpus range) as ``root/first``, copied to
    ``root/second`` (another folder, e.g. "fitted on val, reported on test"), and a randomly
    initialised ``TINY`` checkpoint ``root/m.pt`` (carrying ``inference`` settings when given)."""
    generate_split(first, [seed], root / first, GenerationConfig(duration_s=7.2, num_agents=6, camera=False),
                   workers=1, progress=False)
    shutil.copytree(root / first, root / second)
    torch.manual_seed(0)
    inputs = InputsConfig()
    ckpt = make_checkpoint(build_model(TINY, inputs), resolve_model_config(TINY, inputs), inputs)
    if inference is not None:
        ckpt["inference"] = dict(inference)
    return save_checkpoint(root / "m.pt", ckpt)
