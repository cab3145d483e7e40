"""Model helpers with exact expected values."""

import torch

from crossmodal_ros.networks.model import fill_invalid_steps


def test_invalid_steps_take_the_previous_valid_one_and_leading_ones_the_first():
    past = torch.tensor([[[[9.0, 9.0], [1.0, 1.0], [9.0, 9.0], [3.0, 3.0]],
                          [[2.0, 2.0], [9.0, 9.0], [9.0, 9.0], [9.0, 9.0]]]])
    valid = torch.tensor([[[False, True, False, True], [True, False, False, False]]])
    filled, last = fill_invalid_steps(past, valid)
    assert filled[0, 0].tolist() == [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [3.0, 3.0]]
    assert filled[0, 1].tolist() == [[2.0, 2.0]] * 4
    assert last[0].tolist() == [[3.0, 3.0], [2.0, 2.0]]
