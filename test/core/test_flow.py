"""Optical flow of rendered boxes: method resolution and a 1 px/step box."""

import numpy as np
import pytest

from crossmodal_ros.core.box_raster import render_bev_boxes
from crossmodal_ros.core.flow import (
    FlowMethodUnavailable, flow_method_label, flow_sequence, resolve_flow_method, tvl1_available,
)
from crossmodal_ros.core.model_inputs import BevConfig


def test_method_resolution():
    assert resolve_flow_method("dis") == "dis"
    assert flow_method_label("dis").startswith("dis")
    assert resolve_flow_method("auto") in ("dis", "tvl1")
    with pytest.raises(ValueError):
        resolve_flow_method("farneback")
    if not tvl1_available():
        with pytest.raises(FlowMethodUnavailable):
            resolve_flow_method("tvl1")


def test_box_moving_one_pixel_per_step_gives_unit_flow():
    imgs = np.zeros((5, 64, 64), np.uint8)
    for t in range(5):
        imgs[t, 20:36, 16 + t:32 + t] = 255  # 16x16 box moving +1 px in u per step
    flow, label = flow_sequence(imgs, "dis")
    assert flow.shape == (4, 2, 64, 64) and flow.dtype == np.float32
    assert label.startswith("dis")
    for t in range(4):
        box = imgs[t] > 0
        assert abs(flow[t, 0][box].mean() - 1.0) < 0.25, flow[t, 0][box].mean()
        assert abs(flow[t, 1][box].mean()) < 0.25


def test_bev_box_moving_forward_flows_up():
    cfg = BevConfig()
    t = np.arange(5)
    xy = np.stack([10.0 + 0.5 * t, np.zeros(5)], axis=-1)[None]  # 0.5 m = 1 px per step forward
    boxes = render_bev_boxes(xy, np.zeros((1, 5)), np.ones((1, 5), bool),
                             np.array([[4.0, 2.0, 1.5]]), np.array([0]), cfg)
    flow, _ = flow_sequence(boxes, "dis")
    mask = boxes[0] > 0
    assert mask.sum() == 8 * 4  # 4 m x 2 m at 0.5 m
    assert abs(flow[0, 1][mask].mean() + 1.0) < 0.25  # forward (+x) is up (-v)
    assert abs(flow[0, 0][mask].mean()) < 0.25


def test_empty_images_give_exact_zero_flow():
    flow, _ = flow_sequence(np.zeros((5, 30, 40), np.uint8), "dis")
    assert flow.shape == (4, 2, 30, 40) and not flow.any()


def _moving_boxes(h: int, w: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = np.zeros((5, h, w), np.uint8)
    for _ in range(6):
        y, x = rng.integers(0, h - 20), rng.integers(0, w - 30)
        dy, dx, value = rng.integers(-3, 4), rng.integers(-3, 4), rng.integers(60, 250)
        for t in range(5):
            yy, xx = np.clip(y + t * dy, 0, h - 12), np.clip(x + t * dx, 0, w - 20)
            out[t, yy:yy + 10, xx:xx + 18] = value
    return out


def test_the_flow_of_a_stack_does_not_depend_on_what_was_computed_before():
    # OpenCV's DIS instance keeps state across image sizes (after 64 x 64 images its 160 x 160 flow
    # differs from a fresh instance's): each size gets its own instance
    from crossmodal_ros.core.flow import FlowEstimator

    bev = _moving_boxes(160, 160, seed=3)
    fresh = FlowEstimator().sequence(bev)
    flow_sequence(_moving_boxes(64, 64, seed=4), "dis")
    assert np.array_equal(flow_sequence(bev, "dis")[0], fresh)
