"""Shared fixtures: one short recording per session (generated once, read by several tests)."""

from __future__ import annotations

import pytest

from crossmodal_ros.sim import generate_recording


@pytest.fixture(scope="session")
def short_recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "rec"
    return generate_recording(out, seed=11, duration_s=2.0, layout="four_way", num_agents=20)
