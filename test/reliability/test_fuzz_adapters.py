"""Property-based fuzz of the message adapters (strict: only ``MessageError`` may come out) and of
message sequences through the engine with diagnostics (nothing may come out; no unexpected-error
problem codes; bounded buffers, held messages and problem table).

The default suite pushes >= 10,000 generated messages through (each property test checks its own
count, so the check holds in any order); ``-m slow`` runs the same properties with ten times the
examples.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from reliability.fuzz_strategies import messages

from crossmodal_ros.core.diagnostics import cycle_statuses
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.readers import (
    MessageError,
    read_camera_info,
    read_image,
    read_odometry,
    read_pointcloud2,
    read_tracks_marker_array,
)
from crossmodal_ros.core.stamp_gate import MAX_HELD_MESSAGES

COUNT = {"adapters": 0, "engine": 0}
FAST = settings(max_examples=int(os.environ.get("CROSSMODAL_FUZZ_EXAMPLES", "200")), deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large], database=None,
                phases=[Phase.explicit, Phase.generate, Phase.shrink])  # no "explain": it traces every line
SLOW = settings(FAST, max_examples=1500, derandomize=False)

ADAPTERS = {
    "lidar": read_pointcloud2, "camera": read_image, "semantic": lambda m: read_image(m, expect_mono=True),
    "tracks": read_tracks_marker_array, "odometry": read_odometry, "camera_info": read_camera_info,
}


def check_adapters(sequence):
    for kind, msg in sequence:
        COUNT["adapters"] += 1
        try:
            ADAPTERS[kind](msg)
        except MessageError as err:
            assert err.code and str(err)


def check_engine(sequence):
    engine = PredictionEngine(NodeConfig())
    handlers = {"lidar": engine.on_cloud, "camera": engine.on_image, "semantic": engine.on_semantic,
                "tracks": engine.on_tracks, "odometry": engine.on_odometry, "camera_info": engine.on_camera_info}
    result = None
    for kind, msg in sequence:
        COUNT["engine"] += 1
        r = handlers[kind](msg)  # must not raise
        if r is not None:
            result = r
            if r.predictions is not None:
                assert r.predictions.trajectories.shape[0] == r.predictions.num_agents
    idle = engine.idle_check()
    for res in (result, idle):
        if res is not None:
            cycle_statuses(res, engine.problems, engine.cycles, engine.overruns, "cv")
    unexpected = [c for c in engine.problems if c.endswith("_unexpected_error") or c in ("cycle_error", "predictor_error")]
    assert not unexpected, {c: engine.problems[c].text for c in unexpected}
    p = engine.pipeline
    assert all(len(b) <= b.max_items for b in (p.tracks, p.odometry, p.clouds, p.images, p.labels))
    assert len(engine.gate._held) <= MAX_HELD_MESSAGES
    assert len(engine.problems) < 80


@FAST
@given(st.lists(messages, min_size=20, max_size=60))
def adapters_property(sequence):
    check_adapters(sequence)


@FAST
@given(st.lists(messages, min_size=20, max_size=40))
def engine_property(sequence):
    check_engine(sequence)


#: Messages each default property pushes through (fixed seed: 5,697 and 4,448), >= 10,000 together.
VOLUME = {"adapters": 5_600, "engine": 4_400}


def test_adapters_raise_only_message_errors():
    COUNT["adapters"] = 0
    adapters_property()
    assert COUNT["adapters"] >= VOLUME["adapters"], COUNT


def test_engine_survives_hostile_sequences():
    COUNT["engine"] = 0
    engine_property()
    assert COUNT["engine"] >= VOLUME["engine"], COUNT


def test_default_fuzz_volume_is_ten_thousand_messages():
    assert sum(VOLUME.values()) >= 10_000


@pytest.mark.slow
@SLOW
@given(st.lists(messages, min_size=20, max_size=60))
def test_adapters_raise_only_message_errors_long(sequence):
    check_adapters(sequence)


@pytest.mark.slow
@SLOW
@given(st.lists(messages, min_size=10, max_size=60))
def test_engine_survives_hostile_sequences_long(sequence):
    check_engine(sequence)
