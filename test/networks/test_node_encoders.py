"""Node-feature encoders on tiny hand-made inputs with fixed weights."""

import numpy as np
import torch

from crossmodal_ros.networks.node_encoders import (
    TARGET_ABSOLUTE_COLUMNS, TargetNodeEncoder, relative_step_features, target_step_features,
)


def test_target_step_features_are_offsets_steps_absolute_and_valid():
    past = torch.tensor([[[[0.0, 0.0], [1.0, 0.0], [3.0, 1.0]]]])
    absolute = past + 10.0
    valid = torch.tensor([[[False, True, True]]])
    f = target_step_features(past, past[:, :, -1], absolute, valid)[0, 0]
    assert f.tolist() == [[-3.0, -1.0, 0.0, 0.0, 10.0, 10.0, 0.0],
                          [-2.0, -1.0, 1.0, 0.0, 11.0, 10.0, 1.0],
                          [0.0, 0.0, 2.0, 1.0, 13.0, 11.0, 1.0]]


def test_the_absolute_columns_are_where_the_absolute_position_goes():
    past = torch.tensor([[[[0.0, 0.0], [1.0, 0.0], [3.0, 1.0]]]])
    absolute = torch.tensor([[[[7.0, 8.0], [9.0, 6.0], [5.0, 4.0]]]])
    f = target_step_features(past, past[:, :, -1], absolute, torch.ones(1, 1, 3, dtype=torch.bool))
    assert torch.equal(f[..., TARGET_ABSOLUTE_COLUMNS], absolute)


def test_relative_step_features_of_a_neighbour_and_of_a_padded_slot():
    past = torch.tensor([[[[0.0, 0.0], [1.0, 0.0]], [[2.0, 1.0], [2.0, 3.0]]]])  # (1, 2 agents, 2 steps, 2)
    valid = torch.tensor([[[True, True], [False, True]]])
    f = relative_step_features(past, valid, torch.tensor([[[1], [-1]]]))[0]  # (2, 1, 2, 5)
    assert f[0, 0].tolist() == [[-2.0, -1.0, 0.0, 0.0, 0.0], [-1.0, -3.0, 1.0, -2.0, 1.0]]
    assert not f[1].any()  # index -1: all zero


def test_target_encoder_runs_the_lstm_over_time_per_agent():
    """node_dim 1; the MLP picks the x offset, Omega adds its channel sum, LSTM gates fixed at
    i = f = o = 0.5 and g = tanh(u): c_t = (c_{t-1} + tanh(u_t)) / 2, h = tanh(c_T) / 2."""
    enc = TargetNodeEncoder(node_dim=1, mlp_layers=1, omega_channels=2).double()
    with torch.no_grad():
        enc.mlp[0].weight.copy_(torch.tensor([[1.0, 0, 0, 0, 0, 0, 0]]))
        enc.mlp[0].bias.zero_()
        enc.omega_proj.weight.fill_(1.0)
        enc.omega_proj.bias.zero_()
        for p in (enc.lstm.weight_hh_l0, enc.lstm.bias_ih_l0, enc.lstm.bias_hh_l0):
            p.zero_()
        enc.lstm.weight_ih_l0.copy_(torch.tensor([[0.0], [0.0], [1.0], [0.0]]))  # rows: i, f, g, o
    x = torch.tensor([[-1.0, 0.0, 2.0], [0.5, 0.5, 0.5]], dtype=torch.float64)  # (agents, T) x offsets
    features = torch.zeros(1, 2, 3, 7, dtype=torch.float64)
    features[0, :, :, 0] = x
    omega = torch.tensor([[[0.25, 0.25], [-1.0, 0.0]]], dtype=torch.float64)
    with torch.no_grad():
        got = enc(features, omega)[0, :, 0].numpy()
    want = []
    for row, bias in zip(x.numpy(), (0.5, -1.0)):
        c = 0.0
        for u in row + bias:
            c = (c + np.tanh(u)) / 2
        want.append(np.tanh(c) / 2)
    np.testing.assert_allclose(got, want, rtol=1e-12)
