"""``crossmodal-replay BAG``: publish a rosbag2 recording over DDS with its original timing.

Publishes every topic's serialised CDR bytes as recorded (no re-serialisation), ``/clock``
for ``use_sim_time``, waits for subscribers first, loops, mutes topics in time windows
(``--mute /sensing/lidar/points@8-14``) and drops a fraction of a topic's messages at random
(``--drop /sensing/lidar/points:0.5``, seeded by ``--seed``) for failover tests. A recording whose
topics have other names is published under the node's names with ``--remap FROM:=TO``
(``core.remapping``: ``--remap /sensing/lidar/points:=/my/points`` publishes the recording's
``/my/points`` as ``/sensing/lidar/points``, what the node's ``--ros-args -r`` with the same rule
would read); ``--mute``, ``--drop`` and ``--topics`` name the published topics (after ``--remap``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from crossmodal_ros.core.muting import is_muted, parse_mute
from crossmodal_ros.core.remapping import node_topic, parse_remaps
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.ros.conversions import time_msg

PUB_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
logger = logging.getLogger("crossmodal-replay")


def message_class(type_name: str):
    """rclpy message class for ``pkg/msg/Name``."""
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def parse_drop(spec: str) -> tuple[str, float]:
    """Parse ``TOPIC:FRACTION`` (fraction of that topic's messages dropped, 0 <= FRACTION <= 1).
    Raises ValueError."""
    topic, sep, fraction = spec.rpartition(":")
    if not sep or not topic:
        raise ValueError(f"drop spec {spec!r}: expected TOPIC:FRACTION")
    try:
        value = float(fraction)
    except ValueError:
        raise ValueError(f"drop spec {spec!r}: FRACTION must be a number") from None
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"drop spec {spec!r}: need 0 <= FRACTION <= 1")
    return topic, value


def wait_for_subscribers(node: Node, publishers: dict, timeout_s: float) -> list[str]:
    """Spin until every publisher has a subscriber or ``timeout_s`` passes; returns the topics
    still without one."""
    deadline = time.monotonic() + timeout_s
    missing = list(publishers)
    while time.monotonic() < deadline:
        missing = [t for t, p in publishers.items() if p.get_subscription_count() == 0]
        if not missing:
            break
        time.sleep(0.05)  # matching happens in the middleware; no spinning needed
    return missing


def replay(bag: Path, rate: float = 1.0, loop: bool = False, mutes: list[str] | None = None,
           wait_s: float = 10.0, clock: bool = True, topics: list[str] | None = None,
           node: Node | None = None, max_loops: int | None = None, drops: list[str] | None = None,
           seed: int = 0, remaps: list[str] | None = None) -> dict:
    """Replay ``bag``, its topics renamed by the ``FROM:=TO`` ``remaps`` (``core.remapping``; the
    topics ``mutes``, ``drops``, ``topics`` and the counts name are the published ones); returns
    counts {published, muted, dropped, loops, published_by_topic,
    sent_s_by_topic (bag-relative seconds of what was published, for topics in ``drops`` and
    ``mutes``), publish_late_ms (how much later than the recording's timing messages went out),
    publish_call_ms (time inside ``publish()`` for those topics)}. ``drops``: ``TOPIC:FRACTION`` specs, drawn with ``numpy.random.default_rng(seed)``
    in bag order, so a seed drops the same messages every run. Uses ``node`` or creates one."""
    windows = [parse_mute(m) for m in (mutes or [])]
    rules = parse_remaps(remaps or [])
    drop_fraction = dict(parse_drop(d) for d in (drops or []))
    rng = np.random.default_rng(seed)
    watched = set(drop_fraction) | {w.topic for w in windows}
    own_node = node is None
    node = node or Node("crossmodal_replay")
    counts: dict = {"published": 0, "muted": 0, "dropped": 0, "loops": 0, "published_by_topic": {},
                    "sent_s_by_topic": {t: [] for t in sorted(watched)}}
    late_ms: list[float] = []  # publication later than the recording's timing (this process starved)
    publish_ms: dict[str, list[float]] = {}  # time inside publish() for the watched topics
    with AnyReader([Path(bag)]) as reader:
        name = {c.topic: node_topic(rules, c.topic) for c in reader.connections}  # None: renamed away
        connections = [c for c in reader.connections
                       if name[c.topic] is not None and (topics is None or name[c.topic] in topics)]
        publishers = {}
        for c in connections:
            if name[c.topic] not in publishers:
                publishers[name[c.topic]] = node.create_publisher(message_class(c.msgtype), name[c.topic], PUB_QOS)
        clock_pub = node.create_publisher(Clock, "/clock", PUB_QOS) if clock else None
        missing = wait_for_subscribers(node, publishers, wait_s)
        if missing:
            logger.warning("no subscriber after %.1f s on: %s (publishing anyway)", wait_s, ", ".join(missing))
        t0_bag = reader.start_time
        duration_s = (reader.end_time - reader.start_time) / NS_PER_S
        logger.info("replaying %s: %.1f s, %d topics, rate %.2f%s", bag, duration_s, len(publishers), rate,
                    ", looping" if loop else "")
        while True:
            wall0 = time.monotonic()
            for conn, t_ns, raw in reader.messages(connections=connections):
                topic = name[conn.topic]
                t_rel_s = (t_ns - t0_bag) / NS_PER_S
                delay = wall0 + t_rel_s / rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                if clock_pub is not None:
                    clock_pub.publish(Clock(clock=time_msg(t_ns)))
                if is_muted(windows, topic, t_rel_s):
                    counts["muted"] += 1
                    continue
                fraction = drop_fraction.get(topic)
                if fraction is not None and rng.random() < fraction:
                    counts["dropped"] += 1
                    continue
                t_call = time.monotonic()
                publishers[topic].publish(bytes(raw))
                t_done = time.monotonic()
                late_ms.append((t_call - (wall0 + t_rel_s / rate)) * 1e3)
                if topic in watched:
                    publish_ms.setdefault(topic, []).append((t_done - t_call) * 1e3)
                counts["published"] += 1
                by_topic = counts["published_by_topic"]
                by_topic[topic] = by_topic.get(topic, 0) + 1
                if topic in watched:
                    counts["sent_s_by_topic"][topic].append(round(t_rel_s, 4))
            counts["loops"] += 1
            if not loop or (max_loops is not None and counts["loops"] >= max_loops):
                break
    if own_node:
        node.destroy_node()
    if late_ms:
        arr = np.asarray(late_ms)
        counts["publish_late_ms"] = {"p50": round(float(np.percentile(arr, 50)), 2),
                                     "p99": round(float(np.percentile(arr, 99)), 2), "max": round(float(arr.max()), 2),
                                     "over_50ms": int((arr > 50).sum())}
    counts["publish_call_ms"] = {t: {"p50": round(float(np.percentile(v, 50)), 2), "max": round(float(max(v)), 2)}
                                 for t, v in publish_ms.items()}
    return counts


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-replay", description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path, help="rosbag2 folder (sqlite3 or MCAP)")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1.0)")
    p.add_argument("--loop", action="store_true", help="start again at the end (stamps jump back)")
    p.add_argument("--mute", action="append", default=[], metavar="TOPIC[@START-END]",
                   help="drop TOPIC between START and END seconds from bag start (END may be empty); repeatable")
    p.add_argument("--drop", action="append", default=[], metavar="TOPIC:FRACTION",
                   help="drop this fraction of TOPIC's messages at random (seeded by --seed); repeatable")
    p.add_argument("--seed", type=int, default=0, help="seed of --drop (default 0)")
    p.add_argument("--report", type=Path, help="write the counts (and the publication times of muted or "
                                               "dropped topics) to this JSON file")
    p.add_argument("--wait-subscribers-s", type=float, default=10.0,
                   help="wait this long for subscribers on every topic before starting (default 10)")
    p.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    p.add_argument("--topics", nargs="+", help="replay only these topics (published names)")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO",
                   help="publish the recording's topic TO as FROM (e.g. /sensing/lidar/points:=/my/points: the "
                        "LiDAR is on /my/points in this recording), the meaning of the node's --ros-args -r "
                        "FROM:=TO; --mute, --drop and --topics name FROM; repeatable")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-replay] %(message)s")
    if args.rate <= 0:
        logger.error("--rate must be > 0")
        return 2
    if args.wait_subscribers_s < 0:
        logger.error("--wait-subscribers-s must be >= 0")
        return 2
    try:
        for m in args.mute:
            parse_mute(m)
        for d in args.drop:
            parse_drop(d)
        parse_remaps(args.remap)
    except ValueError as err:
        logger.error("%s", err)
        return 2
    if not args.bag.exists():
        logger.error("bag %s does not exist", args.bag)
        return 2
    rclpy.init(args=None)
    try:
        counts = replay(args.bag, args.rate, args.loop, args.mute, args.wait_subscribers_s, not args.no_clock, args.topics,
                        drops=args.drop, seed=args.seed, remaps=args.remap)
        logger.info("done: %d published, %d muted, %d dropped, %d loop(s)", counts["published"], counts["muted"],
                    counts["dropped"], counts["loops"])
        if args.report is not None:
            args.report.write_text(json.dumps(counts))
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
