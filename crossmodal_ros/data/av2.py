"""Argoverse 2 sensor log -> rosbag2 recording in the project's layout (``crossmodal-import av2``).

Input: a log folder with ``annotations.feather`` (3D cuboids in the ego frame at each LiDAR
timestamp, 10 Hz) and ``city_SE3_egovehicle.feather`` (ego poses); optional
``sensors/lidar/<ts>.feather`` sweeps and ``map/log_map_archive_*.json`` (vector map).

Output (the layout ``crossmodal-predict-bag`` / ``crossmodal-dataset`` read, like
``crossmodal_ros.sim.recording``)::

    OUT/bag/                rosbag2 (mcap): /perception/tracked_objects (MarkerArray, odom),
                            /localization/odometry (Odometry odom -> base_link),
                            /sensing/lidar/points (PointCloud2, frame lidar) when sweeps exist
    OUT/ground_truth.npz    annotated boxes in odom (+ identity track association, ego poses)
    OUT/extrinsics.yaml     the node's default rig (lidar at (1, 0, 1.8) in base_link; no camera data)
    OUT/map_layers.npz      (with a map) drivable / lane / crosswalk rasters in odom, 0.5 m
    OUT/lane_graph.json     (with a map) lane centre lines and crosswalks in odom (``core.lane_graph``),
                            so the ``lane_following`` baseline runs on the log
    OUT/import.json         source log, odom origin in the city frame, counts, class map

Frames. ``odom`` = the AV2 city frame shifted by ``origin_city_m`` (the first ego position
rounded to whole metres; no rotation), so coordinates stay small in float32. AV2's ego frame
(x forward, y left, z up, origin on the ground under the rear axle) is taken as ``base_link``.

Tracks: one message per annotation timestamp (bag time = header stamp = the AV2 timestamp);
each cuboid is put in odom with the ego pose at that timestamp (nearest pose row); track ids
are stable integers (order of first appearance of the ``track_uuid``); classes mapped by
:data:`CATEGORY_CLASS`; static categories (bollards, cones, signs, ...) are not tracks.

LiDAR: a log ships 1-2 sweeps, so at every 10 Hz frame the sweep **nearest in time** is
re-published, moved with the ego poses into the current ego frame
(``p_now = T_ego_now^-1 · T_ego_sweep · p``) and then into the ``lidar`` frame of the rig.
The static scene (buildings, parked cars, ground) therefore stays where it is in the world
while the ego drives; moving objects are frozen where they were at the sweep (stale). Sweeps
are subsampled to ``max_points`` (the same points every frame).

Map: lane polygons (between left/right boundaries), drivable-area polygons and crosswalk
polygons rasterised at ``map_resolution_m`` in odom (``map_layers.npz``: ``layers`` (3, H, W)
uint8 0/1, ``x0_m``, ``y0_m``, ``resolution_m``, ``channels``). :func:`map_bev_crop` samples
it in an ego-centred BEV grid (rows = x forward, cols = y left, like ``BevConfig``), i.e. a
static top-down layer usable as extra ``S`` channels. The shipped model does not take them
(its ``S`` is LiDAR-derived), so they are not fed to it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS, LIDAR, MESSAGE_TYPE, ODOMETRY, TRACKS
from crossmodal_ros.core.lane_graph import LANE_GRAPH_VERSION
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import AGENT_CLASSES, CLASS_ID

TOPIC_LIDAR, TOPIC_TRACKS, TOPIC_ODOM = DEFAULT_TOPICS[LIDAR], DEFAULT_TOPICS[TRACKS], DEFAULT_TOPICS[ODOMETRY]
MAP_CHANNELS = ("drivable", "lane", "crosswalk")

#: AV2 category -> project class; categories absent here and in STATIC_CATEGORIES -> "unknown".
CATEGORY_CLASS = {
    "REGULAR_VEHICLE": "car", "LARGE_VEHICLE": "truck", "TRUCK": "truck", "BOX_TRUCK": "truck",
    "TRUCK_CAB": "truck", "VEHICULAR_TRAILER": "truck", "BUS": "bus", "SCHOOL_BUS": "bus",
    "ARTICULATED_BUS": "bus", "PEDESTRIAN": "pedestrian", "STROLLER": "pedestrian", "WHEELCHAIR": "pedestrian",
    "OFFICIAL_SIGNALER": "pedestrian", "BICYCLE": "cyclist", "BICYCLIST": "cyclist", "MOTORCYCLE": "cyclist",
    "MOTORCYCLIST": "cyclist", "WHEELED_DEVICE": "cyclist", "WHEELED_RIDER": "cyclist",
    "RAILED_VEHICLE": "bus",
}
#: Categories that are scenery, not agents (not published as tracks).
STATIC_CATEGORIES = {
    "BOLLARD", "CONSTRUCTION_CONE", "CONSTRUCTION_BARREL", "SIGN", "STOP_SIGN", "MESSAGE_BOARD_TRAILER",
    "MOBILE_PEDESTRIAN_CROSSING_SIGN", "MOBILE_PEDESTRIAN_SIGN", "TRAFFIC_LIGHT_TRAILER",
}


def class_of(category: str) -> str | None:
    """Project class of an AV2 category; None for static scenery."""
    if category in STATIC_CATEGORIES:
        return None
    return CATEGORY_CLASS.get(category, "unknown")


# ------------------------------------------------------------------------------ geometry
def quat_to_R(qw, qx, qy, qz) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (w, x, y, z)."""
    qw, qx, qy, qz = (np.asarray(v, np.float64) for v in (qw, qx, qy, qz))
    R = np.empty(qw.shape + (3, 3))
    R[..., 0, 0] = 1 - 2 * (qy * qy + qz * qz)
    R[..., 0, 1] = 2 * (qx * qy - qz * qw)
    R[..., 0, 2] = 2 * (qx * qz + qy * qw)
    R[..., 1, 0] = 2 * (qx * qy + qz * qw)
    R[..., 1, 1] = 1 - 2 * (qx * qx + qz * qz)
    R[..., 1, 2] = 2 * (qy * qz - qx * qw)
    R[..., 2, 0] = 2 * (qx * qz - qy * qw)
    R[..., 2, 1] = 2 * (qy * qz + qx * qw)
    R[..., 2, 2] = 1 - 2 * (qx * qx + qy * qy)
    return R


