"""Same seed and version -> identical message bytes; another seed -> different scene."""

from __future__ import annotations

from rosbags.highlevel import AnyReader

from crossmodal_ros.sim import generate_recording
from crossmodal_ros.data.bag_messages import TYPESTORE


def _raw(bag_path):
    with AnyReader([bag_path], default_typestore=TYPESTORE) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


def test_same_seed_identical_bytes(tmp_path, short_recording):
    again = generate_recording(tmp_path / "again", seed=11, duration_s=2.0, layout="four_way", num_agents=20)
    a, b = _raw(short_recording.bag_path), _raw(again.bag_path)
    assert len(a) == len(b) == 120
    assert sorted(a) == sorted(b)
    assert again.ground_truth_path.read_bytes() == short_recording.ground_truth_path.read_bytes()
    assert again.lane_graph_path.read_bytes() == short_recording.lane_graph_path.read_bytes()


def test_other_seed_differs(tmp_path):
    a = generate_recording(tmp_path / "a", seed=1, duration_s=0.2, layout="straight", num_agents=8, camera=False)
    b = generate_recording(tmp_path / "b", seed=2, duration_s=0.2, layout="straight", num_agents=8, camera=False)
    assert _raw(a.bag_path) != _raw(b.bag_path)
