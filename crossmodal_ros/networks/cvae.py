"""Per-modality CVAE encoder q_m(z | y_m, c_m) and decoder p_m(y_m | z, c_m) (paper §3.2,
supp. "Cross-Modal Embedding").

Conditioning: every hidden layer sees ``c_m`` by **concatenation**,
``h_(l+1) = act(W_l [h_l, c_m] + b_l)``, implemented as ``W_h h_l + W_c c_m`` so the ``c``
projection is computed once per target and broadcast over the N latent samples. The output
layer is a plain linear layer. The encoder uses leaky ReLU and the decoder ReLU, as the
supplementary. The encoder returns the mean and the **log-variance** of a diagonal Gaussian
(the paper says "standard deviation"; log-variance is the numerically stable equivalent).

Trajectories enter and leave as normalised offsets from the last observed position,
flattened to (..., T_pred * 2). The encoder also receives the future-valid mask so that
missing target steps (zero-filled) are distinguishable from a zero offset.

All modalities share one latent space: the same ``latent_dim`` and prior N(0, I); the
cross-modal loss terms (training/losses.py) tie the posteriors of the views together.
"""

from __future__ import annotations

import torch
from torch import nn

LOGVAR_MIN, LOGVAR_MAX = -12.0, 6.0


class ConditionedMLP(nn.Module):
    """``in_dim -> hidden... -> out_dim``; each hidden layer conditioned on c by concatenation."""

    def __init__(self, in_dim: int, cond_dim: int, hidden: tuple[int, ...], out_dim: int,
                 activation: type[nn.Module] = nn.ReLU):
        super().__init__()
        sizes = [in_dim] + list(hidden)
        self.h_layers = nn.ModuleList(nn.Linear(sizes[i], sizes[i + 1]) for i in range(len(hidden)))
        self.c_layers = nn.ModuleList(nn.Linear(cond_dim, sizes[i + 1], bias=False) for i in range(len(hidden)))
        self.out = nn.Linear(sizes[-1], out_dim)
        self.act = activation()

    def forward(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """``x`` (..., [N,] in_dim) and ``c`` (..., cond_dim); when ``x`` has one more leading
        dimension than ``c`` (the samples), ``c`` is broadcast over it."""
        extra = x.dim() - c.dim()
        h = x
        for lin_h, lin_c in zip(self.h_layers, self.c_layers):
            cc = lin_c(c)
            for _ in range(extra):
                cc = cc.unsqueeze(-2)
            h = self.act(lin_h(h) + cc)
        return self.out(h)


class PosteriorEncoder(nn.Module):
    """q_m(z | y_m, c_m): (B, K, T, 2) normalised future offsets + (B, K, T) valid + c
    -> (mu, logvar) each (B, K, latent_dim)."""

    def __init__(self, pred_steps: int, cond_dim: int, hidden: tuple[int, ...], latent_dim: int):
        super().__init__()
        self.net = ConditionedMLP(pred_steps * 3, cond_dim, hidden, 2 * latent_dim, nn.LeakyReLU)
        self.latent_dim = latent_dim

    def forward(self, future_n: torch.Tensor, future_valid: torch.Tensor, c: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        v = future_valid.to(future_n.dtype)
        x = torch.cat([(future_n * v.unsqueeze(-1)).flatten(-2), v], dim=-1)
        out = self.net(x, c)
        mu, logvar = out[..., : self.latent_dim], out[..., self.latent_dim:]
        return mu, logvar.clamp(LOGVAR_MIN, LOGVAR_MAX)


def polynomial_basis(pred_steps: int, degree: int) -> torch.Tensor:
    """(T, degree) basis ``(t / T)^d`` for future steps t = 1..T and d = 1..degree: every
    combination is zero at the present (t = 0) and smooth in t."""
    t = torch.arange(1, pred_steps + 1, dtype=torch.float32) / pred_steps
    return torch.stack([t**d for d in range(1, degree + 1)], dim=-1)


class TrajectoryDecoder(nn.Module):
    """p_m(y_m | z, c_m): z (B, K, N, latent) + c (B, K, cond) -> (B, K, N, T, 2) normalised
    offsets from the last observed position.

    ``basis="steps"``: the MLP outputs one offset per future step (paper). ``"polynomial"``: it
    outputs ``poly_degree`` coefficients per axis of :func:`polynomial_basis`, so a decoded
    trajectory cannot zig-zag from step to step whatever z is."""

    def __init__(self, pred_steps: int, cond_dim: int, hidden: tuple[int, ...], latent_dim: int,
                 basis: str = "steps", poly_degree: int = 4):
        super().__init__()
        self.pred_steps = pred_steps
        if basis == "polynomial":
            self.register_buffer("basis", polynomial_basis(pred_steps, poly_degree), persistent=False)
            out_dim = poly_degree * 2
        elif basis == "steps":
            self.basis = None
            out_dim = pred_steps * 2
        else:
            raise ValueError(f"unknown decoder basis {basis!r}")
        self.net = ConditionedMLP(latent_dim, cond_dim, hidden, out_dim, nn.ReLU)

    def forward(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        out = self.net(z, c)
        if self.basis is None:
            return out.reshape(*out.shape[:-1], self.pred_steps, 2)
        coeffs = out.reshape(*out.shape[:-1], 2, -1)  # (..., 2, degree)
        return torch.einsum("td,...ad->...ta", self.basis, coeffs)


class ModeScorer(nn.Module):
    """Mode-probability head: candidate trajectories (B, K, M, T, 2) in the decoder's output space
    (normalised residual offsets, target frame) + c (B, K, cond) -> logits (B, K, M). A softmax
    over a target's M candidates is the probability that each is the one closest to the truth
    at the horizon (trained with cross-entropy, training/losses.py)."""

    def __init__(self, pred_steps: int, cond_dim: int, hidden: tuple[int, ...] = (64, 64)):
        super().__init__()
        self.net = ConditionedMLP(pred_steps * 2, cond_dim, hidden, 1, nn.ReLU)

    def forward(self, candidates: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        return self.net(candidates.flatten(-2), c).squeeze(-1)