def se3(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T


def yaw_of(R: np.ndarray) -> np.ndarray:
    return np.arctan2(R[..., 1, 0], R[..., 0, 0])


# ------------------------------------------------------------------------------ reading
def read_feather(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a feather file as numpy arrays (pyarrow; no pandas needed)."""
    import pyarrow.feather as feather

    table = feather.read_table(str(path))
    out = {}
    for name in table.column_names:
        col = table.column(name)
        try:
            out[name] = col.to_numpy()
        except Exception:  # noqa: BLE001 - any column pyarrow cannot turn into an array is read as objects
            out[name] = np.asarray(col.to_pylist(), dtype=object)
    return out


@dataclass
class Poses:
    """Ego poses (city frame) sorted by time."""

    stamp_ns: np.ndarray  # (P,)
    T_city_ego: np.ndarray  # (P, 4, 4)

    @classmethod
    def load(cls, path: str | Path) -> "Poses":
        d = read_feather(path)
        order = np.argsort(d["timestamp_ns"], kind="stable")
        R = quat_to_R(d["qw"][order], d["qx"][order], d["qy"][order], d["qz"][order])
        t = np.stack([d["tx_m"][order], d["ty_m"][order], d["tz_m"][order]], -1)
        return cls(d["timestamp_ns"][order].astype(np.int64), se3(R, t))

    def nearest(self, stamp_ns: int) -> np.ndarray:
        i = int(np.searchsorted(self.stamp_ns, stamp_ns))
        cands = [j for j in (i - 1, i) if 0 <= j < len(self.stamp_ns)]
        j = min(cands, key=lambda j: abs(int(self.stamp_ns[j]) - int(stamp_ns)))
        return self.T_city_ego[j]


@dataclass
class Av2Tracks:
    """Annotated agents in odom, one row per (stamp, track)."""

    stamp_ns: np.ndarray
    track_id: np.ndarray
    class_id: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    yaw_rad: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    height_m: np.ndarray
    uuids: list[str]
    categories: np.ndarray

    def velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """(vx, vy) m/s in odom: central differences along each track (one-sided at its ends)."""
        vx = np.zeros_like(self.x_m)
        vy = np.zeros_like(self.y_m)
        for tid in np.unique(self.track_id):
            idx = np.flatnonzero(self.track_id == tid)
            idx = idx[np.argsort(self.stamp_ns[idx])]
            if idx.size < 2:
                continue
            t = self.stamp_ns[idx].astype(np.float64) / NS_PER_S
            vx[idx] = np.gradient(self.x_m[idx], t)
            vy[idx] = np.gradient(self.y_m[idx], t)
        return vx, vy


def load_tracks(annotations: str | Path, poses: Poses, origin_city_m: np.ndarray) -> Av2Tracks:
    """Cuboids (ego frame) -> odom (city - origin) with stable integer ids; scenery dropped."""
    d = read_feather(annotations)
    stamps = d["timestamp_ns"].astype(np.int64)
    cats = d["category"].astype(object)
    keep = np.array([class_of(str(c)) is not None for c in cats], bool)
    order = np.lexsort((np.arange(len(stamps)), stamps))
    order = order[keep[order]]
    uuid_col = d["track_uuid"].astype(object)
    ids: dict[str, int] = {}
    for u in uuid_col[order]:
        ids.setdefault(str(u), len(ids))
    n = order.size
    xyz = np.zeros((n, 3))
    yaw = np.zeros(n)
    R_obj = quat_to_R(d["qw"][order], d["qx"][order], d["qy"][order], d["qz"][order])
    p_ego = np.stack([d["tx_m"][order], d["ty_m"][order], d["tz_m"][order]], -1)
    for s in np.unique(stamps[order]):
        rows = np.flatnonzero(stamps[order] == s)
        T = poses.nearest(int(s))
        xyz[rows] = p_ego[rows] @ T[:3, :3].T + T[:3, 3] - origin_city_m
        yaw[rows] = yaw_of(T[:3, :3] @ R_obj[rows])
    return Av2Tracks(
        stamp_ns=stamps[order], track_id=np.array([ids[str(u)] for u in uuid_col[order]], np.int64),
        class_id=np.array([CLASS_ID[class_of(str(c))] for c in cats[order]], np.int64),
        x_m=xyz[:, 0], y_m=xyz[:, 1], z_m=xyz[:, 2], yaw_rad=yaw,
        length_m=d["length_m"][order].astype(np.float64), width_m=d["width_m"][order].astype(np.float64),
        height_m=d["height_m"][order].astype(np.float64), uuids=list(ids), categories=cats[order])


def load_sweep(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (P, 3) ego frame, intensity (P,), laser_number (P,))."""
    d = read_feather(path)
    pts = np.stack([d["x"], d["y"], d["z"]], -1).astype(np.float64)
    return pts, d["intensity"].astype(np.float32), d["laser_number"].astype(np.uint16)


# ------------------------------------------------------------------------------ map
def _polygon_mask(poly_xy: np.ndarray, x0: float, y0: float, res: float, shape: tuple[int, int]) -> np.ndarray:
    """Even-odd fill of one polygon (N, 2) into a (H, W) grid: row i = y0 + (i + 0.5) res, col j = x0 + (j + 0.5) res."""
    from matplotlib.path import Path as MplPath

    h, w = shape
    lo = np.floor((poly_xy.min(0) - [x0, y0]) / res).astype(int)
    hi = np.ceil((poly_xy.max(0) - [x0, y0]) / res).astype(int)
    c0, r0 = max(lo[0], 0), max(lo[1], 0)
    c1, r1 = min(hi[0], w), min(hi[1], h)
    out = np.zeros(shape, bool)
    if c1 <= c0 or r1 <= r0:
        return out
    cc, rr = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
    pts = np.stack([x0 + (cc.ravel() + 0.5) * res, y0 + (rr.ravel() + 0.5) * res], -1)
    inside = MplPath(poly_xy).contains_points(pts).reshape(rr.shape)
    out[r0:r1, c0:c1] = inside
    return out


def rasterize_map(map_json: str | Path, origin_city_m: np.ndarray, resolution_m: float = 0.5,
                  margin_m: float = 10.0) -> dict[str, np.ndarray]:
    """Vector map -> {"layers" (3, H, W) uint8, "x0_m", "y0_m", "resolution_m", "channels"} in odom."""
    data = json.loads(Path(map_json).read_text())
    o = np.asarray(origin_city_m[:2], np.float64)

    def xy(points):
        return np.array([[p["x"], p["y"]] for p in points], np.float64) - o

    polys: dict[str, list[np.ndarray]] = {c: [] for c in MAP_CHANNELS}
    for area in data.get("drivable_areas", {}).values():
        polys["drivable"].append(xy(area["area_boundary"]))
    for lane in data.get("lane_segments", {}).values():
        left, right = xy(lane["left_lane_boundary"]), xy(lane["right_lane_boundary"])
        polys["lane"].append(np.concatenate([left, right[::-1]]))
    for cw in data.get("pedestrian_crossings", {}).values():
        e1, e2 = xy(cw["edge1"]), xy(cw["edge2"])
        polys["crosswalk"].append(np.concatenate([e1, e2[::-1]]))
    allp = np.concatenate([p for ps in polys.values() for p in ps]) if any(polys.values()) else np.zeros((1, 2))
    x0, y0 = np.floor(allp.min(0) - margin_m)
    x1, y1 = np.ceil(allp.max(0) + margin_m)
    shape = (int(np.ceil((y1 - y0) / resolution_m)), int(np.ceil((x1 - x0) / resolution_m)))
    layers = np.zeros((len(MAP_CHANNELS),) + shape, np.uint8)
    for c, name in enumerate(MAP_CHANNELS):
        for p in polys[name]:
            if len(p) >= 3:
                layers[c] |= _polygon_mask(p, x0, y0, resolution_m, shape)
    return {"layers": layers, "x0_m": np.float64(x0), "y0_m": np.float64(y0),
            "resolution_m": np.float64(resolution_m), "channels": np.array(MAP_CHANNELS)}


#: Spacing (m) of a centre line's points in ``lane_graph.json`` (the simulator's too).
CENTRE_LINE_SPACING_M = 1.0


def centre_line(left_xy_m: np.ndarray, right_xy_m: np.ndarray, spacing_m: float = CENTRE_LINE_SPACING_M) -> np.ndarray:
    """(P, 2) centre line of a lane between its left and right boundary polylines (both along the
    direction of travel, as AV2 stores them): each boundary resampled at the same fractions of its
    length, every ``spacing_m`` or closer, and the two averaged."""
    n = max(2, int(np.ceil(max(_length_m(left_xy_m), _length_m(right_xy_m)) / spacing_m)) + 1)
    t = np.linspace(0.0, 1.0, n)
    return (_at_fractions(left_xy_m, t) + _at_fractions(right_xy_m, t)) / 2.0


def _length_m(xy: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def _at_fractions(xy: np.ndarray, t: np.ndarray) -> np.ndarray:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    s = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, len(xy))
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], axis=1)


