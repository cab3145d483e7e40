"""Bag reading, ground-truth targets, dataset extraction/reading/collation, and the parity of
online windows with dataset samples. Uses a tiny bag written here with rosbags (no simulator)."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from crossmodal_ros.core.camera import camera_extrinsics
from crossmodal_ros.core.geometry import quaternion_from_yaw, se3_from_xyz_rpy, invert_se2, se2_matrix, transform_points_2d
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS, INPUT_KINDS, MESSAGE_TYPE
from crossmodal_ros.core.inputs import build_model_inputs, fill_targets
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.windows import InputPipeline
from crossmodal_ros.data.bag_reading import read_bag, feed, ReadStats
from crossmodal_ros.data.dataset import (
    TrajectoryDataset, build_dataset, collate_samples, extract_bag, load_extrinsics,
)
from crossmodal_ros.data.ground_truth import GroundTruth, future_targets
from crossmodal_ros.core.muting import MuteWindow
from crossmodal_ros.sim.recording import generate_recording
from crossmodal_ros.data.rosbags_messages import jazzy_typestore

K_CAM = np.array([[360.8, 0.0, 304.8], [0.0, 360.8, 86.5], [0.0, 0.0, 1.0]])
T_LIDAR = se3_from_xyz_rpy([1.0, 0.0, 1.8], [0, 0, 0])
T_CAM = camera_extrinsics([1.6, 0.0, 1.5], [0, 0, 0])
DURATION_S = 8.0
EGO_SPEED, EGO_YAW_RATE = 5.0, 0.1


def ego_pose(t):
    yaw = EGO_YAW_RATE * t
    r = EGO_SPEED / EGO_YAW_RATE
    return np.array([r * np.sin(yaw), r * (1 - np.cos(yaw))]), yaw


def agent_states(t):
    """Three agents in odom: parked car, car driving +x at 6 m/s, pedestrian crossing."""
    return {
        0: (np.array([30.0, 6.0]), 0.3, (4.2, 1.8, 1.5), "car"),
        1: (np.array([8.0 + 6.0 * t, -3.0]), 0.0, (4.5, 1.9, 1.6), "car"),
        2: (np.array([20.0, -6.0 + 1.2 * t]), np.pi / 2, (0.6, 0.6, 1.7), "pedestrian"),
    }


def write_bag(root: Path) -> Path:
    from rosbags.rosbag2 import Writer

    ts = jazzy_typestore()
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]
    Point, Quat, Vec3 = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    Pose, PoseCov = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseWithCovariance"]
    Twist, TwistCov = T["geometry_msgs/msg/Twist"], T["geometry_msgs/msg/TwistWithCovariance"]
    Color = T["std_msgs/msg/ColorRGBA"]
    Duration = T["builtin_interfaces/msg/Duration"]

    def header(ns, frame):
        return Header(stamp=Time(sec=ns // NS, nanosec=ns % NS), frame_id=frame)

    def pose(x, y, z, yaw):
        q = quaternion_from_yaw(yaw)
        return Pose(position=Point(x=float(x), y=float(y), z=float(z)), orientation=Quat(x=q[0], y=q[1], z=q[2], w=q[3]))

    def marker(ns_stamp, tid, cls, x, y, z, yaw, ext):
        return T["visualization_msgs/msg/Marker"](
            header=header(ns_stamp, "odom"), ns=cls, id=int(tid), type=1, action=0, pose=pose(x, y, z, yaw),
            scale=Vec3(x=ext[0], y=ext[1], z=ext[2]), color=Color(r=1.0, g=0.0, b=0.0, a=1.0),
            lifetime=Duration(sec=0, nanosec=0), frame_locked=False, points=[], colors=[], texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](header=header(0, ""), format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False)

    pf = T["sensor_msgs/msg/PointField"]
    fields = [pf(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyz")]
    wall = np.column_stack([np.full(300, 35.0), np.linspace(-15, 15, 300), np.tile([0.0, 1.0, 2.0], 100)])
    labels_img = np.full((188, 621), 10, np.uint8)
    labels_img[90:] = 0  # road
    labels_img[90:, :100] = 1  # sidewalk
    rgb = np.zeros((188, 621, 3), np.uint8)
    rgb[90:] = 120

    bag = root / "bag"
    rows = {k: [] for k in ("stamp_ns", "agent_id", "class_id", "x_m", "y_m", "yaw_rad", "vx_mps", "vy_mps",
                            "length_m", "width_m", "height_m")}
    assoc = {"assoc_stamp_ns": [], "assoc_track_id": [], "assoc_agent_id": []}
    ego = {"ego_stamp_ns": [], "ego_x_m": [], "ego_y_m": [], "ego_yaw_rad": []}
    with Writer(bag, version=9) as w:
        c = {kind: w.add_connection(DEFAULT_TOPICS[kind], MESSAGE_TYPE[kind], typestore=ts) for kind in INPUT_KINDS}

        def put(name, stamp, msg):
            w.write(c[name], stamp, ts.serialize_cdr(msg, c[name].msgtype))

        for i in range(int(DURATION_S * 10) + 1):
            stamp = i * NS // 10
            t = i / 10
            exy, eyaw = ego_pose(t)
            put("odometry", stamp, T["nav_msgs/msg/Odometry"](
                header=header(stamp, "odom"), child_frame_id="base_link",
                pose=PoseCov(pose=pose(exy[0], exy[1], 0.0, eyaw), covariance=np.zeros(36)),
                twist=TwistCov(twist=Twist(linear=Vec3(x=EGO_SPEED, y=0.0, z=0.0), angular=Vec3(x=0.0, y=0.0, z=EGO_YAW_RATE)),
                               covariance=np.zeros(36))))
            T_ego_from_odom = invert_se2(se2_matrix(exy[0], exy[1], eyaw))
            wall_ego = np.column_stack([transform_points_2d(T_ego_from_odom, wall[:, :2]), wall[:, 2]])
            pts = (wall_ego - T_LIDAR[:3, 3]).astype(np.float32)
            put("lidar", stamp, T["sensor_msgs/msg/PointCloud2"](
                header=header(stamp, "lidar"), height=1, width=len(pts), fields=fields, is_bigendian=False,
                point_step=12, row_step=12 * len(pts), data=pts.tobytes() and np.frombuffer(pts.tobytes(), np.uint8),
                is_dense=True))
            for name, img, enc, ch in (("camera", rgb, "rgb8", 3), ("semantic", labels_img, "mono8", 1)):
                put(name, stamp, T["sensor_msgs/msg/Image"](
                    header=header(stamp, "camera_front_optical"), height=188, width=621, encoding=enc,
                    is_bigendian=0, step=621 * ch, data=np.ascontiguousarray(img).reshape(-1)))
            if i % 10 == 0:
                put("camera_info", stamp, T["sensor_msgs/msg/CameraInfo"](
                    header=header(stamp, "camera_front_optical"), height=188, width=621, distortion_model="plumb_bob",
                    d=np.zeros(5), k=K_CAM.reshape(-1), r=np.eye(3).reshape(-1),
                    p=np.concatenate([K_CAM, np.zeros((3, 1))], axis=1).reshape(-1), binning_x=0, binning_y=0,
                    roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)))
            markers = []
            for aid, (xy, yaw, ext, cls) in agent_states(t).items():
                markers.append(marker(stamp, 100 + aid, cls, xy[0], xy[1], ext[2] / 2, yaw, ext))
                for key, val in zip(rows, (stamp, aid, 0, xy[0], xy[1], yaw, 0.0, 0.0, *ext)):
                    rows[key].append(val)
                assoc["assoc_stamp_ns"].append(stamp)
                assoc["assoc_track_id"].append(100 + aid)
                assoc["assoc_agent_id"].append(aid)
            put("tracks", stamp, T["visualization_msgs/msg/MarkerArray"](markers=markers))
            for key, val in zip(ego, (stamp, exy[0], exy[1], eyaw)):
                ego[key].append(val)
    np.savez(bag / "ground_truth.npz", **{k: np.asarray(v) for k, v in {**rows, **assoc, **ego}.items()})
    with open(bag / "extrinsics.yaml", "w") as fh:
        yaml.safe_dump({"lidar": {"T_ego_from_lidar": T_LIDAR.tolist()},
                        "camera_front": {"T_ego_from_camera_optical": T_CAM.tolist()}}, fh)
    return bag


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("rec"))


def test_read_bag_converts_and_mutes(bag):
    stats = ReadStats()
    kinds = [k for k, _ in read_bag(bag, stats=stats)]
    assert stats.yielded["tracks"] == 81 and stats.yielded["lidar"] == 81 and stats.yielded["camera_info"] == 9
    assert not stats.errors
    stats2 = ReadStats()
    list(read_bag(bag, mute=(MuteWindow(DEFAULT_TOPICS["lidar"], 2.0, 4.0),), stats=stats2))
    assert stats2.muted["lidar"] == 20 and stats2.yielded["lidar"] == 61
    assert set(kinds) == set(INPUT_KINDS)



def test_read_bag_reads_a_renamed_input_through_a_remap_and_mutes_it_by_the_nodes_name(bag, tmp_path):
    from renamed_bags import write_renamed_bag

    lidar = DEFAULT_TOPICS["lidar"]
    renamed = write_renamed_bag(bag, tmp_path / "renamed", {lidar: "/my/points"})
    stats = ReadStats()
    list(read_bag(renamed, stats=stats))
    assert stats.yielded["lidar"] == 0 and stats.yielded["tracks"] == 81  # /my/points is no input
    stats = ReadStats()
    list(read_bag(renamed, {lidar: "/my/points"}, mute=(MuteWindow(lidar, 2.0, 4.0),), stats=stats))
    assert stats.yielded["lidar"] == 61 and stats.muted["lidar"] == 20 and stats.yielded["tracks"] == 81
    with pytest.raises(ValueError, match="not an input of the node"):
        list(read_bag(renamed, {"/my/points": lidar}))

def test_ground_truth_interpolation_and_targets(bag):
    gt = GroundTruth.load(bag / "ground_truth.npz")
    assert gt.agent_for_track(101, 2 * NS) == 1 and gt.agent_for_track(555, 2 * NS) == -1
    xy, ok = gt.agent_xy_at(1, np.array([2 * NS + NS // 20, 100 * NS]))
    assert ok.tolist() == [True, False] and np.allclose(xy[0], [8 + 6 * 2.05, -3.0])
    config = InputsConfig()
    T_lidar, T_cam = load_extrinsics(bag / "extrinsics.yaml")
    pipe = InputPipeline(config, T_lidar, T_cam)
    for kind, obj in read_bag(bag):
        feed(pipe, kind, obj)
        if kind == "tracks" and obj.stamp_ns == 3 * NS:
            break
    w = pipe.window(3 * NS)
    fut, valid, agents = future_targets(gt, w, config.predicted_steps)
    assert valid.all() and sorted(agents.tolist()) == [0, 1, 2]
    # the parked car's future equals its past (window frame), though the ego moved and turned
    i = int(np.nonzero(w.agents.track_ids == 100)[0][0])
    assert np.allclose(fut[i], w.agents.past_xy_m[i, 0], atol=1e-6)
    j = int(np.nonzero(w.agents.track_ids == 101)[0][0])
    step = np.linalg.norm(np.diff(fut[j], axis=0), axis=1)
    assert np.allclose(step, 6.0 * 0.4, atol=1e-6)


def test_extract_read_collate(bag, tmp_path):
    config = InputsConfig()
    desc = build_dataset([bag], tmp_path / "ds", config, stride_s=0.4, workers=1, progress=False)
    t = desc["totals"]
    # windows at 1.6..8 s every 0.4 s (after a full observed span); futures past 8 s incomplete
    assert t["skipped"] == {"incomplete_future": 10}
    assert t["samples"] == 7 and t["windows_considered"] == 17
    on_disk = json.loads((tmp_path / "ds" / "dataset.json").read_text())
    assert on_disk["flow_method"].startswith("dis") and on_disk["inputs_config"]["bev"]["size_px"] == 160
    ds = TrajectoryDataset(tmp_path / "ds")
    assert len(ds) == 7 and ds.inputs_config == config
    s = ds[0]
    assert s["bev_static"].dtype == np.float32 and s["bev_static"].shape == (11, 160, 160)
    assert s["frontal_static"].shape == (8, 125, 414) and s["bev_flow"].shape == (4, 2, 160, 160)
    assert s["bev_future_m"].shape == (3, 10, 2) and s["future_valid"].all()
    batch = collate_samples([ds[0], ds[1]])
    assert tuple(batch["bev_past_m"].shape) == (2, 3, 5, 2) and batch["agent_mask"].all()
    # padding: drop an agent from one sample
    small = {k: (v[:1] if k in ("bev_past_m", "class_ids", "track_ids", "past_valid", "future_valid",
                                "bev_future_m", "neighbor_idx", "frontal_past_px", "frontal_valid",
                                "frontal_future_px", "frontal_future_in_front", "gt_agent_ids") else v)
             for k, v in ds[2].items()}
    batch = collate_samples([small, ds[1]])
    assert batch["agent_mask"].tolist() == [[True, False, False], [True, True, True]]
    assert (batch["neighbor_idx"][0, 1:] == -1).all()
    per_sample = desc["totals"]["bytes_per_sample"]
    assert per_sample < 400_000, per_sample


def test_online_window_equals_dataset_sample(bag, tmp_path):
    """The node's path (pipeline fed in arrival order, window at a tracks stamp, build_model_inputs)
    gives the stored sample: exact for everything but the float16 flows."""
    config = InputsConfig()
    stats = extract_bag(bag, tmp_path / "ds", config, stride_s=0.8)
    assert stats.samples_written > 0
    from crossmodal_ros.data.dataset import write_dataset_json
    write_dataset_json(tmp_path / "ds", config, "dis:ultrafast", ("bev", "frontal"), 0.8)
    ds = TrajectoryDataset(tmp_path / "ds")
    entry = ds.samples[1]
    sample = ds[1]
    T_lidar, T_cam = load_extrinsics(bag / "extrinsics.yaml")
    pipe = InputPipeline(config, T_lidar, T_cam)
    for kind, obj in read_bag(bag):
        feed(pipe, kind, obj)
        if kind == "tracks" and obj.stamp_ns == entry["stamp_ns"]:
            break
    w = pipe.window(entry["stamp_ns"])
    online = build_model_inputs(w, config).as_dict()
    assert set(online) <= set(sample)
    for name, value in online.items():
        if name.endswith("_flow"):
            assert np.allclose(sample[name], value, atol=2e-2, rtol=1e-3), name
        else:
            assert np.array_equal(sample[name], value), name


def test_simulator_recording_parity(tmp_path):
    """Same parity on a simulator recording (noisy tracker, ray-cast LiDAR, rendered labels)."""
    rec = generate_recording(tmp_path / "rec", seed=3, duration_s=6.6)
    config = InputsConfig()
    stats = extract_bag(rec.bag_path, tmp_path / "ds", config, stride_s=0.4)
    assert stats.samples_written >= 2, stats
    from crossmodal_ros.data.dataset import write_dataset_json
    write_dataset_json(tmp_path / "ds", config, "dis:ultrafast", ("bev", "frontal"), 0.4)
    ds = TrajectoryDataset(tmp_path / "ds")
    want = {e["stamp_ns"]: i for i, e in enumerate(ds.samples)}
    T_lidar, T_cam = load_extrinsics(rec.extrinsics_path)
    pipe = InputPipeline(config, T_lidar, T_cam)
    gt = GroundTruth.load(rec.ground_truth_path)
    checked = 0
    for kind, obj in read_bag(rec.bag_path):
        feed(pipe, kind, obj)
        if kind == "tracks" and obj.stamp_ns in want:
            w = pipe.window(obj.stamp_ns)
            online = build_model_inputs(w, config)
            fut, valid, _ = future_targets(gt, w, config.predicted_steps)
            online = fill_targets(online, w, fut, valid, config).as_dict()
            sample = ds[want[obj.stamp_ns]]
            for name, value in online.items():
                if name.endswith("_flow"):
                    assert np.allclose(sample[name], value, atol=2e-2, rtol=1e-3), name
                else:
                    assert np.array_equal(sample[name], value), name
            assert sample["bev_static"][0].any() and sample["frontal_static"].any()
            checked += 1
    assert checked == stats.samples_written


def test_cli_two_bags_two_processes(bag, tmp_path, capsys):
    import shutil
    from crossmodal_ros.tools.dataset import main
    bags = []
    for name in ("a", "b"):
        shutil.copytree(bag, tmp_path / name)
        bags.append(str(tmp_path / name))
    out = tmp_path / "ds"
    assert main(["build", *bags, "--out", str(out), "--workers", "2", "--no-progress", "--stride-s", "0.8"]) == 0
    text = capsys.readouterr().out
    assert "samples: 8 from 2 bag(s)" in text and "incomplete future" in text
    assert len(TrajectoryDataset(out)) == 8
    assert main(["build", bags[0], "--out", str(out), "--no-progress"]) == 2  # refuses to overwrite
    assert main(["build", bags[0], "--out", str(tmp_path / "x"), "--set", "flow_method=nope"]) == 2
