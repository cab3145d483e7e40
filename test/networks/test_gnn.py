"""GraphTargetGNN on hand-made graphs: with unit projections and node_dim 1, one round gives
m^k = mean over valid pairs (i, j) of (a_i + a_j + h^k) with a = h + f, so the values are exact."""

import pytest
import torch

from crossmodal_ros.networks.gnn import GraphTargetGNN


def unit_gnn(rounds: int) -> GraphTargetGNN:
    gnn = GraphTargetGNN(node_dim=1, gnn_dim=1, mlp_layers=1, rounds=rounds, cond_dim=1).double()
    with torch.no_grad():
        for layer in (gnn.proj_i, gnn.proj_j, gnn.proj_k, gnn.readout):
            layer.weight.fill_(1.0)
        gnn.proj_i.bias.zero_()
        gnn.readout.bias.zero_()
    return gnn


def run(gnn, target, neighbours, mask):
    """target (h, f); neighbours [(h, f), ...]; mask [bool, ...] -> c^k (float)."""
    def t(v):
        return torch.tensor(v, dtype=torch.float64)

    h_k, f_k = t([[[target[0]]]]), t([[[target[1]]]])
    h_j = t([[[[h] for h, _ in neighbours]]])
    f_j = t([[[[f] for _, f in neighbours]]])
    with torch.no_grad():
        return float(gnn(h_k, f_k, h_j, f_j, torch.tensor([[mask]]))[0, 0, 0])


def test_one_neighbour_message_is_the_mean_over_the_four_pairs():
    # a_target = 1 + 2 = 3, a_neighbour = 0.5 - 1.5 = -1, h^k = 1: mean(3+3, 3-1, -1+3, -1-1) + 1 = 3
    assert run(unit_gnn(1), (1.0, 2.0), [(0.5, -1.5), (100.0, 100.0)], [True, False]) == pytest.approx(3.0)


def test_masked_neighbours_leave_the_target_alone_with_the_single_pair():
    assert run(unit_gnn(1), (1.0, 2.0), [(0.5, -1.5), (100.0, 100.0)], [False, False]) == pytest.approx(7.0)


def test_three_nodes_average_nine_pairs():
    # a = 3, -1, 4: mean of a_i + a_j over 9 pairs = 2 * mean(a) = 4, plus h^k = 1
    assert run(unit_gnn(1), (1.0, 2.0), [(0.5, -1.5), (3.0, 1.0)], [True, True]) == pytest.approx(5.0)


def test_a_second_round_updates_only_the_target_state():
    # round 2: h^k = 3, a_target = 3 + 2 = 5, the neighbour keeps a = -1: mean pairs 2 * 2 + 3 = 7
    assert run(unit_gnn(2), (1.0, 2.0), [(0.5, -1.5)], [True]) == pytest.approx(7.0)


def test_a_negative_message_is_cut_by_the_relu():
    assert run(unit_gnn(1), (-4.0, 1.0), [(0.0, 0.0)], [True]) == 0.0


def test_a_deep_message_mlp_equals_the_per_pair_definition():
    # the last (affine) layer is applied after the mean over pairs: same value as MLP per pair, then mean
    torch.manual_seed(0)
    gnn = GraphTargetGNN(node_dim=4, gnn_dim=5, mlp_layers=3, rounds=2, cond_dim=3).double()
    h_k, f_k = torch.randn(1, 1, 4, dtype=torch.float64), torch.randn(1, 1, 4, dtype=torch.float64)
    h_j, f_j = torch.randn(1, 1, 3, 4, dtype=torch.float64), torch.randn(1, 1, 3, 4, dtype=torch.float64)
    mask = torch.tensor([[[True, False, True]]])
    with torch.no_grad():
        got = gnn(h_k, f_k, h_j, f_j, mask)[0, 0]
        h = h_k[0, 0]
        for _ in range(2):
            nodes = [h + f_k[0, 0]] + [h_j[0, 0, j] + f_j[0, 0, j] for j in range(3) if mask[0, 0, j]]
            msgs = [gnn.rest(gnn.proj_i(a_i) + gnn.proj_j(a_j) + gnn.proj_k(h)) for a_i in nodes for a_j in nodes]
            h = torch.relu(torch.stack(msgs).mean(0))
        want = gnn.readout(h)
    torch.testing.assert_close(got, want)