def lane_graph_from_map(map_json: str | Path, origin_city_m: np.ndarray) -> dict:
    """The ``lane_graph.json`` content (``core.lane_graph``, version 1) of an AV2 vector map, in odom
    (city - origin): every lane segment (vehicle, bus and bike lanes) as its directed centre line
    with its successors that are in the map; every pedestrian crossing as two walk paths, one each
    way along the line between its edges' midpoints (AV2 maps have no walkways). No speed limits
    (AV2 maps carry none)."""
    data = json.loads(Path(map_json).read_text())
    o = np.asarray(origin_city_m[:2], np.float64)

    def xy(points):
        return np.array([[p["x"], p["y"]] for p in points], np.float64) - o

    def rounded(points):
        return [[round(float(x), 3), round(float(y), 3)] for x, y in points]

    segments = data.get("lane_segments", {})
    ids = {int(k) for k in segments}
    lanes = [{"id": int(seg["id"]), "points_m": rounded(centre_line(xy(seg["left_lane_boundary"]), xy(seg["right_lane_boundary"]))),
              "successors": [int(j) for j in seg.get("successors") or [] if int(j) in ids]}
             for seg in segments.values()]
    walk = []
    for cw in data.get("pedestrian_crossings", {}).values():
        e1, e2 = xy(cw["edge1"]), xy(cw["edge2"])
        line = np.stack([(e1[0] + e2[0]) / 2.0, (e1[-1] + e2[-1]) / 2.0])
        for d, pts in enumerate((line, line[::-1])):
            walk.append({"id": 2 * int(cw["id"]) + d, "kind": "crosswalk", "points_m": rounded(pts), "successors": []})
    return {"version": LANE_GRAPH_VERSION, "frame_id": "odom", "lanes": lanes, "walk_paths": walk}


