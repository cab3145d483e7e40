"""core.remapping: ``--remap FROM:=TO`` of the offline tools means what ``--ros-args -r`` means."""

import pytest

from crossmodal_ros.core.remapping import input_topics, node_topic, parse_remap, parse_remaps


def test_parse_remap_splits_from_and_to():
    assert parse_remap("/sensing/lidar/points:=/my/points") == ("/sensing/lidar/points", "/my/points")
    assert parse_remap("~/markers:=/viz/markers") == ("~/markers", "/viz/markers")


@pytest.mark.parametrize("spec", ["/a", "/a:=", ":=/b", "/a:/b", "/a:= /b", "/a:=/b:=/c"])
def test_malformed_remaps_are_refused(spec):
    with pytest.raises(ValueError, match="expected FROM:=TO"):
        parse_remap(spec)


def test_parse_remaps_refuses_a_name_twice_and_two_names_onto_one_topic():
    assert parse_remaps(["/a:=/x", "/b:=/y"]) == {"/a": "/x", "/b": "/y"}
    with pytest.raises(ValueError, match="/a is already remapped to /x"):
        parse_remaps(["/a:=/x", "/a:=/y"])
    with pytest.raises(ValueError, match="/a is already read from /x"):
        parse_remaps(["/a:=/x", "/b:=/x"])


def test_input_topics_read_the_remapped_input_from_the_recordings_topic():
    got = input_topics({"/sensing/lidar/points": "/my/points", "/perception/tracked_objects": "/my/objects"})
    assert got == {
        "lidar": "/my/points",
        "camera": "/sensing/camera/front/image_raw",
        "camera_info": "/sensing/camera/front/camera_info",
        "semantic": "/sensing/camera/front/semantic",
        "tracks": "/my/objects",
        "odometry": "/localization/odometry",
    }
    assert input_topics() == input_topics({}) == {
        "lidar": "/sensing/lidar/points", "camera": "/sensing/camera/front/image_raw",
        "camera_info": "/sensing/camera/front/camera_info", "semantic": "/sensing/camera/front/semantic",
        "tracks": "/perception/tracked_objects", "odometry": "/localization/odometry"}


def test_a_remap_of_a_name_the_node_does_not_read_is_refused():
    with pytest.raises(ValueError, match="/sensing/lidar/point: not an input of the node"):
        input_topics({"/sensing/lidar/point": "/my/points"})


def test_node_topic_renames_shadows_and_passes_through():
    remaps = {"/sensing/lidar/points": "/my/points"}
    assert node_topic(remaps, "/my/points") == "/sensing/lidar/points"
    assert node_topic(remaps, "/sensing/lidar/points") is None  # renamed away, as in ROS
    assert node_topic(remaps, "/localization/odometry") == "/localization/odometry"
    swap = {"/a": "/b", "/b": "/a"}
    assert (node_topic(swap, "/a"), node_topic(swap, "/b")) == ("/b", "/a")
