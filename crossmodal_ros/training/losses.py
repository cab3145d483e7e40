"""Training objective (paper Eqs. 12 and 14):

    L_total = sum_m [ KL(q_m(z | y_m, c_m) || N(0, I)) + min_n ||y_m - y_hat_m,n||^2 ]
              + lambda * sum_m K_max,m  +  cross-modal terms

- KL of a diagonal Gaussian against N(0, I), summed over latent dimensions.
- Reconstruction: the negative log-likelihood of a unit-variance Gaussian decoder up to a
  constant, i.e. the squared L2 error summed over the valid future steps (normalised units),
  taken for the best of the N posterior samples (the paper: "we find y_hat_n of the mode n
  that best reconstructs the ground truth").
- Diversity regulariser: K_ij = exp(-D(y_hat_i, y_hat_j) / (2 sigma_G^2)) with D the mean
  over valid steps of the squared L2 distance between samples i != j; K_max is the largest
  over pairs, per target; lambda = 10.
- Cross terms (shared embedding): decoder m reconstructs y_m from z ~ q_m' (best of N).
- The regulariser is K_max *with* best-of-N reconstruction (paper Eq. 14 and the sentence after
  it); without it (variant ``no_reg``) training is a plain CVAE: one posterior sample, no K_max.
- Not in the paper: the mode-probability head's cross-entropy (weight ``mode_score``): over M
  candidates decoded from z = 0 and prior draws, the target is the candidate whose position at
  the last valid future step is closest to the truth (what brier-minFDE asks of a probability).
- Not in the paper: the z = 0 term, the squared error of the decoder at the prior's mode z = 0
  (weight ``zero_z``). N = 1 predictions use z = 0; best-of-N training alone makes z = 0 an
  arbitrary member of the sample set, this term makes it the conditional-mean guess.

Every term is averaged over the targets that have a valid future in that view.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from crossmodal_ros.training.config import TrainConfig


def kl_standard_normal(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, diag(exp(logvar))) || N(0, I)) summed over the last dimension."""
    return 0.5 * (torch.exp(logvar) + mu.square() - 1.0 - logvar).sum(-1)


def sample_errors(pred: torch.Tensor, target: torch.Tensor, step_mask: torch.Tensor) -> torch.Tensor:
    """Squared L2 error summed over valid steps: pred (..., N, T, 2), target (..., T, 2),
    step_mask (..., T) -> (..., N)."""
    sq = (pred - target.unsqueeze(-3)).square().sum(-1)  # (..., N, T)
    return (sq * step_mask.unsqueeze(-2).to(sq.dtype)).sum(-1)