def map_bev_crop(map_layers: dict, x_m: float, y_m: float, yaw_rad: float, size_px: int = 160,
                 resolution_m: float = 0.5) -> np.ndarray:
    """(C, size, size) float32 0/1 crop around an ego pose in odom, BevConfig orientation:
    row 0 = far front (x = +size/2·res), col 0 = far left (y = +size/2·res); nearest sampling."""
    half = size_px * resolution_m / 2.0
    rows = np.arange(size_px)
    x_e = half - (rows + 0.5) * resolution_m  # forward, per row
    y_e = half - (rows + 0.5) * resolution_m  # left, per column
    X, Y = np.meshgrid(x_e, y_e, indexing="ij")
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    xo = x_m + c * X - s * Y
    yo = y_m + s * X + c * Y
    res = float(map_layers["resolution_m"])
    col = np.floor((xo - float(map_layers["x0_m"])) / res).astype(int)
    row = np.floor((yo - float(map_layers["y0_m"])) / res).astype(int)
    L = map_layers["layers"]
    ok = (row >= 0) & (row < L.shape[1]) & (col >= 0) & (col < L.shape[2])
    out = np.zeros((L.shape[0], size_px, size_px), np.float32)
    out[:, ok] = L[:, row[ok], col[ok]]
    return out


