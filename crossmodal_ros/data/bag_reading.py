"""Read a rosbag2 (sqlite3 or MCAP) into core objects with ``rosbags`` (no ROS install needed).

Messages are deserialised with the ROS 2 Jazzy typestore and converted by ``core.readers`` —
the same attribute-access readers the live node uses — and yielded in the bag's log-time
order (the order a replay publishes them in, which is what the node sees). Messages that fail
to convert are counted and skipped, as the node would.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Mapping

from crossmodal_ros.core import readers
from crossmodal_ros.core.muting import MuteWindow, is_muted
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, DEFAULT_TOPICS, LIDAR, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.remapping import input_topics
from crossmodal_ros.core.stamps import NS_PER_S

LOG = logging.getLogger(__name__)


#: Input kinds (``core.input_kinds``) yielded, with the InputPipeline method that takes each.
KINDS: dict[str, str] = {
    LIDAR: "add_cloud", CAMERA: "add_image", SEMANTIC: "add_labels",
    CAMERA_INFO: "add_camera_info", TRACKS: "add_tracks", ODOMETRY: "add_odometry",
}


@dataclass
class ReadStats:
    """Counts per kind of messages yielded and messages dropped (conversion errors, muted)."""

    yielded: Counter = field(default_factory=Counter)
    errors: Counter = field(default_factory=Counter)
    muted: Counter = field(default_factory=Counter)


def convert_message(kind: str, msg):
    """One message (attribute access: rosbags or rclpy objects) of input ``kind`` -> core object
    (raises ``readers.MessageError`` / ``ValueError`` when unusable)."""
    if kind == LIDAR:
        return readers.read_pointcloud2(msg)
    if kind == CAMERA:
        return readers.read_image(msg)
    if kind == SEMANTIC:
        return readers.read_image(msg, expect_mono=True)
    if kind == CAMERA_INFO:
        return readers.read_camera_info(msg)
    if kind == TRACKS:
        return readers.read_tracks(msg)
    if kind == ODOMETRY:
        return readers.read_odometry(msg)
    raise ValueError(kind)


def read_bag(bag_path: str | Path, remaps: Mapping[str, str] | None = None, mute: tuple[MuteWindow, ...] = (),
             kinds: tuple[str, ...] | None = None, stats: ReadStats | None = None) -> Iterator[tuple[str, object]]:
    """Yield ``(kind, core_object)`` for the bag's input messages in log-time order.

    ``kind`` is one of ``core.input_kinds.INPUT_KINDS``, read from the node's topic of that input
    (``DEFAULT_TOPICS``) unless ``remaps`` (``core.remapping``: node topic -> recording topic,
    ``--remap``) names another recording topic for it (ValueError for a rule that is no input's).

    ``kinds`` restricts what is deserialised (e.g. skip images to save time); ``stats``, when
    given, is filled with counts; ``mute`` (``core.muting.MuteWindow``s, seconds from the bag's first message) drops
    inputs over time windows (failover tests), named by the node's topic (after remapping).
    """
    from rosbags.highlevel import AnyReader

    from crossmodal_ros.data.rosbags_messages import jazzy_typestore

    by_topic = {topic: kind for kind, topic in input_topics(remaps).items()}
    if kinds is not None:
        by_topic = {t: k for t, k in by_topic.items() if k in kinds}
    stats = stats if stats is not None else ReadStats()
    typestore = jazzy_typestore()
    with AnyReader([Path(bag_path)], default_typestore=typestore) as reader:
        conns = [c for c in reader.connections if c.topic in by_topic]
        missing = sorted(set(by_topic) - {c.topic for c in conns})
        if missing:
            LOG.info("bag %s lacks topics %s", bag_path, missing)
        start_ns = reader.start_time
        for conn, log_ns, raw in reader.messages(connections=conns):
            kind = by_topic[conn.topic]
            rel_s = (log_ns - start_ns) / NS_PER_S
            if mute and is_muted(list(mute), DEFAULT_TOPICS[kind], rel_s):
                stats.muted[kind] += 1
                continue
            try:
                obj = convert_message(kind, reader.deserialize(raw, conn.msgtype))
            except (readers.MessageError, ValueError) as exc:
                stats.errors[kind] += 1
                LOG.debug("skipping %s message on %s: %s", kind, conn.topic, exc)
                continue
            stats.yielded[kind] += 1
            yield kind, obj


def read_messages(items, remaps: Mapping[str, str] | None = None, stats: ReadStats | None = None
                  ) -> Iterator[tuple[str, object]]:
    """Yield ``(kind, core_object)`` for in-memory ``(topic, message)`` items (e.g. the simulator's
    messages before serialisation), converted and counted exactly as ``read_bag`` does."""
    by_topic = {topic: kind for kind, topic in input_topics(remaps).items()}
    stats = stats if stats is not None else ReadStats()
    for topic, msg in items:
        kind = by_topic.get(topic)
        if kind is None:
            continue
        try:
            obj = convert_message(kind, msg)
        except (readers.MessageError, ValueError) as exc:
            stats.errors[kind] += 1
            LOG.debug("skipping %s message on %s: %s", kind, topic, exc)
            continue
        stats.yielded[kind] += 1
        yield kind, obj


def feed(pipeline, kind: str, obj) -> None:
    """Hand one ``read_bag`` item to an ``InputPipeline``."""
    getattr(pipeline, KINDS[kind])(obj)
