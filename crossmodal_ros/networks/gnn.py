"""GNN with a graph-level target (paper §3.1 "GNN Layer", Eq. 7-8).

For every target k (all targets of all windows at once, no per-agent loop):

    m^k_(l+1) = mean_{(i, j) valid pairs} MLP([h^i_(l) + f^i, h^j_(l) + f^j, h^k_(l)])
    h^k_(l+1) = ReLU(m^k_(l+1)),    c^k = MLP_R(h^k_(L))

Interpretations (docs/model.md):
- the node set of target k is {k} plus its M nearest neighbours (``neighbor_idx``), and pairs
  are all ordered pairs (i, j) of valid nodes of that set, i = j included. Including k keeps
  the message defined when an agent has no neighbour (and is the whole graph in the no-Soc
  variant: the single pair (k, k));
- only the target's state is updated (graph-level target); neighbour states stay
  ``h^j_(0)``; the target's own entry uses its current ``h^k_(l)``;
- the sum over pairs is normalised by the number of valid pairs (a mean) so that the scale
  does not depend on the neighbour count;
- the message MLP has ``gnn_mlp_layers`` layers of width ``gnn_dim`` whose last layer
  returns ``node_dim`` so that ``h^k`` keeps the size of ``f``.

The first linear layer acts on a concatenation, so it is split into three projections
computed per node and broadcast over pairs (the same function, M^2 times cheaper); its last
layer, affine, is applied after the mean over pairs (the same value, once per target).
"""

from __future__ import annotations

import torch
from torch import nn


class GraphTargetGNN(nn.Module):
    """Inputs: target ``h_k`` (B, K, d), ``f_k`` (B, K, d), neighbours ``h_j`` (B, K, M, d),
    ``f_j`` (B, K, M, d), ``neighbour_mask`` (B, K, M) bool. Output ``c^k`` (B, K, cond_dim)."""

    def __init__(self, node_dim: int, gnn_dim: int, mlp_layers: int, rounds: int, cond_dim: int):
        super().__init__()
        if mlp_layers < 1:
            raise ValueError("gnn_mlp_layers must be >= 1")
        self.rounds = rounds
        first_out = gnn_dim if mlp_layers > 1 else node_dim
        self.proj_i = nn.Linear(node_dim, first_out)
        self.proj_j = nn.Linear(node_dim, first_out, bias=False)
        self.proj_k = nn.Linear(node_dim, first_out, bias=False)
        rest: list[nn.Module] = []
        for layer in range(1, mlp_layers):
            out = node_dim if layer == mlp_layers - 1 else gnn_dim
            rest += [nn.ReLU(inplace=False), nn.Linear(gnn_dim, out)]
        self.rest = nn.Sequential(*rest)
        self.readout = nn.Linear(node_dim, cond_dim)

    def forward(self, h_k: torch.Tensor, f_k: torch.Tensor, h_j: torch.Tensor, f_j: torch.Tensor,
                neighbour_mask: torch.Tensor) -> torch.Tensor:
        b, k, d = h_k.shape
        ones = torch.ones(b, k, 1, dtype=torch.bool, device=h_k.device)
        mask = torch.cat([ones, neighbour_mask], dim=-1)  # (B, K, 1+M); node 0 is the target
        pair_mask = (mask.unsqueeze(-1) & mask.unsqueeze(-2)).to(h_k.dtype)  # (B, K, 1+M, 1+M)
        pair_count = pair_mask.sum(dim=(-1, -2)).clamp(min=1.0).unsqueeze(-1)
        a_j = h_j + f_j  # neighbour nodes, fixed over rounds
        pi_n = self.proj_i(a_j)
        pj_n = self.proj_j(a_j)
        h = h_k
        for _ in range(self.rounds):
            a_k = (h + f_k).unsqueeze(2)
            # the target's term joins p_i before the broadcast: one add over the pairs, not two
            p_i = torch.cat([self.proj_i(a_k), pi_n], dim=2) + self.proj_k(h).unsqueeze(2)  # (B, K, 1+M, g)
            p_j = torch.cat([self.proj_j(a_k), pj_n], dim=2)
            hidden = p_i.unsqueeze(3) + p_j.unsqueeze(2)  # (B, K, 1+M, 1+M, g)
            for layer in self.rest[:-1]:  # in place on the pair tensors: no new (1+M)^2 buffers per layer
                hidden = torch.relu_(hidden) if isinstance(layer, nn.ReLU) else layer(hidden)
            pooled = torch.einsum("bkij,bkijd->bkd", pair_mask, hidden) / pair_count
            # the MLP's last layer is affine and the pair weights sum to 1 (the target's own pair is
            # always valid), so it commutes with the mean: applied once per target, not per pair
            m = self.rest[-1](pooled) if len(self.rest) else pooled
            h = torch.relu(m)
        return self.readout(h)
