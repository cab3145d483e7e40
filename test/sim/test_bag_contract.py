"""The bag's topics, types, frames, stamps and sidecars match DESIGN §4 / the sim contract."""

from __future__ import annotations

import json

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from crossmodal_ros.core.readers import stamp_to_ns
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.sim import generate_recording
from crossmodal_ros.data.bag_messages import TYPESTORE
from crossmodal_ros.sim.recording import EPOCH_NS, TOPIC_TYPES

FRAMES = {
    "/sensing/lidar/points": "lidar",
    "/sensing/camera/front/image_raw": "camera_front_optical",
    "/sensing/camera/front/semantic": "camera_front_optical",
    "/sensing/camera/front/camera_info": "camera_front_optical",
    "/localization/odometry": "odom",
}


def _read(bag_path):
    out = {}
    with AnyReader([bag_path], default_typestore=TYPESTORE) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t_ns, reader.deserialize(raw, conn.msgtype)))
    return types, out


def test_topics_types_frames_and_rates(short_recording):
    types, msgs = _read(short_recording.bag_path)
    assert types == TOPIC_TYPES
    for topic, items in msgs.items():
        assert len(items) == 20, topic
        if topic == "/perception/tracked_objects":  # MarkerArray has no header: every marker's stamp = bag time
            assert all(stamp_to_ns(mk.header.stamp) == t for t, m in items for mk in m.markers)
            stamps = np.array([t for t, _ in items])
        else:
            stamps = np.array([stamp_to_ns(m.header.stamp) for _, m in items])
        assert np.array_equal(stamps, np.array([t for t, _ in items])), "bag time must equal header stamp"
        assert stamps[0] == EPOCH_NS
        assert np.all(np.diff(stamps) == 100_000_000), "10 Hz"
        if topic in FRAMES:
            assert all(m.header.frame_id == FRAMES[topic] for _, m in items), topic


def test_message_contents(short_recording):
    _, msgs = _read(short_recording.bag_path)
    cloud = msgs["/sensing/lidar/points"][5][1]
    assert cloud.height == 1 and not cloud.is_bigendian
    assert [(f.name, f.offset, f.datatype) for f in cloud.fields] == [
        ("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4)]
    assert cloud.row_step == cloud.point_step * cloud.width and len(cloud.data) == cloud.row_step
    assert cloud.width > 10000
    img = msgs["/sensing/camera/front/image_raw"][0][1]
    assert (img.encoding, img.width, img.height, img.step) == ("rgb8", 621, 188, 621 * 3)
    sem = msgs["/sensing/camera/front/semantic"][0][1]
    assert (sem.encoding, sem.width, sem.height, sem.step) == ("mono8", 621, 188, 621)
    labels = np.asarray(sem.data)
    assert set(np.unique(labels)) <= set(range(19))
    info = msgs["/sensing/camera/front/camera_info"][0][1]
    assert np.allclose(np.asarray(info.k).reshape(3, 3), [[360.8, 0, 304.8], [0, 360.8, 86.5], [0, 0, 1]])
    assert info.distortion_model == "plumb_bob" and (info.width, info.height) == (621, 188)
    odom = msgs["/localization/odometry"][0][1]
    assert odom.child_frame_id == "base_link"
    n_markers = 0
    for _, arr in msgs["/perception/tracked_objects"]:
        for m in arr.markers:
            n_markers += 1
            assert m.header.frame_id == "odom" and m.type == 1 and m.action == 0
            assert m.ns in AGENT_CLASSES
            assert abs(m.pose.position.z - m.scale.z / 2) < 1e-9
            assert m.lifetime.sec == 0 and m.lifetime.nanosec == 0
    assert n_markers > 20


def test_sidecars(short_recording):
    gt = np.load(short_recording.ground_truth_path)
    for k in ("stamp_ns", "agent_id", "class_id", "assoc_stamp_ns", "assoc_track_id", "assoc_agent_id", "ego_stamp_ns"):
        assert gt[k].dtype == np.int64, k
    for k in ("x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps", "length_m", "width_m", "height_m", "ego_x_m", "ego_y_m", "ego_yaw_rad"):
        assert gt[k].dtype == np.float64 and gt[k].shape in (gt["stamp_ns"].shape, gt["ego_stamp_ns"].shape), k
    assert len(np.unique(gt["stamp_ns"])) == 20 and len(gt["ego_stamp_ns"]) == 20
    # every published track belongs to a GT agent present at that stamp
    gt_pairs = set(zip(gt["stamp_ns"].tolist(), gt["agent_id"].tolist()))
    assert all(p in gt_pairs for p in zip(gt["assoc_stamp_ns"].tolist(), gt["assoc_agent_id"].tolist()))
    ext = yaml.safe_load(short_recording.extrinsics_path.read_text())
    assert np.allclose(np.array(ext["lidar"]["T_ego_from_lidar"])[:3, 3], [1.0, 0.0, 1.8])
    assert ext["camera_front"]["frame_id"] == "camera_front_optical"
    scen = json.loads(short_recording.scenario_path.read_text())
    assert scen["seed"] == 11 and scen["layout"] == "four_way" and scen["version"]


def test_tracks_match_ground_truth(short_recording):
    _, msgs = _read(short_recording.bag_path)
    gt = np.load(short_recording.ground_truth_path)
    errs = []
    for t_ns, arr in msgs["/perception/tracked_objects"]:
        sel = gt["assoc_stamp_ns"] == t_ns
        tid_to_agent = dict(zip(gt["assoc_track_id"][sel].tolist(), gt["assoc_agent_id"][sel].tolist()))
        for m in arr.markers:
            aid = tid_to_agent[m.id]
            row = np.nonzero((gt["stamp_ns"] == t_ns) & (gt["agent_id"] == aid))[0][0]
            errs.append(np.hypot(m.pose.position.x - gt["x_m"][row], m.pose.position.y - gt["y_m"][row]))
    errs = np.array(errs)
    assert 0.05 < np.median(errs) < 0.4 and errs.max() < 1.5


def test_sqlite3_storage(tmp_path):
    paths = generate_recording(tmp_path / "rec", seed=3, duration_s=0.3, storage="sqlite3", layout="straight",
                               num_agents=6, camera=False)
    types, msgs = _read(paths.bag_path)
    assert set(types) == {"/sensing/lidar/points", "/perception/tracked_objects", "/localization/odometry"}
    assert all(len(v) == 3 for v in msgs.values())
