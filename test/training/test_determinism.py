"""Same seed, same model, same losses and same samples."""

import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.networks.config import ModelConfig
from crossmodal_ros.training.config import TrainConfig
from crossmodal_ros.training.losses import LossWeights, total_loss
from crossmodal_ros.training.synthetic_batch import synthetic_batch

INPUTS = InputsConfig()
TINY = ModelConfig(cnn_channels=(4, 8, 8, 16), node_dim=16, gnn_dim=16, cond_dim=16, latent_dim=4,
                   encoder_hidden=(32,), decoder_hidden=(32,))


def run(seed: int):
    torch.manual_seed(seed)
    model = build_model(TINY, INPUTS)
    batch = synthetic_batch(INPUTS, seed=seed)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    weights = LossWeights.from_config(TrainConfig())
    losses = []
    for _ in range(3):
        loss, _ = total_loss(model(batch, num_samples=3), weights, model.modalities)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    model.eval()
    samples = model.predict(batch, "bev", 5, generator=torch.Generator().manual_seed(seed))[0]
    return losses, samples


def test_seeded_runs_are_identical():
    a_losses, a_samples = run(3)
    b_losses, b_samples = run(3)
    assert a_losses == b_losses
    assert torch.equal(a_samples, b_samples)
    c_losses, _ = run(4)
    assert c_losses != a_losses
