"""A tiny model overfits one small batch: the loss falls a lot."""

import pytest
import torch

from crossmodal_ros.core.model_inputs import BevConfig, FrontalConfig, InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.config import TrainConfig
from crossmodal_ros.training.losses import LossWeights, total_loss
from crossmodal_ros.training.synthetic_batch import synthetic_batch

# small rasters keep the test fast; the networks take their sizes from the config
INPUTS = InputsConfig(bev=BevConfig(size_px=32, x_min_m=-8.0), frontal=FrontalConfig(width_px=64, height_px=24))
TINY = dict(cnn_channels=(4, 4, 8, 32), node_dim=32, gnn_dim=32, cond_dim=32, latent_dim=4, gnn_rounds=1,
            frontal_scale_px=8.0, encoder_hidden=(64,), decoder_hidden=(64, 64))


def overfit(variant: str, steps: int, diversity: float = 10.0, samples: int = 4, lr: float = 5e-3
            ) -> tuple[dict, dict]:
    torch.manual_seed(0)
    model = build_model(ModelConfig(variant=variant, **TINY), INPUTS)
    # accelerating agents: the constant-velocity prior of the decoder does not explain them
    batch = synthetic_batch(INPUTS, batch_size=2, num_agents=4, modalities=model.modalities,
                            with_rasters=model.spec.use_env, accel_mps2=2.0)
    weights = LossWeights.from_config(TrainConfig(diversity_weight=diversity), diversity_on=model.spec.diversity)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    first = None
    for _ in range(steps):
        loss, parts = total_loss(model(batch, num_samples=samples), weights, model.modalities)
        opt.zero_grad()
        loss.backward()
        opt.step()
        first = first or parts
    return first, parts


def test_full_model_loss_falls_on_one_batch():
    """Every component (CNNs, GNN, both CVAEs, cross terms, regulariser) trains together."""
    first, last = overfit("full", steps=80)
    assert last["total"] < 0.35 * first["total"], (first, last)
    assert last["bev/recon"] < 0.35 * first["bev/recon"], (first, last)
    assert last["frontal/recon"] < 0.35 * first["frontal/recon"], (first, last)


@pytest.mark.slow
def test_trajectory_only_overfits_one_batch():
    """Without the regulariser the reconstruction of one batch goes to almost zero."""
    first, last = overfit("trajectory_only", steps=200, diversity=0.0, samples=1)
    assert last["bev/recon"] < 0.05 * first["bev/recon"], (first, last)
