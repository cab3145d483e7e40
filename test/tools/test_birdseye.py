"""crossmodal_ros.tools.birdseye: parameter overrides and the cycle every model is drawn at."""

import numpy as np
import pytest

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.core.run_summary import CycleRecord
from crossmodal_ros.tools.birdseye import common_stamp, parse_params


def cycle(stamp_ns, agents=1):
    return CycleRecord(stamp_ns=stamp_ns, branch="lidar", backend="m", latency_ms=1.0,
                       track_ids=np.arange(agents), trajectories=np.zeros((agents, 1, 10, 2)))


def test_params_are_read_as_yaml_values():
    assert parse_params(["model.latent_scale=1.0", "outputs.overlay=false"]) == {
        "model.latent_scale": 1.0, "outputs.overlay": False}
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_params(["model.latent_scale"])


def test_the_common_cycle_nearest_the_time_is_picked_and_empty_cycles_are_skipped():
    s = 1_000_000_000
    a = [cycle(0), cycle(4 * s), cycle(8 * s, agents=0), cycle(9 * s)]
    b = [cycle(4 * s), cycle(8 * s), cycle(9 * s)]
    assert common_stamp([a, b], start_ns=0, at_s=8.0) == 9 * s  # 8 s has no agents in a
    assert common_stamp([a, b], start_ns=0, at_s=5.0) == 4 * s
    with pytest.raises(ValueError, match="no cycle"):
        common_stamp([a, [cycle(1)]], start_ns=0, at_s=0.0)