def best_of_n(errors: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., N) errors -> (smallest error (...), index of the best sample (...))."""
    best, idx = errors.min(dim=-1)
    return best, idx


def max_pairwise_similarity(pred: torch.Tensor, step_mask: torch.Tensor, sigma_g: float) -> torch.Tensor:
    """K_max over sample pairs i != j: pred (..., N, T, 2), step_mask (..., T) -> (...).
    Zero for N < 2."""
    n = pred.shape[-3]
    if n < 2:
        return pred.new_zeros(pred.shape[:-3])
    diff = pred.unsqueeze(-3) - pred.unsqueeze(-4)  # (..., N, N, T, 2)
    sq = diff.square().sum(-1)  # (..., N, N, T)
    w = step_mask.to(sq.dtype).unsqueeze(-2).unsqueeze(-2)
    dist = (sq * w).sum(-1) / w.sum(-1).clamp(min=1.0)  # (..., N, N)
    sim = torch.exp(-dist / (2.0 * sigma_g**2))
    eye = torch.eye(n, dtype=torch.bool, device=pred.device)
    sim = sim.masked_fill(eye, float("-inf"))
    return sim.flatten(-2).max(dim=-1).values


def final_step_errors(pred: torch.Tensor, target: torch.Tensor, step_mask: torch.Tensor) -> torch.Tensor:
    """L2 error at each target's last valid step: pred (..., M, T, 2), target (..., T, 2),
    step_mask (..., T) -> (..., M) (zero for targets without a valid step)."""
    steps = torch.arange(step_mask.shape[-1], device=step_mask.device).expand_as(step_mask)
    last = torch.where(step_mask, steps, torch.zeros_like(steps)).max(-1).values  # (...)
    idx = last.reshape(*last.shape, 1, 1, 1).expand(*pred.shape[:-2], 1, 2)
    at_last = torch.gather(pred, -2, idx).squeeze(-2)  # (..., M, 2)
    truth = torch.gather(target, -2, last.reshape(*last.shape, 1, 1).expand(*target.shape[:-2], 1, 2))
    return (at_last - truth).norm(dim=-1)


def mode_score_loss(logits: torch.Tensor, candidates: torch.Tensor, target: torch.Tensor, step_mask: torch.Tensor,
                    agent_mask: torch.Tensor) -> torch.Tensor:
    """Cross-entropy of the mode-probability head: ``logits`` (..., M) against the index of the
    candidate (..., M, T, 2) closest to ``target`` (..., T, 2) at the last valid step."""
    best = final_step_errors(candidates, target, step_mask).argmin(-1)
    ce = torch.nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]), best.reshape(-1), reduction="none")
    return _masked_mean(ce.reshape(best.shape), agent_mask)


def _masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    m = mask.to(values.dtype)
    return (values * m).sum() / m.sum().clamp(min=1e-6)  # m: a bool mask or per-agent weights


@dataclass(frozen=True)
class LossWeights:
    """Resolved loss weights of one training run."""

    kl: float = 1.0
    recon: float = 1.0
    diversity: float = 10.0
    sigma_g: float = 0.02
    cross: float = 1.0
    modality: tuple[float, ...] = (1.0, 1.0)
    zero_z: float = 0.0
    samples: int = 10  # posterior samples per target in training (1 without the regulariser)
    mode_candidates: int = 0  # candidates the mode-probability head is trained on (0 = no head term)
    mode_score: float = 1.0
    class_weights: tuple[float, ...] = ()  # per AGENT_CLASSES entry: each agent's terms count this much

    @staticmethod
    def from_config(train_cfg: TrainConfig, diversity_on: bool = True) -> "LossWeights":
        """The weights of ``train_cfg``; ``diversity_on=False`` (variant ``no_reg``) drops the
        whole regulariser: K_max (lambda = 0) and best-of-N (one posterior sample)."""
        return LossWeights(kl=train_cfg.kl_weight, recon=train_cfg.recon_weight,
                           diversity=train_cfg.diversity_weight if diversity_on else 0.0,
                           sigma_g=train_cfg.sigma_g, cross=train_cfg.cross_weight,
                           modality=tuple(train_cfg.modality_weights), zero_z=train_cfg.zero_z_weight,
                           samples=train_cfg.train_samples if diversity_on else 1,
                           mode_candidates=train_cfg.mode_candidates, mode_score=train_cfg.mode_score_weight,
                           class_weights=tuple(train_cfg.class_loss_weights))


def agent_weights(class_ids: torch.Tensor, class_weights: tuple[float, ...]) -> torch.Tensor | None:
    """(B, K) weight of each agent's loss terms from its class (``AGENT_CLASSES`` order; ids out of
    range get the last entry), or None without class weights."""
    if not class_weights:
        return None
    table = torch.tensor(class_weights, dtype=torch.float32, device=class_ids.device)
    return table[class_ids.clamp(0, len(class_weights) - 1)]


def total_loss(outputs: dict, weights: LossWeights, modalities: tuple[str, ...],
               class_ids: torch.Tensor | None = None) -> tuple[torch.Tensor, dict[str, float]]:
    """The scalar objective of :meth:`SharedCrossModalModel.forward`'s outputs and a dict of
    its parts (floats, for logging). With ``weights.class_weights`` and the batch's ``class_ids``
    (B, K), every term is a weighted mean over agents."""
    total = None
    parts: dict[str, float] = {}
    aw = agent_weights(class_ids, weights.class_weights) if class_ids is not None else None

    def weighted(mask: torch.Tensor) -> torch.Tensor:
        return mask if aw is None else mask.to(aw.dtype) * aw

    for i, m in enumerate(modalities):
        v = outputs["views"][m]
        w_m = weights.modality[i] if i < len(weights.modality) else 1.0
        mask = weighted(v["agent_mask"])
        kl = _masked_mean(kl_standard_normal(v["mu"], v["logvar"]), mask)
        recon = _masked_mean(best_of_n(sample_errors(v["pred"], v["target"], v["step_mask"]))[0], mask)
        term = weights.kl * kl + weights.recon * recon
        parts[f"{m}/kl"], parts[f"{m}/recon"] = float(kl.detach()), float(recon.detach())
        if weights.zero_z > 0 and "pred_zero" in v:
            recon0 = _masked_mean(sample_errors(v["pred_zero"], v["target"], v["step_mask"])[..., 0], mask)
            term = term + weights.zero_z * recon0
            parts[f"{m}/recon_z0"] = float(recon0.detach())
        if weights.mode_score > 0 and "mode_logits" in v:
            ce = mode_score_loss(v["mode_logits"], v["mode_candidates"], v["target"], v["step_mask"], mask)
            term = term + weights.mode_score * ce
            parts[f"{m}/mode_ce"] = float(ce.detach())
        if weights.diversity > 0:
            kmax = _masked_mean(max_pairwise_similarity(v["pred"], v["step_mask"], weights.sigma_g), mask)
            term = term + weights.diversity * kmax
            parts[f"{m}/kmax"] = float(kmax.detach())
        total = w_m * term if total is None else total + w_m * term
    for name, v in outputs.get("cross", {}).items():
        recon = _masked_mean(best_of_n(sample_errors(v["pred"], v["target"], v["step_mask"]))[0],
                             weighted(v["agent_mask"]))
        total = total + weights.cross * weights.recon * recon
        parts[f"cross/{name}"] = float(recon.detach())
    parts["total"] = float(total.detach())
    return total, parts
