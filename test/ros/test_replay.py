"""crossmodal-replay option parsing (--drop, --remap) and renaming by --remap."""

import pytest
from rclpy.node import Node

from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.ros.replay import build_parser, main, parse_drop, replay


def test_drop_spec_parses_topic_and_fraction():
    assert parse_drop("/sensing/lidar/points:0.5") == ("/sensing/lidar/points", 0.5)


@pytest.mark.parametrize("spec, why", [("/a", "expected TOPIC:FRACTION"), ("/a:x", "must be a number"),
                                       ("/a:1.5", "need 0 <= FRACTION <= 1"), (":0.5", "expected TOPIC:FRACTION")])
def test_bad_drop_specs_are_refused(spec, why):
    with pytest.raises(ValueError, match=why):
        parse_drop(spec)


def test_drop_and_seed_options():
    args = build_parser().parse_args(["bag", "--drop", "/a:0.5", "--drop", "/b:0.1", "--seed", "3"])
    assert args.drop == ["/a:0.5", "/b:0.1"] and args.seed == 3


def test_remap_publishes_the_recordings_topic_under_the_nodes_name(tiny_bag, tmp_path, ros_context):
    from renamed_bags import write_renamed_bag

    lidar, tracks = DEFAULT_TOPICS["lidar"], DEFAULT_TOPICS["tracks"]
    renamed = write_renamed_bag(tiny_bag, tmp_path / "renamed", {lidar: "/my/points"})
    node = Node("test_replay_remap", context=ros_context)
    try:
        counts = replay(renamed, rate=50.0, wait_s=0.0, clock=False, node=node, remaps=[f"{lidar}:=/my/points"],
                        mutes=[f"{lidar}@2-3.5"], drops=[f"{tracks}:1.0"])
    finally:
        node.destroy_node()
    published = counts["published_by_topic"]
    assert "/my/points" not in published and published[lidar] == 60 - 15  # 15 clouds muted (2.0 .. 3.4 s)
    assert counts["muted"] == 15 and counts["dropped"] == 60 and tracks not in published


def test_a_malformed_remap_exits_2(tiny_bag):
    assert main([str(tiny_bag), "--remap", "/sensing/lidar/points=/my/points"]) == 2
