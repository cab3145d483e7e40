"""Hypothesis strategies for hostile ROS messages (rosbags objects, the attribute shapes rclpy has).

Hypothesis draws the structure (sizes, which fields are broken and how, stamp kind) and a seed;
bulk content (points, poses) comes from a numpy generator seeded by it, so thousands of
messages are cheap to generate. Stamps are mostly near a common base (sequences exercise
buffers, health, the stamp gate and clock jumps), sometimes zero, far past or far future.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from bagbuilders import START_NS, camera_info_msg, cloud_msg, image_msg, odom_msg, tracks_msg
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.data.rosbags_messages import default_message, jazzy_typestore

TS = jazzy_typestore()
SPECIALS = np.array([np.nan, np.inf, -np.inf, 0.0, 1e30, -1e-30], np.float64)
stamps = st.one_of(st.integers(START_NS, START_NS + 20 * NS), st.integers(START_NS, START_NS + 20 * NS),
                   st.integers(START_NS, START_NS + 20 * NS), st.just(0), st.integers(0, 2**62),
                   st.integers(START_NS - 10**6 * NS, START_NS))
seeds = st.integers(0, 2**32 - 1)


def values(rng, n, bad_fraction):
    """n floats in [-60, 60], ``bad_fraction`` of them NaN/Inf/huge."""
    v = rng.uniform(-60, 60, n)
    bad = rng.random(n) < bad_fraction
    v[bad] = rng.choice(SPECIALS, int(bad.sum()))
    return v


def _stamp(t):
    return default_message(TS, "builtin_interfaces/msg/Time", sec=min(t // NS, 2**31 - 1), nanosec=t % NS)


@st.composite
def clouds(draw):
    rng = np.random.default_rng(draw(seeds))
    n = draw(st.sampled_from([0, 1, 5, 50, 600, 700]))
    pts = values(rng, 3 * n, draw(st.sampled_from([0.0, 0.0, 0.1, 0.6, 1.0]))).reshape(n, 3).astype(np.float32)
    msg = cloud_msg(TS, START_NS, pts)
    msg.header.stamp = _stamp(draw(stamps))
    for choice in draw(st.lists(st.integers(0, 9), max_size=2)):
        if choice == 1:
            msg.point_step = draw(st.integers(0, 64))
        elif choice == 2:
            msg.row_step = draw(st.integers(0, 20_000))
        elif choice == 3:
            msg.data = msg.data[: draw(st.integers(0, len(msg.data)))]
        elif choice == 4 and msg.fields:
            msg.fields[draw(st.integers(0, len(msg.fields) - 1))].datatype = draw(st.integers(0, 255))
        elif choice == 5:
            msg.width, msg.height = draw(st.integers(0, 10**7)), draw(st.integers(0, 4))
        elif choice == 6:
            msg.is_bigendian = True
        elif choice == 7 and msg.fields:
            msg.fields[draw(st.integers(0, len(msg.fields) - 1))].offset = draw(st.integers(0, 64))
        elif choice == 8:
            msg.fields = draw(st.permutations(msg.fields))[: draw(st.integers(0, 4))]
        elif choice == 9 and n % 2 == 0 and n:
            msg.height, msg.width = 2, n // 2
            msg.row_step = draw(st.sampled_from([8 * n, 8 * n + 16, 16 * n]))
    return msg


@st.composite
def images(draw, mono=False):
    w, h = draw(st.sampled_from([0, 1, 32, 64])), draw(st.sampled_from([0, 1, 20]))
    enc = draw(st.sampled_from(["rgb8", "bgr8", "mono8", "rgba8", "bgra8", "yuv422", "16UC1", "", "RGB8"]))
    msg = image_msg(TS, START_NS, max(w, 1), max(h, 1), "mono8" if mono else "rgb8")
    msg.header.stamp = _stamp(draw(stamps))
    msg.width, msg.height, msg.encoding = w, h, enc
    msg.step = draw(st.sampled_from([w * 3, w * 4, w, w * 3 + 4, 0, 7]))
    if draw(st.integers(0, 3)) == 0:
        msg.data = msg.data[: draw(st.integers(0, len(msg.data)))]
    if draw(st.integers(0, 10)) == 0:
        msg.width, msg.height = draw(st.integers(0, 2**32 - 1)), draw(st.integers(0, 2**32 - 1))
    return msg


@st.composite
def tracks(draw):
    rng = np.random.default_rng(draw(seeds))
    n = draw(st.sampled_from([0, 1, 3, 10, 40]))
    bad = draw(st.sampled_from([0.0, 0.0, 0.1, 0.5]))
    xs, ys, yaws = values(rng, n, bad), values(rng, n, bad), values(rng, n, bad)
    ids = rng.integers(0, draw(st.sampled_from([5, 50, 2**31 - 1])), n)
    classes = rng.choice(["car", "pedestrian", "?", "truck", "", "Vehicle", "bus", "spaceship"], n)
    msg = tracks_msg(TS, START_NS, [(int(i), str(c), float(x), float(y), float(a))
                                    for i, c, x, y, a in zip(ids, classes, xs, ys, yaws)])
    t = _stamp(draw(stamps))
    qscale = draw(st.sampled_from([1.0, 1.0, 0.0, 3.0, np.nan]))
    frames = draw(st.sampled_from([["odom"], ["odom", "base_link"], ["map"], ["odom", ""]]))
    for k, m in enumerate(msg.markers):
        m.header.stamp = t
        m.header.frame_id = frames[k % len(frames)] if k else frames[0]
        if k % 3 == 0:
            q = m.pose.orientation
            q.x, q.y, q.z, q.w = q.x * qscale, q.y * qscale, q.z * qscale, q.w * qscale
        if rng.random() < 0.1:
            m.action = int(rng.integers(0, 4))
    return msg


@st.composite
def odoms(draw):
    rng = np.random.default_rng(draw(seeds))
    x, y, yaw, v, w = values(rng, 5, draw(st.sampled_from([0.0, 0.0, 0.3])))
    msg = odom_msg(TS, START_NS, x * draw(st.sampled_from([1.0, 1.0, 100.0])), y, yaw, v, w)
    msg.header.stamp = _stamp(draw(stamps))
    msg.header.frame_id = draw(st.sampled_from(["odom", "odom", "map", ""]))
    q = msg.pose.pose.orientation
    s = draw(st.sampled_from([1.0, 1.0, 0.0, 2.0, np.inf]))
    q.z, q.w = q.z * s, q.w * s
    return msg


@st.composite
def infos(draw):
    rng = np.random.default_rng(draw(seeds))
    msg = camera_info_msg(TS, draw(st.sampled_from([0, START_NS])), draw(st.sampled_from([-1, 0, 32, 64])),
                          draw(st.sampled_from([-1, 0, 20])))
    size = draw(st.sampled_from([9, 9, 9, 0, 4, 12]))
    k = np.asarray(msg.k, np.float64)[:size] if size <= 9 else np.zeros(size)
    if draw(st.booleans()):
        k = k * values(rng, len(k), 0.3) if len(k) else k
    msg.k = np.asarray(k, np.float64)
    return msg


#: (input kind, message) pairs; the kinds are core.input_kinds' names.
messages = st.one_of(clouds().map(lambda m: ("lidar", m)), images().map(lambda m: ("camera", m)),
                     images(mono=True).map(lambda m: ("semantic", m)),
                     tracks().map(lambda m: ("tracks", m)), odoms().map(lambda m: ("odometry", m)),
                     infos().map(lambda m: ("camera_info", m)))