# ------------------------------------------------------------------------------ import
def import_log(log_dir: str | Path, out_dir: str | Path, max_points: int = 30000, seed: int = 0,
               with_lidar: bool = True, with_map: bool = True, map_resolution_m: float = 0.5) -> dict:
    """Write ``OUT/bag`` + sidecars (see the module docstring). Returns the import summary."""
    import yaml

    from crossmodal_ros.data.sensor_rig import SensorRig

    log_dir, out_dir = Path(log_dir), Path(out_dir)
    ann, pose_file = log_dir / "annotations.feather", log_dir / "city_SE3_egovehicle.feather"
    if not ann.is_file() or not pose_file.is_file():
        raise FileNotFoundError(f"{log_dir}: need annotations.feather and city_SE3_egovehicle.feather")
    bag_path = out_dir / "bag"
    if bag_path.exists():
        raise FileExistsError(f"{bag_path} exists; choose an empty output directory")
    out_dir.mkdir(parents=True, exist_ok=True)
    poses = Poses.load(pose_file)
    stamps = np.unique(read_feather(ann)["timestamp_ns"].astype(np.int64))
    origin = np.round(poses.nearest(int(stamps[0]))[:3, 3])
    tracks = load_tracks(ann, poses, origin)
    rig = SensorRig()
    sweeps = load_sweeps(log_dir, poses, max_points, seed) if with_lidar else []
    ego = ego_motion(poses, stamps, origin)

    topics = write_bag(bag_path, ego, poses, tracks, sweeps, np.linalg.inv(rig.T_ego_from_lidar))
    np.savez_compressed(out_dir / "ground_truth.npz", **ground_truth_arrays(tracks, ego))
    (out_dir / "extrinsics.yaml").write_text(yaml.safe_dump(rig.to_dict(), sort_keys=False))
    map_file = None
    if with_map:
        maps = sorted((log_dir / "map").glob("log_map_archive_*.json"))
        if maps:
            map_file = maps[0]
            np.savez_compressed(out_dir / "map_layers.npz",
                                **rasterize_map(map_file, origin, map_resolution_m))
            (out_dir / "lane_graph.json").write_text(json.dumps(lane_graph_from_map(map_file, origin)))
    summary = {
        "source": str(log_dir), "log_id": log_dir.name, "frames": int(len(stamps)),
        "duration_s": float((stamps[-1] - stamps[0]) / NS_PER_S), "origin_city_m": origin.tolist(),
        "tracks": len(tracks.uuids), "track_rows": int(tracks.track_id.size), "tracks_per_class": tracks_per_class(tracks),
        "sweeps": [int(s.stamp_ns) for s in sweeps], "points_per_sweep": max_points if sweeps else 0,
        "map": str(map_file) if map_file else None, "topics": topics,
        "track_uuid_of_id": tracks.uuids,
    }
    (out_dir / "import.json").write_text(json.dumps(summary, indent=1))
    return summary


