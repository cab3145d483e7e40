"""``crossmodal-predict-bag`` writes PredictedObjects into its MCAP with the type registered: a fresh
reader decodes them from the bag's own schema (no autoware_perception_msgs installed)."""

import numpy as np
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from crossmodal_ros.core.geometry import yaw_from_quaternion
from crossmodal_ros.data.prediction_bag import PREDICTED_OBJECTS_TOPIC
from crossmodal_ros.tools.predict_bag import main

TYPE = "autoware_perception_msgs/msg/PredictedObjects"


def test_predicted_objects_in_the_output_bag_decode_with_its_schema(tiny_bag, tmp_path):
    out = tmp_path / "pred"
    assert main([str(tiny_bag), "--out", str(out), "--checkpoint", "constant_velocity"]) == 0
    mcap_file = next(out.glob("*.mcap"))
    with open(mcap_file, "rb") as f:
        schemas = {s.name: s for s in make_reader(f).get_summary().schemas.values()}
    assert TYPE in schemas and schemas[TYPE].encoding == "ros2msg"
    assert b"geometry_msgs/Pose[<=100] path" in schemas[TYPE].data or b"PredictedPath" in schemas[TYPE].data
    with AnyReader([out]) as reader:  # the reader's types come from the bag's schemas
        conns = [c for c in reader.connections if c.topic == PREDICTED_OBJECTS_TOPIC]
        assert conns and conns[0].msgtype == TYPE and conns[0].msgcount == 60
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)]
    last = msgs[-1]
    assert last.header.frame_id == "odom" and len(last.objects) == 3  # every tracked object
    ids = sorted(int.from_bytes(bytes(o.object_id.uuid), "big") for o in last.objects)
    assert ids == [1, 2, 3]
    for o in last.objects:
        paths = o.kinematics.predicted_paths
        assert len(paths) == 1 and np.isclose(paths[0].confidence, 1.0)  # constant velocity: one mode
        path = paths[0].path
        init = o.kinematics.initial_pose_with_covariance.pose
        assert len(path) == 11 and path[0].position == init.position
        assert (paths[0].time_step.sec, paths[0].time_step.nanosec) == (0, 400_000_000)
        step = np.array([path[5].position.x - path[4].position.x, path[5].position.y - path[4].position.y])
        if np.hypot(*step) > 0.05:  # yaw tangent to the path
            q = path[5].orientation
            assert np.isclose(yaw_from_quaternion(q.x, q.y, q.z, q.w), np.arctan2(step[1], step[0]), atol=1e-6)
