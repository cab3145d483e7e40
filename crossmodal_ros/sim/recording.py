"""Runs one scenario and writes the recording: a rosbag2 plus ground-truth sidecars.

Output directory layout (``generate_recording(out_dir, ...)``)::

    out_dir/bag/               rosbag2 (metadata.yaml + bag.mcap, or bag.db3 with --storage sqlite3)
    out_dir/ground_truth.npz   exact agent states, tracker association, ego poses (see below)
    out_dir/extrinsics.yaml    sensor rig (SensorRig.to_dict())
    out_dir/scenario.json      seed, layout, duration, agent counts, sim version, epoch

Topics (10 Hz, header stamp = bag time = ``EPOCH_NS + k * 100 ms``):
``/sensing/lidar/points`` (PointCloud2, ``lidar``), ``/sensing/camera/front/image_raw`` (rgb8),
``/sensing/camera/front/semantic`` (mono8 Cityscapes train ids), ``/sensing/camera/front/camera_info``
(all ``camera_front_optical``), ``/perception/tracked_objects`` (MarkerArray in ``odom``),
``/localization/odometry`` (Odometry ``odom`` -> ``base_link``, twist in ``base_link``).

``ground_truth.npz``: ``stamp_ns, agent_id, class_id, x_m, y_m, yaw_rad, vx_mps, vy_mps, length_m,
width_m, height_m`` (one row per agent and stamp, odom, box centre on the ground; ego excluded),
``assoc_stamp_ns, assoc_track_id, assoc_agent_id`` (which agent each published track is), and
``ego_stamp_ns, ego_x_m, ego_y_m, ego_yaw_rad`` (base_link in odom).

A MarkerArray has no header: a frame without tracks is an empty array whose bag time is the
stamp. Randomness: one ``SeedSequence(seed)`` spawns independent generators for the world,
traffic, LiDAR, camera, tracker and scenario choices, so e.g. ``camera=False`` leaves the traffic
and LiDAR of a seed unchanged. PointCloud2 ``point_step`` is 20 (2 pad bytes after ``ring``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer

from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.data import bag_messages as msgs
from crossmodal_ros.sim.agents import Traffic
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.camera_render import CameraRenderer
from crossmodal_ros.sim.lidar import Lidar
from crossmodal_ros.data.sensor_rig import BASE_FRAME, CAMERA_FRAME, LIDAR_FRAME, ODOM_FRAME, SensorRig
from crossmodal_ros.sim.tracker import Tracker
from crossmodal_ros.sim.world import LAYOUTS, build_world

LOG = logging.getLogger(__name__)

SIM_VERSION = "1.0"
EPOCH_NS = 1_700_000_000 * 1_000_000_000
FRAME_DT_S = 0.1
FRAME_DT_NS = 100_000_000

TOPIC_LIDAR = "/sensing/lidar/points"
TOPIC_IMAGE = "/sensing/camera/front/image_raw"
TOPIC_SEMANTIC = "/sensing/camera/front/semantic"
TOPIC_CAMERA_INFO = "/sensing/camera/front/camera_info"
TOPIC_TRACKS = "/perception/tracked_objects"
TOPIC_ODOM = "/localization/odometry"
TOPIC_TYPES = {
    TOPIC_LIDAR: "sensor_msgs/msg/PointCloud2",
    TOPIC_IMAGE: "sensor_msgs/msg/Image",
    TOPIC_SEMANTIC: "sensor_msgs/msg/Image",
    TOPIC_CAMERA_INFO: "sensor_msgs/msg/CameraInfo",
    TOPIC_TRACKS: "visualization_msgs/msg/MarkerArray",
    TOPIC_ODOM: "nav_msgs/msg/Odometry",
}


@dataclass(frozen=True)
class RecordingPaths:
    """Where one recording's files are."""

    out_dir: Path
    bag_path: Path
    ground_truth_path: Path
    extrinsics_path: Path
    scenario_path: Path