@dataclass(frozen=True)
class Sweep:
    """One LiDAR sweep (ego frame at ``stamp_ns``) and the ego pose it was taken at."""

    stamp_ns: int
    T_city_ego: np.ndarray  # (4, 4)
    points_m: np.ndarray  # (P, 3) ego frame
    intensity: np.ndarray  # (P,)
    ring: np.ndarray  # (P,)


def load_sweeps(log_dir: Path, poses: Poses, max_points: int, seed: int) -> list[Sweep]:
    """The log's sweeps in time order, each subsampled to ``max_points`` (0 = all) with ``seed``."""
    rng = np.random.default_rng(seed)
    sweeps = []
    for f in sorted((log_dir / "sensors" / "lidar").glob("*.feather")):
        pts, inten, ring = load_sweep(f)
        if max_points and pts.shape[0] > max_points:
            keep = np.sort(rng.choice(pts.shape[0], max_points, replace=False))
            pts, inten, ring = pts[keep], inten[keep], ring[keep]
        ts = int(f.stem)
        sweeps.append(Sweep(ts, poses.nearest(ts), pts, inten, ring))
    return sweeps


@dataclass(frozen=True)
class EgoMotion:
    """The ego at each annotation stamp: pose in odom and the odometry twist."""

    stamp_ns: np.ndarray  # (F,) int64
    x_m: np.ndarray  # (F,) odom
    y_m: np.ndarray
    yaw_rad: np.ndarray
    speed_mps: np.ndarray  # along the ego x axis, to the next frame
    yaw_rate_radps: np.ndarray


def ego_motion(poses: Poses, stamps: np.ndarray, origin_city_m: np.ndarray) -> EgoMotion:
    """Ego pose in odom (city - origin) at each stamp, with speed and yaw rate by forward
    differences to the next stamp (the last frame repeats the previous frame's twist; a single
    frame has none)."""
    rows, prev = [], None
    for k, st in enumerate(stamps):
        st = int(st)
        T = poses.nearest(st)
        yaw = float(yaw_of(T[:3, :3]))
        if k + 1 < len(stamps):
            Tn, dt = poses.nearest(int(stamps[k + 1])), (int(stamps[k + 1]) - st) / NS_PER_S
        else:
            Tn, dt = T, 1.0
        if k + 1 >= len(stamps) and prev is not None:
            speed, yaw_rate = prev
        else:
            d = Tn[:3, 3] - T[:3, 3]
            speed = float(np.dot(d[:2], T[:2, 0]) / dt)
            yaw_rate = float(wrap_angle(yaw_of(Tn[:3, :3]) - yaw)) / dt
        prev = (speed, yaw_rate)
        rows.append((T[0, 3] - origin_city_m[0], T[1, 3] - origin_city_m[1], yaw, speed, yaw_rate))
    a = np.array(rows, np.float64).reshape(-1, 5)
    return EgoMotion(np.asarray(stamps, np.int64), a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4])


