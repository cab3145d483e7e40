"""``marker_array_cdr`` (what the node publishes) decodes to the same message as ``marker_array``."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import MarkerArray

from crossmodal_ros.core.markers import line_strips, text_labels
from crossmodal_ros.core.types import Predictions
from crossmodal_ros.data.rosbags_messages import jazzy_typestore
from crossmodal_ros.ros.conversions import marker_array, marker_array_cdr


@pytest.mark.parametrize("k", [0, 1, 5, 40])
@pytest.mark.parametrize("lifetime_s", [0.0, 0.5, 1.25])
@pytest.mark.parametrize("frame", ["odom", "odom_é", "map12", "o"])
def test_cdr_bytes_decode_like_rclpy(k, lifetime_s, frame):
    rng = np.random.default_rng(k)
    pred = Predictions(stamp_ns=1765630000123456789, frame_id=frame, track_ids=np.arange(k) * 977 + 2**33,
                       class_ids=np.arange(k) % 7, trajectories=rng.normal(size=(k, 20, 10, 2)).astype(np.float32),
                       scores=np.tile(np.linspace(1, 0.5, 20, dtype=np.float32), (k, 1)), branch="rgb", backend="x",
                       dt_s=0.4, current_xy=rng.normal(size=(k, 2)).astype(np.float32), stage_ms={})
    strips = line_strips(pred, 6, 0.3)
    labels = text_labels(pred, 0.3) if k % 2 else []
    ref = serialize_message(marker_array(strips, pred.stamp_ns, pred.frame_id, lifetime_s, 0.2, labels))
    fast = marker_array_cdr(strips, pred.stamp_ns, pred.frame_id, lifetime_s, 0.2, labels)
    assert len(fast) == len(ref)  # same layout; padding bytes may differ (rclpy leaves them unset)
    assert deserialize_message(fast, MarkerArray) == deserialize_message(ref, MarkerArray)
    # the strict pure-Python reader (rosbags, used by the probe and bag tools) reads it the same way
    ts = jazzy_typestore()
    a = ts.deserialize_cdr(fast, "visualization_msgs/msg/MarkerArray")
    b = ts.deserialize_cdr(ref, "visualization_msgs/msg/MarkerArray")
    assert len(a.markers) == len(b.markers) == len(strips) + len(labels) + 1
    if labels:
        assert a.markers[-1].text == labels[-1].text and a.markers[-1].type == 9
    for x, y in zip(a.markers, b.markers):
        assert (x.header, x.ns, x.id, x.type, x.action, x.pose, x.scale, x.color, x.lifetime, x.text) == \
            (y.header, y.ns, y.id, y.type, y.action, y.pose, y.scale, y.color, y.lifetime, y.text)
        assert np.array_equal([(p.x, p.y, p.z) for p in x.points], [(p.x, p.y, p.z) for p in y.points])
