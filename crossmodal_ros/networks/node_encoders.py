"""Node-feature encoders (paper §3.1 "Input Layer for Node Features", Eqs. 4-5).

- :class:`TargetNodeEncoder`: ``U^k = MLP(x^k)``, ``h^k_{t+1} = LSTM(U^k_t + Omega_{x^k_tau}, h^k_t)``;
  the last hidden state is ``h^k_(0)``.
- :class:`NeighbourNodeEncoder`: ``V^j = MLP(x^k - x^j)``, ``h^j_{t+1} = LSTM(V^j_t, h^j_t)``;
  one pass for all (target, neighbour) pairs.

Per-step input features (all normalised by the modality scale, see
:func:`target_step_features` / :func:`relative_step_features`) are built by the model; the
encoders only see tensors. ``Omega`` (channels[2] of CNN_2D) is projected to ``node_dim`` by
a linear layer before it is added (the paper adds both at 512 channels).
"""

from __future__ import annotations

import torch
from torch import nn

#: Per-step feature sizes.
TARGET_STEP_FEATURES = 7  # offset to last obs (2), step displacement (2), absolute (2), valid (1)
#: Where the absolute raster position sits among them (zero in the tracks-only variant).
TARGET_ABSOLUTE_COLUMNS = slice(4, 6)
RELATIVE_STEP_FEATURES = 5  # x^k - x^j (2), its step change (2), both valid (1)


def make_mlp(sizes: list[int], activation: type[nn.Module] = nn.ReLU, last_activation: bool = False) -> nn.Sequential:
    """Fully connected layers ``sizes[0] -> ... -> sizes[-1]`` with ``activation`` between."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or last_activation:
            layers.append(activation())
    return nn.Sequential(*layers)


def target_step_features(past_n: torch.Tensor, last_n: torch.Tensor, abs_n: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """(B, K, T, 2) normalised filled past, (B, K, 2) normalised last observed position,
    (B, K, T, 2) normalised absolute raster position, (B, K, T) valid -> (B, K, T, 7)."""
    rel = past_n - last_n.unsqueeze(-2)
    step = torch.diff(past_n, dim=-2, prepend=past_n[..., :1, :])
    return torch.cat([rel, step, abs_n, valid.unsqueeze(-1).to(past_n.dtype)], dim=-1)


def relative_step_features(past_n: torch.Tensor, valid: torch.Tensor, neighbor_idx: torch.Tensor) -> torch.Tensor:
    """``x^k - x^j`` for every target k and neighbour j = neighbor_idx[k, m] (index -1 = pad,
    features zero) -> (B, K, M, T, 5)."""
    b, k, t, _ = past_n.shape
    m = neighbor_idx.shape[-1]
    idx = neighbor_idx.clamp(min=0)
    gathered = torch.gather(past_n.unsqueeze(1).expand(b, k, k, t, 2), 2,
                            idx.reshape(b, k, m, 1, 1).expand(b, k, m, t, 2))  # (B, K, M, T, 2)
    valid_j = torch.gather(valid.unsqueeze(1).expand(b, k, k, t), 2, idx.reshape(b, k, m, 1).expand(b, k, m, t))
    rel = past_n.unsqueeze(2) - gathered
    step = torch.diff(rel, dim=-2, prepend=rel[..., :1, :])
    both = (valid.unsqueeze(2) & valid_j & (neighbor_idx >= 0).unsqueeze(-1)).to(past_n.dtype)
    out = torch.cat([rel, step, both.unsqueeze(-1)], dim=-1)
    return out * (neighbor_idx >= 0).to(past_n.dtype).reshape(b, k, m, 1, 1)


class TargetNodeEncoder(nn.Module):
    """(B, K, T, 7) step features + (B, K, C_omega) Omega -> ``h^k_(0)`` (B, K, node_dim)."""

    def __init__(self, node_dim: int, mlp_layers: int, omega_channels: int):
        super().__init__()
        self.mlp = make_mlp([TARGET_STEP_FEATURES] + [node_dim] * mlp_layers)
        self.omega_proj = nn.Linear(omega_channels, node_dim) if omega_channels > 0 else None
        self.lstm = nn.LSTM(node_dim, node_dim, batch_first=True)

    def forward(self, step_features: torch.Tensor, omega: torch.Tensor | None) -> torch.Tensor:
        b, k, t, f = step_features.shape
        u = self.mlp(step_features)  # (B, K, T, d)
        if omega is not None and self.omega_proj is not None:
            u = u + self.omega_proj(omega).unsqueeze(-2)
        _, (h, _) = self.lstm(u.reshape(b * k, t, -1))
        return h[-1].reshape(b, k, -1)


class NeighbourNodeEncoder(nn.Module):
    """(B, K, M, T, 5) relative step features -> ``h^j_(0)`` (B, K, M, node_dim)."""

    def __init__(self, node_dim: int, mlp_layers: int):
        super().__init__()
        self.mlp = make_mlp([RELATIVE_STEP_FEATURES] + [node_dim] * mlp_layers)
        self.lstm = nn.LSTM(node_dim, node_dim, batch_first=True)

    def forward(self, rel_features: torch.Tensor) -> torch.Tensor:
        b, k, m, t, f = rel_features.shape
        v = self.mlp(rel_features).reshape(b * k * m, t, -1)
        _, (h, _) = self.lstm(v)
        return h[-1].reshape(b, k, m, -1)
