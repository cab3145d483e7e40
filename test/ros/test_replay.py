"""crossmodal-replay option parsing (--drop)."""

import pytest

from crossmodal_ros.ros.replay import build_parser, parse_drop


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