def agent_counts(total: int, rng: np.random.Generator) -> dict[str, int]:
    """Split ``total`` agents into classes (about 40 % pedestrians, 7 % cyclists, 10 % trucks/buses)."""
    peds = int(round(total * rng.uniform(0.3, 0.45)))
    cyc = int(round(total * rng.uniform(0.04, 0.1)))
    heavy = int(round(total * rng.uniform(0.05, 0.12)))
    bus = int(rng.integers(0, heavy + 1)) if heavy else 0
    cars = max(total - peds - cyc - heavy, 0)
    return {"car": cars, "truck": heavy - bus, "bus": bus, "cyclist": cyc, "pedestrian": peds}


class Scenario:
    """World + traffic + sensors of one seed, stepped frame by frame (10 Hz)."""

    def __init__(self, seed: int, layout: str | None = None, num_agents: int | None = None, beams: int = 32,
                 camera: bool = True, rig: SensorRig | None = None):
        ss = np.random.SeedSequence(int(seed))
        g_world, g_traffic, g_lidar, g_cam, g_track, g_misc = (np.random.default_rng(s) for s in ss.spawn(6))
        self.seed = int(seed)
        self.layout = layout if layout is not None else str(LAYOUTS[int(g_misc.integers(len(LAYOUTS)))])
        total = int(num_agents) if num_agents is not None else int(g_misc.integers(24, 41))
        self.counts = agent_counts(total, g_misc)
        self.rig = (rig or SensorRig()).with_beams(beams)
        self.world = build_world(self.layout, g_world)
        self.traffic = Traffic(self.world, g_traffic, self.counts)
        self.lidar = Lidar(self.rig)
        self.camera = CameraRenderer(self.rig.camera()) if camera else None
        self.tracker = Tracker(g_track)
        self.rng_lidar, self.rng_cam, self.rng_misc = g_lidar, g_cam, g_misc
        self.brightness = float(g_misc.uniform(0.85, 1.15))
        self.frame = 0
        self._prev_yaw: float | None = None

    @property
    def stamp_ns(self) -> int:
        return EPOCH_NS + self.frame * FRAME_DT_NS

    def T_odom_from_base(self) -> np.ndarray:
        x, y, yaw, _ = self.traffic.ego_base_link()
        return se3_from_xyz_rpy((x, y, 0.0), (0.0, 0.0, yaw))

    def sense(self) -> dict:
        """Everything observed at the current frame (before stepping)."""
        tr = self.traffic
        x, y, yaw, speed = tr.ego_base_link()
        yaw_rate = 0.0 if self._prev_yaw is None else float(np.angle(np.exp(1j * (yaw - self._prev_yaw)))) / FRAME_DT_S
        self._prev_yaw = yaw
        states = tr.agent_states()
        boxes = BoxSet.concat([self.world.static_boxes, tr.boxes()])
        T_ob = self.T_odom_from_base()
        out = {"stamp_ns": self.stamp_ns, "states": states, "ego": (x, y, yaw, speed, yaw_rate), "boxes": boxes}
        out["lidar"] = self.lidar.scan(T_ob @ self.rig.T_ego_from_lidar, boxes, self.world.raster, self.rng_lidar)
        if self.camera is not None:
            self.brightness = float(np.clip(self.brightness + self.rng_cam.normal(0.0, 0.01), 0.8, 1.2))
            out["camera"] = self.camera.render(T_ob @ self.rig.T_ego_from_camera, boxes, self.world.raster, self.rng_cam,
                                               self.brightness)
        out["tracks"] = self.tracker.update(states, np.array([x, y]))
        return out

    def advance(self) -> None:
        self.traffic.step(FRAME_DT_S)
        self.frame += 1


