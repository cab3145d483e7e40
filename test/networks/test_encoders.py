"""Raster coordinates of the BEV encoder: exact pixels of the raster's corners and centre."""

import pytest
import torch

from crossmodal_ros.core.model_inputs import BevConfig
from crossmodal_ros.networks.encoders import bev_metres_to_raster_px


def test_bev_metres_to_raster_px_corners_and_ego():
    bev = BevConfig(resolution_m=0.5, size_px=160, x_min_m=-20.0)  # x from -20 to 60 m, y +-40 m
    xy = torch.tensor([[60.0, 40.0], [-20.0, -40.0], [0.0, 0.0], [0.25, -0.75]])
    row, col = bev_metres_to_raster_px(xy, bev)
    assert row.tolist() == [0.0, 160.0, 120.0, 119.5]
    assert col.tolist() == [0.0, 160.0, 80.0, 81.5]


@pytest.mark.parametrize("shape, p", [((1, 3, 8, 8), 2), ((2, 5, 12, 6), 3), ((1, 2, 7, 9), 2)])
def test_mean_pool_is_avg_pool_with_ceil_mode(shape, p):
    from crossmodal_ros.networks.encoders import mean_pool

    x = torch.rand(shape, generator=torch.Generator().manual_seed(0))
    expected = torch.nn.functional.avg_pool2d(x, p, ceil_mode=True)
    got = mean_pool(x, p)
    assert got.shape == expected.shape
    torch.testing.assert_close(got, expected, rtol=1e-6, atol=1e-7)


def test_mean_pool_of_2x2_blocks_by_hand():
    from crossmodal_ros.networks.encoders import mean_pool

    x = torch.arange(16.0).reshape(1, 1, 4, 4)
    assert mean_pool(x, 2).flatten().tolist() == [2.5, 4.5, 10.5, 12.5]