def write_bag(bag_path: Path, ego: EgoMotion, poses: Poses, tracks: Av2Tracks, sweeps: list[Sweep],
              T_lidar_from_ego: np.ndarray) -> dict[str, str]:
    """Write the MCAP bag: odometry, the nearest sweep moved into the current lidar frame, and
    the tracks, at every annotation stamp. Returns topic -> message type."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    from crossmodal_ros.data import bag_messages as msgs
    from crossmodal_ros.data.sensor_rig import BASE_FRAME, LIDAR_FRAME, ODOM_FRAME

    ts_store = msgs.TYPESTORE
    topics = {TOPIC_TRACKS: MESSAGE_TYPE[TRACKS], TOPIC_ODOM: MESSAGE_TYPE[ODOMETRY]}
    if sweeps:
        topics[TOPIC_LIDAR] = MESSAGE_TYPE[LIDAR]
    with Writer(bag_path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {t: writer.add_connection(t, typ, typestore=ts_store) for t, typ in topics.items()}

        def write(topic, stamp, msg):
            writer.write(conns[topic], stamp, bytes(ts_store.serialize_cdr(msg, topics[topic])))

        for k, st in enumerate(ego.stamp_ns):
            st = int(st)
            write(TOPIC_ODOM, st, msgs.odometry(st, ego.x_m[k], ego.y_m[k], ego.yaw_rad[k], ego.speed_mps[k],
                                                ego.yaw_rate_radps[k], ODOM_FRAME, BASE_FRAME))
            if sweeps:
                sw = min(sweeps, key=lambda s: abs(s.stamp_ns - st))
                T_now_from_sweep = T_lidar_from_ego @ np.linalg.inv(poses.nearest(st)) @ sw.T_city_ego
                p = sw.points_m @ T_now_from_sweep[:3, :3].T + T_now_from_sweep[:3, 3]
                write(TOPIC_LIDAR, st, msgs.pointcloud2(st, LIDAR_FRAME, p.astype(np.float32), sw.intensity, sw.ring))
            rows = np.flatnonzero(tracks.stamp_ns == st)
            tr = SimpleNamespace(track_id=tracks.track_id[rows], class_id=tracks.class_id[rows],
                                 extent_m=np.stack([tracks.length_m[rows], tracks.width_m[rows],
                                                    tracks.height_m[rows]], -1),
                                 x_m=tracks.x_m[rows], y_m=tracks.y_m[rows], yaw_rad=tracks.yaw_rad[rows])
            write(TOPIC_TRACKS, st, msgs.tracked_objects(st, ODOM_FRAME, tr))
    return topics


def ground_truth_arrays(tracks: Av2Tracks, ego: EgoMotion) -> dict[str, np.ndarray]:
    """The ``ground_truth.npz`` arrays: the annotations in odom, the identity track association
    (the tracks are the annotations) and the ego poses."""
    vx, vy = tracks.velocities()
    return {"stamp_ns": tracks.stamp_ns, "agent_id": tracks.track_id, "class_id": tracks.class_id,
            "x_m": tracks.x_m, "y_m": tracks.y_m, "yaw_rad": tracks.yaw_rad, "vx_mps": vx, "vy_mps": vy,
            "length_m": tracks.length_m, "width_m": tracks.width_m, "height_m": tracks.height_m,
            "assoc_stamp_ns": tracks.stamp_ns, "assoc_track_id": tracks.track_id, "assoc_agent_id": tracks.track_id,
            "ego_stamp_ns": ego.stamp_ns, "ego_x_m": ego.x_m, "ego_y_m": ego.y_m, "ego_yaw_rad": ego.yaw_rad}


def tracks_per_class(tracks: Av2Tracks) -> dict[str, int]:
    """Class name -> number of distinct tracks."""
    return {AGENT_CLASSES[int(c)]: int(len(np.unique(tracks.track_id[tracks.class_id == c])))
            for c in np.unique(tracks.class_id)}
