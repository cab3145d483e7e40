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