def generate_recording(out_dir: Path, seed: int, duration_s: float, storage: str = "mcap", layout: str | None = None,
                       num_agents: int | None = None, beams: int = 32, camera: bool = True) -> RecordingPaths:
    """Simulate ``duration_s`` seconds of scenario ``seed`` and write it under ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bag_path = out_dir / "bag"
    if bag_path.exists():
        raise FileExistsError(f"{bag_path} exists; choose an empty output directory")
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    sc = Scenario(seed, layout=layout, num_agents=num_agents, beams=beams, camera=camera)
    n_frames = max(1, int(round(duration_s / FRAME_DT_S)))
    LOG.info("scenario seed=%d layout=%s counts=%s frames=%d", seed, sc.layout, sc.counts, n_frames)
    ts = msgs.TYPESTORE
    gt_rows: list[dict] = []
    gt_stamps: list[np.ndarray] = []
    assoc = ([], [], [])
    ego_rows = []
    K = sc.rig.K
    W, H = sc.rig.image_width_px, sc.rig.image_height_px
    with Writer(bag_path, version=9, storage_plugin=plugin) as writer:
        topics = [TOPIC_LIDAR, TOPIC_TRACKS, TOPIC_ODOM] + ([TOPIC_IMAGE, TOPIC_SEMANTIC, TOPIC_CAMERA_INFO] if camera else [])
        conns = {t: writer.add_connection(t, TOPIC_TYPES[t], typestore=ts) for t in topics}

        def write(topic, stamp, msg):
            writer.write(conns[topic], stamp, bytes(ts.serialize_cdr(msg, TOPIC_TYPES[topic])))

        for _ in range(n_frames):
            obs = sc.sense()
            st = obs["stamp_ns"]
            x, y, yaw, speed, yaw_rate = obs["ego"]
            write(TOPIC_ODOM, st, msgs.odometry(st, x, y, yaw, speed, yaw_rate, ODOM_FRAME, BASE_FRAME))
            pts, inten, ring = obs["lidar"]
            write(TOPIC_LIDAR, st, msgs.pointcloud2(st, LIDAR_FRAME, pts, inten, ring))
            if camera:
                rgb, label, _ = obs["camera"]
                write(TOPIC_CAMERA_INFO, st, msgs.camera_info(st, CAMERA_FRAME, K, W, H))
                write(TOPIC_IMAGE, st, msgs.image(st, CAMERA_FRAME, rgb, "rgb8"))
                write(TOPIC_SEMANTIC, st, msgs.image(st, CAMERA_FRAME, label, "mono8"))
            tracks = obs["tracks"]
            write(TOPIC_TRACKS, st, msgs.tracked_objects(st, ODOM_FRAME, tracks))
            gt_rows.append(obs["states"])
            gt_stamps.append(np.full(len(obs["states"]["agent_id"]), st, np.int64))
            assoc[0].append(np.full(len(tracks.track_id), st, np.int64))
            assoc[1].append(tracks.track_id)
            assoc[2].append(tracks.agent_id)
            ego_rows.append((st, x, y, yaw))
            sc.advance()
    gt = {"stamp_ns": np.concatenate(gt_stamps)}
    for k in gt_rows[0]:
        gt[k] = np.concatenate([r[k] for r in gt_rows])
    gt["assoc_stamp_ns"] = np.concatenate(assoc[0])
    gt["assoc_track_id"] = np.concatenate(assoc[1]).astype(np.int64)
    gt["assoc_agent_id"] = np.concatenate(assoc[2]).astype(np.int64)
    ego = np.array(ego_rows, dtype=np.float64)
    gt["ego_stamp_ns"] = np.array([r[0] for r in ego_rows], np.int64)
    gt["ego_x_m"], gt["ego_y_m"], gt["ego_yaw_rad"] = ego[:, 1], ego[:, 2], ego[:, 3]
    gt_path = out_dir / "ground_truth.npz"
    np.savez_compressed(gt_path, **gt)
    ext_path = out_dir / "extrinsics.yaml"
    ext_path.write_text(yaml.safe_dump(sc.rig.to_dict(), sort_keys=False))
    scen_path = out_dir / "scenario.json"
    scen_path.write_text(json.dumps({
        "version": SIM_VERSION, "seed": int(seed), "layout": sc.layout, "duration_s": float(duration_s),
        "frames": n_frames, "frame_dt_s": FRAME_DT_S, "epoch_ns": EPOCH_NS, "agent_counts": sc.counts,
        "lanes_per_direction": sc.world.lanes_per_direction, "storage": storage, "beams": int(beams),
        "camera": bool(camera), "topics": {t: TOPIC_TYPES[t] for t in topics},
    }, indent=2))
    return RecordingPaths(out_dir=out_dir, bag_path=bag_path, ground_truth_path=gt_path, extrinsics_path=ext_path,
                          scenario_path=scen_path)
