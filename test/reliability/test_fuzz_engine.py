"""Property-based fuzzing of the message adapters and full cycles: no input may raise out of the
engine, every bad message is accounted for, and the buffers stay bounded."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bagbuilders import camera_info_msg, cloud_msg, image_msg, odom_msg, tracks_msg
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.data.rosbags_messages import jazzy_typestore

TS = jazzy_typestore()
NS = 1_000_000_000
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)
stamps = st.integers(min_value=0, max_value=2**62)


@st.composite
def clouds(draw):
    n = draw(st.integers(0, 40))
    pts = np.array(draw(st.lists(st.tuples(floats, floats, floats), min_size=n, max_size=n)), np.float32).reshape(n, 3)
    msg = cloud_msg(TS, draw(stamps), pts)
    choice = draw(st.integers(0, 6))
    if choice == 1:
        msg.point_step = draw(st.integers(0, 64))
    elif choice == 2:
        msg.row_step = draw(st.integers(0, 10_000))
    elif choice == 3:
        msg.data = msg.data[: draw(st.integers(0, len(msg.data)))]
    elif choice == 4:
        msg.fields[draw(st.integers(0, 3))].datatype = draw(st.integers(0, 255))
    elif choice == 5:
        msg.width, msg.height = draw(st.integers(0, 10**7)), draw(st.integers(0, 4))
    elif choice == 6:
        msg.is_bigendian = True
    return msg


@st.composite
def images(draw):
    w, h = draw(st.integers(0, 40)), draw(st.integers(0, 20))
    enc = draw(st.sampled_from(["rgb8", "bgr8", "mono8", "rgba8", "yuv422", "16UC1", ""]))
    msg = image_msg(TS, draw(stamps), max(w, 1), max(h, 1), "rgb8")
    msg.width, msg.height, msg.encoding = w, h, enc
    msg.step = draw(st.integers(0, 200))
    return msg


@st.composite
def tracks(draw):
    n = draw(st.integers(0, 30))
    objs = [(draw(st.integers(-2**31, 2**31 - 1)), draw(st.sampled_from(["car", "pedestrian", "?", "truck", ""])),
             draw(floats), draw(floats), draw(floats)) for _ in range(n)]
    msg = tracks_msg(TS, draw(stamps), objs)
    for m in msg.markers:
        if draw(st.booleans()):
            m.pose.orientation.w = draw(floats)
        if draw(st.booleans()):
            m.header.frame_id = draw(st.sampled_from(["odom", "base_link", "map", ""]))
    return msg


@st.composite
def odoms(draw):
    msg = odom_msg(TS, draw(stamps), draw(floats), draw(floats), draw(floats), draw(floats), draw(floats))
    if draw(st.booleans()):
        msg.pose.pose.orientation.z = msg.pose.pose.orientation.w = 0.0
    return msg


@st.composite
def infos(draw):
    msg = camera_info_msg(TS, draw(stamps), draw(st.integers(-1, 50)), draw(st.integers(-1, 50)))
    msg.k = np.array([draw(floats) for _ in range(9)], np.float64)
    return msg


messages = st.one_of(clouds().map(lambda m: ("cloud", m)), images().map(lambda m: ("image", m)),
                     tracks().map(lambda m: ("tracks", m)), odoms().map(lambda m: ("odom", m)),
                     infos().map(lambda m: ("info", m)))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.lists(messages, min_size=1, max_size=25))
def test_no_message_sequence_escapes_the_engine(sequence):
    engine = PredictionEngine(NodeConfig())
    handlers = {"cloud": engine.on_cloud, "image": engine.on_image, "tracks": engine.on_tracks,
                "odom": engine.on_odometry, "info": engine.on_camera_info}
    for kind, msg in sequence:
        result = handlers[kind](msg)  # must not raise
        if result is not None and result.predictions is not None:
            assert result.predictions.trajectories.shape[0] == result.predictions.num_agents
    p = engine.pipeline
    assert all(len(b) <= b.max_items for b in (p.tracks, p.odometry, p.clouds, p.images, p.labels))
