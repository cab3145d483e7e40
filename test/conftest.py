"""Shared fixtures: tiny rosbag2 recordings, DDS domain ids."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

import pytest

from bagbuilders import write_tiny_bag

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
_domain_ids = itertools.count(int(os.environ.get("CROSSMODAL_TEST_DOMAIN_BASE", "40")))


@pytest.fixture
def domain_id() -> int:
    """A fresh ROS_DOMAIN_ID per test (tests that use DDS must not share one)."""
    return next(_domain_ids)


@pytest.fixture(scope="session")
def tiny_bag(tmp_path_factory) -> Path:
    """A 6 s tiny recording (MCAP) with ground truth beside it."""
    root = tmp_path_factory.mktemp("tiny_recording")
    return write_tiny_bag(root / "bag")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One intra-op thread (the node's default too): on a shared 2-core machine OpenMP
    spin-waiting with 2 threads makes the small tensors of these tests up to 20x slower."""
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.fixture
def ros_context(domain_id):
    """A private rclpy context on this test's domain id (no signal handlers: pytest owns them)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    yield ctx
    ctx.try_shutdown()
