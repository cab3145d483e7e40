"""A probe that records what the predictor publishes (markers, branch, diagnostics) over DDS.

Subscriptions are raw (CDR bytes): messages are kept as received, decoded with ``rosbags`` for
summaries, and can be written to a bag unchanged. Used by the demo and the integration tests.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.data.rosbags_messages import jazzy_typestore

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass
class Received:
    topic: str
    msgtype: str
    receipt_ns: int  # time.time_ns() at receipt
    raw: bytes


@dataclass
class Recording:
    messages: list[Received] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def of(self, topic: str) -> list[Received]:
        with self.lock:
            return [m for m in self.messages if m.topic == topic]

    def decoded(self, topic: str) -> list:
        ts = jazzy_typestore()
        return [ts.deserialize_cdr(m.raw, m.msgtype) for m in self.of(topic)]


class PredictorProbe(Node):
    """Subscribes to ``<predictor>/markers``, ``<predictor>/active_branch`` and ``/diagnostics``."""

    def __init__(self, predictor_name: str = "/crossmodal_predictor", **kwargs):
        super().__init__("crossmodal_probe", **kwargs)
        self.recording = Recording()
        self.topics = {
            f"{predictor_name}/markers": ("visualization_msgs/msg/MarkerArray", MarkerArray, RELIABLE),
            f"{predictor_name}/active_branch": ("std_msgs/msg/String", String, LATCHED),
            DIAGNOSTICS_TOPIC: ("diagnostic_msgs/msg/DiagnosticArray", DiagnosticArray, RELIABLE),
        }
        for topic, (msgtype, cls, qos) in self.topics.items():
            self.create_subscription(cls, topic, self._callback(topic, msgtype), qos, raw=True)

    def _callback(self, topic: str, msgtype: str):
        def on_message(raw: bytes) -> None:
            with self.recording.lock:
                self.recording.messages.append(Received(topic, msgtype, time.time_ns(), bytes(raw)))
        return on_message

    def wait_for_predictor(self, timeout_s: float) -> bool:
        """True once every probed topic has a publisher (the node is up and discovered)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(self.count_publishers(t) > 0 for t in self.topics):
                return True
            time.sleep(0.05)
        return False

    def wait_for_count(self, topic: str, count: int, timeout_s: float) -> bool:
        """True once ``count`` messages of ``topic`` have been received (the tail of a replay)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if len(self.recording.of(topic)) >= count:
                return True
            time.sleep(0.1)
        return False

    def write_bag(self, path: Path) -> None:
        """Write everything received to an MCAP bag at receipt time."""
        ts = jazzy_typestore()
        with Writer(Path(path), version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            conns = {t: writer.add_connection(t, mt, typestore=ts) for t, (mt, _, _) in self.topics.items()}
            with self.recording.lock:
                for m in self.recording.messages:
                    writer.write(conns[m.topic], m.receipt_ns, m.raw)
