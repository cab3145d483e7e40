"""Loss pieces on hand-computed values."""

import math

import torch

from crossmodal_ros.training.config import TrainConfig
from crossmodal_ros.training.losses import (
    LossWeights,
    best_of_n,
    kl_standard_normal,
    max_pairwise_similarity,
    sample_errors,
    total_loss,
)


def test_kl_of_known_gaussians():
    # KL(N(mu, s^2) || N(0, 1)) = 0.5 (s^2 + mu^2 - 1 - ln s^2), summed over dims
    mu = torch.tensor([[0.0, 0.0], [1.0, -2.0]])
    logvar = torch.tensor([[0.0, 0.0], [math.log(4.0), math.log(0.25)]])
    kl = kl_standard_normal(mu, logvar)
    expected_2 = 0.5 * (4.0 + 1.0 - 1.0 - math.log(4.0)) + 0.5 * (0.25 + 4.0 - 1.0 - math.log(0.25))
    assert torch.allclose(kl, torch.tensor([0.0, expected_2]), atol=1e-6)


def test_kmax_of_known_trajectories():
    t = 4
    a = torch.zeros(t, 2)
    b = torch.zeros(t, 2)
    b[:, 0] = 1.0  # distance 1 at every step: D = 1
    c = torch.zeros(t, 2)
    c[:, 1] = 3.0  # distance 3 from a: D = 9; from b: D = 10
    pred = torch.stack([a, b, c]).unsqueeze(0)  # (1, N=3, T, 2)
    mask = torch.ones(1, t, dtype=torch.bool)
    sigma = 0.5
    kmax = max_pairwise_similarity(pred, mask, sigma)
    assert torch.allclose(kmax, torch.tensor([math.exp(-1.0 / (2 * sigma**2))]), atol=1e-6)
    # identical samples are maximally similar; a single sample has no pair
    same = torch.stack([a, a]).unsqueeze(0)
    assert torch.allclose(max_pairwise_similarity(same, mask, sigma), torch.tensor([1.0]))
    assert max_pairwise_similarity(pred[:, :1], mask, sigma).item() == 0.0
    # masked steps are ignored: a difference only at a masked step counts for nothing
    d = a.clone()
    d[-1, 0] = 100.0
    mask2 = torch.tensor([[True, True, True, False]])
    assert torch.allclose(max_pairwise_similarity(torch.stack([a, d]).unsqueeze(0), mask2, sigma), torch.tensor([1.0]))


def test_best_of_n_selection():
    target = torch.zeros(1, 3, 2)
    pred = torch.zeros(1, 3, 3, 2)
    pred[0, 0] += 2.0  # error 3 steps * 8 = 24
    pred[0, 1, :, 0] = 0.5  # error 3 * 0.25 = 0.75  <- best
    pred[0, 2, :, 1] = -1.0  # error 3
    mask = torch.ones(1, 3, dtype=torch.bool)
    errors = sample_errors(pred, target, mask)
    assert torch.allclose(errors, torch.tensor([[24.0, 0.75, 3.0]]))
    best, idx = best_of_n(errors)
    assert idx.item() == 1 and math.isclose(best.item(), 0.75)


def test_total_loss_combines_terms():
    b, k, n, t, zd = 1, 2, 2, 3, 4
    view = {
        "pred": torch.zeros(b, k, n, t, 2), "target": torch.ones(b, k, t, 2),
        "step_mask": torch.ones(b, k, t, dtype=torch.bool), "agent_mask": torch.tensor([[True, False]]),
        "mu": torch.zeros(b, k, zd), "logvar": torch.zeros(b, k, zd),
    }
    loss, parts = total_loss({"views": {"bev": view}, "cross": {}}, LossWeights(diversity=10.0, sigma_g=1.0), ("bev",))
    # recon: 3 steps * (1 + 1) = 6; KL 0; identical samples K_max = 1 -> 10
    assert math.isclose(loss.item(), 16.0, rel_tol=1e-6)
    assert parts["bev/recon"] == 6.0 and parts["bev/kmax"] == 1.0


def test_zero_z_term_adds_the_error_of_the_z0_prediction():
    b, k, n, t, zd = 1, 1, 2, 2, 3
    view = {
        "pred": torch.ones(b, k, n, t, 2), "target": torch.ones(b, k, t, 2),
        "pred_zero": torch.full((b, k, 1, t, 2), 3.0),
        "step_mask": torch.ones(b, k, t, dtype=torch.bool), "agent_mask": torch.ones(b, k, dtype=torch.bool),
        "mu": torch.zeros(b, k, zd), "logvar": torch.zeros(b, k, zd),
    }
    loss, parts = total_loss({"views": {"bev": view}, "cross": {}}, LossWeights(diversity=0.0, zero_z=0.5), ("bev",))
    # best-of-N recon 0, KL 0; z = 0 error: 2 steps * (2^2 + 2^2) = 16, weighted 0.5 -> 8
    assert parts["bev/recon_z0"] == 16.0 and math.isclose(loss.item(), 8.0, rel_tol=1e-6)


def test_without_the_regulariser_training_is_a_plain_cvae():
    cfg = TrainConfig(train_samples=10, diversity_weight=10.0, zero_z_weight=1.0)
    with_reg = LossWeights.from_config(cfg, diversity_on=True)
    without = LossWeights.from_config(cfg, diversity_on=False)
    assert (with_reg.samples, with_reg.diversity) == (10, 10.0)
    assert (without.samples, without.diversity) == (1, 0.0)  # one posterior sample: no best-of-N
    assert without.zero_z == with_reg.zero_z == 1.0


def test_class_weights_make_every_term_a_weighted_mean_over_agents():
    b, k, n, t, zd = 1, 2, 1, 1, 2
    target = torch.zeros(b, k, t, 2)
    pred = torch.zeros(b, k, n, t, 2)
    pred[0, 0, 0, 0, 0] = 1.0  # a car, squared error 1
    pred[0, 1, 0, 0, 0] = 2.0  # a pedestrian, squared error 4
    view = {"pred": pred, "target": target, "step_mask": torch.ones(b, k, t, dtype=torch.bool),
            "agent_mask": torch.ones(b, k, dtype=torch.bool), "mu": torch.zeros(b, k, zd), "logvar": torch.zeros(b, k, zd)}
    outputs = {"views": {"bev": view}, "cross": {}}
    class_ids = torch.tensor([[0, 3]])
    plain = LossWeights(diversity=0.0, class_weights=())
    weighted = LossWeights(diversity=0.0, class_weights=(0.5, 1.0, 1.0, 3.0, 1.0, 1.0))
    assert total_loss(outputs, plain, ("bev",), class_ids)[1]["bev/recon"] == 2.5  # (1 + 4) / 2
    assert math.isclose(total_loss(outputs, weighted, ("bev",), class_ids)[1]["bev/recon"], (0.5 * 1 + 3 * 4) / 3.5,
                        rel_tol=1e-6)  # float32
    assert LossWeights.from_config(TrainConfig(class_loss_weights=(1.0, 2.0))).class_weights == (1.0, 2.0)
