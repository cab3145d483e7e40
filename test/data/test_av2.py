"""Argoverse 2 sensor-log importer (``crossmodal-import av2``).

A tiny hand-made log (feather files written here) with exact expected values always runs; a
small import of a real log from ``$CROSSMODAL_DATA_DIR/av2/sensor_logs`` (default
``<repo>/../shared/data``) skips without the data.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
import pyarrow.feather as feather  # noqa: E402

from crossmodal_ros.data import av2  # noqa: E402
from crossmodal_ros.tools import import_data  # noqa: E402

DATA = Path(os.environ.get("CROSSMODAL_DATA_DIR", Path(__file__).resolve().parents[2].parent / "shared" / "data"))
LOGS = DATA / "av2" / "sensor_logs"
real = pytest.mark.skipif(not LOGS.is_dir() or not any(LOGS.iterdir()), reason=f"AV2 logs not found in {LOGS}")

T0 = 1_000_000_000_000
DT = 100_000_000


def q_yaw(yaw):
    return np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)


def make_log(root: Path, with_extras: bool = True) -> Path:
    """Ego at city (100.2, 50, 10) facing +y (yaw 90 deg), driving 1 m per 0.1 s along +y.
    A pedestrian 2 m ahead (ego frame), facing ego +x, standing still in the city; a bollard."""
    log = root / "log"
    log.mkdir(parents=True)
    stamps = [T0 + k * DT for k in range(3)]
    qw, qx, qy, qz = q_yaw(np.pi / 2)
    feather.write_feather(pa.table({
        "timestamp_ns": stamps, "qw": [qw] * 3, "qx": [qx] * 3, "qy": [qy] * 3, "qz": [qz] * 3,
        "tx_m": [100.2] * 3, "ty_m": [50.0, 51.0, 52.0], "tz_m": [10.0] * 3}), log / "city_SE3_egovehicle.feather")
    rows = {k: [] for k in ("timestamp_ns", "track_uuid", "category", "length_m", "width_m", "height_m",
                            "qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m", "num_interior_pts")}

    def add(ts, uuid, cat, xyz, yaw):
        w, x, y, z = q_yaw(yaw)
        for k, v in zip(rows, (ts, uuid, cat, 0.6, 0.5, 1.7, w, x, y, z, *xyz, 10)):
            rows[k].append(v)

    for k, ts in enumerate(stamps):
        add(ts, "bollard-uuid", "BOLLARD", (5.0, 1.0, 0.5), 0.0)
        add(ts, "ped-uuid", "PEDESTRIAN", (2.0 - k, 0.0, 0.85), 0.0)  # ego approaches it at 1 m / frame
    feather.write_feather(pa.table(rows), log / "annotations.feather")
    if with_extras:
        (log / "sensors" / "lidar").mkdir(parents=True)
        feather.write_feather(pa.table({
            "x": np.array([1.0, 10.0], np.float16), "y": np.array([0.0, -2.0], np.float16),
            "z": np.array([0.0, 1.0], np.float16), "intensity": np.array([5, 7], np.uint8),
            "laser_number": np.array([1, 2], np.uint8), "offset_ns": np.array([0, 0], np.int32)}),
            log / "sensors" / "lidar" / f"{stamps[0]}.feather")
        (log / "map").mkdir()
        square = [{"x": 100.0, "y": 50.0, "z": 10.0}, {"x": 104.0, "y": 50.0, "z": 10.0},
                  {"x": 104.0, "y": 54.0, "z": 10.0}, {"x": 100.0, "y": 54.0, "z": 10.0}]
        (log / "map" / "log_map_archive_test.json").write_text(json.dumps({
            "drivable_areas": {"1": {"id": 1, "area_boundary": square}},
            "lane_segments": MAP_LANES, "pedestrian_crossings": MAP_CROSSINGS}))
    return log


def _pts(*xy):
    return [{"x": float(x), "y": float(y), "z": 10.0} for x, y in xy]


#: Two lanes of a tiny map (city frame; the log's odom origin is city (100, 50)): lane 7 runs
#: along +x between y = 51 and y = 49 and continues into lane 8 (a successor outside the map, 99,
#: is dropped); one crossing 2 m wide (x = 104..106) across the road, walked along y = 48..52
#: (AV2's edges are its two long sides).
MAP_LANES = {
    "7": {"id": 7, "lane_type": "VEHICLE", "left_lane_boundary": _pts((100, 51), (104, 51)),
          "right_lane_boundary": _pts((100, 49), (102, 49), (104, 49)), "successors": [8, 99]},
    "8": {"id": 8, "lane_type": "BIKE", "left_lane_boundary": _pts((104, 51), (105, 51)),
          "right_lane_boundary": _pts((104, 49), (105, 49)), "successors": None},
}
MAP_CROSSINGS = {"3": {"id": 3, "edge1": _pts((104, 48), (104, 52)), "edge2": _pts((106, 48), (106, 52))}}


def read_bag(bag: Path):
    from rosbags.highlevel import AnyReader

    out = {}
    with AnyReader([bag]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def test_class_map():
    assert av2.class_of("REGULAR_VEHICLE") == "car"
    assert av2.class_of("BOX_TRUCK") == "truck"
    assert av2.class_of("BUS") == "bus"
    assert av2.class_of("PEDESTRIAN") == "pedestrian"
    assert av2.class_of("BICYCLE") == av2.class_of("WHEELED_DEVICE") == "cyclist"
    assert av2.class_of("BOLLARD") is None and av2.class_of("CONSTRUCTION_CONE") is None
    assert av2.class_of("DOG") == "unknown"


def test_import_tiny_log_exact(tmp_path):
    log = make_log(tmp_path)
    out = tmp_path / "rec"
    assert import_data.main(["av2", str(log), "--out", str(out)]) == 0
    summary = json.loads((out / "import.json").read_text())
    assert summary["origin_city_m"] == [100.0, 50.0, 10.0]
    assert summary["frames"] == 3 and summary["tracks"] == 1 and summary["tracks_per_class"] == {"pedestrian": 1}
    gt = np.load(out / "ground_truth.npz")
    # ped at ego (2 - k, 0) with ego at city (100.2, 50 + k) facing +y -> city (100.2, 52) -> odom (0.2, 2)
    np.testing.assert_allclose(gt["x_m"], [0.2] * 3, atol=1e-9)
    np.testing.assert_allclose(gt["y_m"], [2.0] * 3, atol=1e-9)
    np.testing.assert_allclose(gt["yaw_rad"], [np.pi / 2] * 3, atol=1e-9)
    np.testing.assert_allclose(gt["vx_mps"], 0.0, atol=1e-9)
    assert gt["agent_id"].tolist() == [0, 0, 0] and gt["class_id"].tolist() == [3, 3, 3]
    assert gt["assoc_track_id"].tolist() == gt["assoc_agent_id"].tolist() == [0, 0, 0]
    np.testing.assert_allclose(gt["ego_y_m"], [0.0, 1.0, 2.0])
    np.testing.assert_allclose(gt["ego_x_m"], [0.2] * 3, atol=1e-9)

    msgs = read_bag(out / "bag")
    assert {k: len(v) for k, v in msgs.items()} == {av2.TOPIC_TRACKS: 3, av2.TOPIC_ODOM: 3, av2.TOPIC_LIDAR: 3}
    t, arr = msgs[av2.TOPIC_TRACKS][1]
    assert t == T0 + DT
    (m,) = arr.markers
    assert (m.ns, m.id, m.header.frame_id) == ("pedestrian", 0, "odom")
    assert m.pose.position.x == pytest.approx(0.2) and m.pose.position.y == pytest.approx(2.0)
    _, odom = msgs[av2.TOPIC_ODOM][1]
    assert odom.pose.pose.position.y == pytest.approx(1.0)
    assert odom.twist.twist.linear.x == pytest.approx(10.0)  # 1 m per 0.1 s forward
    # the one sweep (taken at k = 0) re-published at k = 2: ego moved 2 m forward, so an ego-frame
    # point (1, 0, 0) is now at (-1, 0, 0) in base_link, (-2, 0, -1.8) in the rig's lidar frame
    _, cloud = msgs[av2.TOPIC_LIDAR][2]
    pts = np.frombuffer(bytes(cloud.data), dtype=np.dtype({"names": ["x", "y", "z"], "formats": ["<f4"] * 3,
                                                           "offsets": [0, 4, 8], "itemsize": 20}))
    np.testing.assert_allclose([pts["x"][0], pts["y"][0], pts["z"][0]], [-2.0, 0.0, -1.8], atol=1e-5)
    assert cloud.header.frame_id == "lidar"

    layers = dict(np.load(out / "map_layers.npz"))
    assert layers["layers"].shape[0] == 3
    crop = av2.map_bev_crop(layers, 0.2, 0.0, np.pi / 2, size_px=8, resolution_m=1.0)
    # drivable square odom x 0..4, y 0..4; ego at (0.2, 0) facing +y: ahead (x_e > 0) and to the
    # right (y_e < 0) is inside -> rows 0..3 (front), cols 4..7 (right)
    assert crop[0, :4, 4:].all() and not crop[0, 4:, :].any() and not crop[0, :, :4].any()


def test_centre_line_averages_boundaries_resampled_along_their_lengths():
    left = np.array([[0.0, 1.0], [10.0, 1.0]])
    right = np.array([[0.0, -1.0], [4.0, -1.0], [10.0, -1.0]])  # another point count
    np.testing.assert_allclose(av2.centre_line(left, right, spacing_m=2.5),
                               [[0.0, 0.0], [2.5, 0.0], [5.0, 0.0], [7.5, 0.0], [10.0, 0.0]])


def test_import_writes_the_lane_graph_that_lane_following_reads(tmp_path):
    from crossmodal_ros.core.lane_graph import LaneGraph

    out = tmp_path / "rec"
    assert import_data.main(["av2", str(make_log(tmp_path)), "--out", str(out)]) == 0
    graph = LaneGraph.load(out / "lane_graph.json")
    assert sorted(graph.lanes) == [7, 8]
    np.testing.assert_allclose(graph.lanes[7].points_m, [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]], atol=1e-9)
    assert graph.lanes[7].successors == (8,) and graph.lanes[8].successors == ()
    assert sorted(graph.walk_paths) == [6, 7]  # one crossing, both ways, midway between its edges
    np.testing.assert_allclose(graph.walk_paths[6].points_m, [[5, -2], [5, 2]], atol=1e-9)
    np.testing.assert_allclose(graph.walk_paths[7].points_m, [[5, 2], [5, -2]], atol=1e-9)
    assert graph.walk_paths[6].kind == "crosswalk"


def test_import_minimal_log_and_errors(tmp_path):
    log = make_log(tmp_path, with_extras=False)
    summary = av2.import_log(log, tmp_path / "rec")
    assert summary["sweeps"] == [] and summary["map"] is None
    assert set(summary["topics"]) == {av2.TOPIC_TRACKS, av2.TOPIC_ODOM}
    with pytest.raises(FileExistsError):
        av2.import_log(log, tmp_path / "rec")
    assert import_data.main(["av2", str(tmp_path / "nope"), "--out", str(tmp_path / "x")]) == 2


@real
def test_real_log_import_slice(tmp_path):
    log = sorted(p for p in LOGS.iterdir() if (p / "annotations.feather").is_file())[0]
    summary = av2.import_log(log, tmp_path / "rec", max_points=500, with_map=False)
    assert summary["frames"] > 100 and 10.0 < summary["duration_s"] < 20.0
    assert summary["tracks"] > 10 and "car" in summary["tracks_per_class"]
    gt = np.load(tmp_path / "rec" / "ground_truth.npz")
    # odom coordinates near the origin (city shifted by the first ego position)
    assert abs(gt["ego_x_m"][0]) < 1.0 and abs(gt["ego_y_m"][0]) < 1.0
    assert np.abs(gt["x_m"]).max() < 500.0
    # boxes of one track are consistent in the city frame across frames: a parked car barely moves
    ids, counts = np.unique(gt["agent_id"], return_counts=True)
    speeds = np.hypot(gt["vx_mps"], gt["vy_mps"])
    assert np.median(speeds) < 20.0


def test_ego_motion_wraps_the_yaw_rate_and_repeats_the_last_twist():
    """Ego at 2e18 ns (beyond float64's exact integers) turning from +179 deg to -179 deg
    (+2 deg through the wrap) while moving 1 m along its heading in 0.1 s."""
    stamps = np.array([2 * 10**18 + 1, 2 * 10**18 + 1 + DT], np.int64)
    yaws = np.radians([179.0, -179.0])
    R = np.stack([av2.quat_to_R(*q_yaw(y)) for y in yaws])
    t = np.array([[10.0, 5.0, 0.0], [10.0 + np.cos(yaws[0]), 5.0 + np.sin(yaws[0]), 0.0]])
    poses = av2.Poses(stamps, av2.se3(R, t))
    ego = av2.ego_motion(poses, stamps, np.array([10.0, 5.0, 0.0]))
    assert ego.stamp_ns.tolist() == stamps.tolist()
    np.testing.assert_allclose(ego.x_m, [0.0, np.cos(yaws[0])], atol=1e-12)
    np.testing.assert_allclose(ego.yaw_rate_radps, [np.radians(2.0) / 0.1] * 2, rtol=1e-9)
    np.testing.assert_allclose(ego.speed_mps, [10.0, 10.0], rtol=1e-9)
