"""Raster coordinates of the BEV encoder: exact pixels of the raster's corners and centre."""

import torch

from crossmodal_ros.core.model_inputs import BevConfig
from crossmodal_ros.networks.encoders import bev_metres_to_raster_px


def test_bev_metres_to_raster_px_corners_and_ego():
    bev = BevConfig(resolution_m=0.5, size_px=160, x_min_m=-20.0)  # x from -20 to 60 m, y +-40 m
    xy = torch.tensor([[60.0, 40.0], [-20.0, -40.0], [0.0, 0.0], [0.25, -0.75]])
    row, col = bev_metres_to_raster_px(xy, bev)
    assert row.tolist() == [0.0, 160.0, 120.0, 119.5]
    assert col.tolist() == [0.0, 160.0, 80.0, 81.5]
