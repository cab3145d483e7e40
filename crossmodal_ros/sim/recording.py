"""Runs one scenario and writes the recording: a rosbag2 plus ground-truth sidecars.

Output directory layout (``generate_recording(out_dir, ...)``)::

    out_dir/bag/               rosbag2 (metadata.yaml + bag.mcap, or bag.db3 with --storage sqlite3)
    out_dir/ground_truth.npz   exact agent states, tracker association, ego poses (see below)
    out_dir/extrinsics.yaml    sensor rig (SensorRig.to_dict())
    out_dir/scenario.json      seed, layout, duration, agent counts, sim version, epoch
    out_dir/lane_graph.json    the lanes and walk paths the simulator drove with (``sim.lane_graph``)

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
and LiDAR of a seed unchanged. The sensor noise of frame ``f`` comes from its own generator
(``SeedSequence(seed, spawn_key=(stream, f))``), so a frame renders the same whether or not the
frames before it were rendered (``sim.generation`` renders only the frames a dataset uses). PointCloud2 ``point_step`` is 20 (2 pad bytes after ``ring``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer

from crossmodal_ros.core.geometry import se3_from_xyz_rpy, wrap_angle
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, DEFAULT_TOPICS, LIDAR, MESSAGE_TYPE, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.data import bag_messages as msgs
from crossmodal_ros.sim.agents import Traffic
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.camera_render import CameraRenderer
from crossmodal_ros.sim.lane_graph import write_lane_graph
from crossmodal_ros.sim.lidar import Lidar
from crossmodal_ros.data.sensor_rig import BASE_FRAME, CAMERA_FRAME, LIDAR_FRAME, ODOM_FRAME, SensorRig
from crossmodal_ros.sim.tracker import Tracker, TrackerConfig, TrackerOutput
from crossmodal_ros.sim.world import (CAR, LAYOUTS, PARKED_SHARE, PARKED_SHARE_TRACKED, PARKING_LANE_WIDTH_M,
                                      build_world)

LOG = logging.getLogger(__name__)

#: 2.0: lane changes, occlusion in the tracker, turn indicators and brake lights (RGB only),
#: per-frame sensor noise generators, lane_graph.json; the no-op random draw at spawn removed.
SIM_VERSION = "2.1"  # 2.1: core.geometry.wrap_angle for every angle wrap (differences ~1e-16 from 2.0)
#: Agent ids of the parked cars when they are tracked (``Scenario(parked_agents=True)``); the
#: traffic's ids count up from 0 and stay far below.
PARKED_AGENT_ID_BASE = 1_000_000
EPOCH_NS = 1_700_000_000 * NS_PER_S
FRAME_DT_S = 0.1
FRAME_DT_NS = 100_000_000

#: The node's default topics (core.input_kinds), so a recording plays into a default node.
TOPIC_LIDAR, TOPIC_IMAGE, TOPIC_SEMANTIC = DEFAULT_TOPICS[LIDAR], DEFAULT_TOPICS[CAMERA], DEFAULT_TOPICS[SEMANTIC]
TOPIC_CAMERA_INFO, TOPIC_TRACKS, TOPIC_ODOM = DEFAULT_TOPICS[CAMERA_INFO], DEFAULT_TOPICS[TRACKS], DEFAULT_TOPICS[ODOMETRY]
TOPIC_TYPES = {DEFAULT_TOPICS[kind]: MESSAGE_TYPE[kind] for kind in (LIDAR, CAMERA, SEMANTIC, CAMERA_INFO, TRACKS, ODOMETRY)}


@dataclass(frozen=True)
class RecordingPaths:
    """Where one recording's files are."""

    out_dir: Path
    bag_path: Path
    ground_truth_path: Path
    extrinsics_path: Path
    scenario_path: Path
    lane_graph_path: Path


def agent_counts(total: int, rng: np.random.Generator) -> dict[str, int]:
    """Split ``total`` agents into classes (about 40 % pedestrians, 7 % cyclists, 10 % trucks/buses)."""
    peds = int(round(total * rng.uniform(0.3, 0.45)))
    cyc = int(round(total * rng.uniform(0.04, 0.1)))
    heavy = int(round(total * rng.uniform(0.05, 0.12)))
    bus = int(rng.integers(0, heavy + 1)) if heavy else 0
    cars = max(total - peds - cyc - heavy, 0)
    return {"car": cars, "truck": heavy - bus, "bus": bus, "cyclist": cyc, "pedestrian": peds}


#: ``SeedSequence(seed).spawn`` order of the scenario's random streams.
STREAMS = ("world", "traffic", "lidar", "camera", "tracker", "misc", "brightness")


@dataclass
class FrameState:
    """What traffic and tracker give at one frame (everything but the sensor images/clouds):
    ``ego`` = (x, y, yaw, speed, yaw_rate) of base_link in odom, ``boxes`` static + agents."""

    frame: int
    stamp_ns: int
    states: dict
    ego: tuple
    boxes: BoxSet
    T_odom_from_base: np.ndarray
    tracks: TrackerOutput
    brightness: float
    sensors: dict = field(default_factory=dict)  # "lidar": (pts, inten, ring), "camera": (rgb, label, depth)


def parked_car_states(world) -> dict[str, np.ndarray]:
    """The parked cars on the verges as agents that never move, in ``Traffic.agent_states``' layout
    (odom, box centre on the ground), with ids from ``PARKED_AGENT_ID_BASE``. Their static boxes in
    ``world.static_boxes`` take the same ids as ``source_id``, so the tracker's occlusion test does
    not let a parked car hide itself. Real trackers report parked cars (in the two Argoverse 2 logs
    about half the vehicles never move); without them every tracked vehicle in the simulator
    moves, and a stationary neighbour means a queue at a junction."""
    boxes = world.static_boxes
    rows = np.nonzero(boxes.label == CAR)[0]
    ids = PARKED_AGENT_ID_BASE + np.arange(len(rows), dtype=np.int64)
    source = boxes.source_id.copy()
    source[rows] = ids
    world.static_boxes = dataclasses.replace(boxes, source_id=source)
    half = boxes.half_extent_m[rows]
    zero = np.zeros(len(rows))
    return {"agent_id": ids, "class_id": np.full(len(rows), CLASS_ID["car"], np.int64),
            "x_m": boxes.centre_m[rows, 0].copy(), "y_m": boxes.centre_m[rows, 1].copy(),
            "yaw_rad": wrap_angle(boxes.yaw_rad[rows]), "vx_mps": zero, "vy_mps": zero.copy(),
            "length_m": 2.0 * half[:, 0], "width_m": 2.0 * half[:, 1], "height_m": 2.0 * half[:, 2]}


class Scenario:
    """World + traffic + sensors of one seed, stepped frame by frame (10 Hz)."""

    def __init__(self, seed: int, layout: str | None = None, num_agents: int | None = None, beams: int = 32,
                 camera: bool = True, rig: SensorRig | None = None, tracker: TrackerConfig | None = None,
                 parked_agents: bool = False, kerb_parking: bool = False):
        ss = np.random.SeedSequence(int(seed))
        g_world, g_traffic, _, _, g_track, g_misc, g_bright = (np.random.default_rng(s) for s in ss.spawn(len(STREAMS)))
        self.seed = int(seed)
        self.layout = layout if layout is not None else str(LAYOUTS[int(g_misc.integers(len(LAYOUTS)))])
        total = int(num_agents) if num_agents is not None else int(g_misc.integers(24, 41))
        self.counts = agent_counts(total, g_misc)
        self.rig = (rig or SensorRig()).with_beams(beams)
        self.kerb_parking = bool(kerb_parking)
        self.world = build_world(self.layout, g_world, PARKED_SHARE_TRACKED if parked_agents else PARKED_SHARE,
                                 PARKING_LANE_WIDTH_M if kerb_parking else 0.0)
        self.parked = parked_car_states(self.world) if parked_agents else None
        self.traffic = Traffic(self.world, g_traffic, self.counts)
        self.lidar = Lidar(self.rig)
        self.camera = CameraRenderer(self.rig.camera()) if camera else None
        self.tracker = Tracker(g_track, tracker or TrackerConfig(), scale_seed=self.seed)
        self.rng_brightness = g_bright
        self.brightness = float(g_misc.uniform(0.85, 1.15))
        self.frame = 0
        self._prev_yaw: float | None = None

    @property
    def stamp_ns(self) -> int:
        return EPOCH_NS + self.frame * FRAME_DT_NS

    def T_odom_from_base(self) -> np.ndarray:
        x, y, yaw, _ = self.traffic.ego_base_link()
        return se3_from_xyz_rpy((x, y, 0.0), (0.0, 0.0, yaw))

    def frame_rng(self, stream: str, frame: int) -> np.random.Generator:
        """The generator of ``stream`` (``"lidar"``, ``"camera"``) for frame ``frame`` alone."""
        key = STREAMS.index(stream)
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(key, int(frame))))

    def observe(self) -> FrameState:
        """Traffic state, ego and tracks at the current frame (before stepping); no sensors."""
        tr = self.traffic
        x, y, yaw, speed = tr.ego_base_link()
        yaw_rate = 0.0 if self._prev_yaw is None else float(wrap_angle(yaw - self._prev_yaw)) / FRAME_DT_S
        self._prev_yaw = yaw
        states = tr.agent_states()
        if self.parked is not None:
            states = {k: np.concatenate([v, self.parked[k]]) for k, v in states.items()}
        boxes = BoxSet.concat([self.world.static_boxes, tr.boxes()])
        if self.camera is not None:
            self.brightness = float(np.clip(self.brightness + self.rng_brightness.normal(0.0, 0.01), 0.8, 1.2))
        tracks = self.tracker.update(states, np.array([x, y]), boxes)
        return FrameState(frame=self.frame, stamp_ns=self.stamp_ns, states=states, ego=(x, y, yaw, speed, yaw_rate),
                          boxes=boxes, T_odom_from_base=self.T_odom_from_base(), tracks=tracks,
                          brightness=self.brightness)

    def render(self, fs: FrameState) -> FrameState:
        """Fill ``fs.sensors`` with the LiDAR sweep and (with a camera) the images of its frame."""
        T_ob = fs.T_odom_from_base
        fs.sensors["lidar"] = self.lidar.scan(T_ob @ self.rig.T_ego_from_lidar, fs.boxes, self.world.raster,
                                              self.frame_rng("lidar", fs.frame))
        if self.camera is not None:
            fs.sensors["camera"] = self.camera.render(T_ob @ self.rig.T_ego_from_camera, fs.boxes, self.world.raster,
                                                      self.frame_rng("camera", fs.frame), fs.brightness)
        return fs

    def sense(self) -> dict:
        """Everything observed at the current frame (before stepping)."""
        fs = self.render(self.observe())
        out = {"stamp_ns": fs.stamp_ns, "states": fs.states, "ego": fs.ego, "boxes": fs.boxes,
               "tracks": fs.tracks, "lidar": fs.sensors["lidar"]}
        if "camera" in fs.sensors:
            out["camera"] = fs.sensors["camera"]
        return out

    def advance(self) -> None:
        self.traffic.step(FRAME_DT_S)
        self.frame += 1


def recording_topics(camera: bool) -> list[str]:
    """Topics of a recording, in the order each frame's messages are written."""
    return [TOPIC_ODOM, TOPIC_LIDAR] + ([TOPIC_CAMERA_INFO, TOPIC_IMAGE, TOPIC_SEMANTIC] if camera else []) + [TOPIC_TRACKS]


def frame_messages(sc: Scenario, fs: FrameState) -> list[tuple[str, object]]:
    """(topic, rosbags message) of one frame in write order; sensor topics only where ``fs``
    was rendered (``Scenario.render``)."""
    st = fs.stamp_ns
    x, y, yaw, speed, yaw_rate = fs.ego
    out = [(TOPIC_ODOM, msgs.odometry(st, x, y, yaw, speed, yaw_rate, ODOM_FRAME, BASE_FRAME))]
    if "lidar" in fs.sensors:
        pts, inten, ring = fs.sensors["lidar"]
        out.append((TOPIC_LIDAR, msgs.pointcloud2(st, LIDAR_FRAME, pts, inten, ring)))
    if sc.camera is not None:
        out.append((TOPIC_CAMERA_INFO, msgs.camera_info(st, CAMERA_FRAME, sc.rig.K, sc.rig.image_width_px,
                                                        sc.rig.image_height_px)))
        if "camera" in fs.sensors:
            rgb, label, _ = fs.sensors["camera"]
            out.append((TOPIC_IMAGE, msgs.image(st, CAMERA_FRAME, rgb, "rgb8")))
            out.append((TOPIC_SEMANTIC, msgs.image(st, CAMERA_FRAME, label, "mono8")))
    out.append((TOPIC_TRACKS, tracks_message(fs)))
    return out


def tracks_message(fs: FrameState):
    """The tracks message of one frame (MarkerArray in odom)."""
    return msgs.tracked_objects(fs.stamp_ns, ODOM_FRAME, fs.tracks)


class GroundTruthLog:
    """Collects the ``ground_truth.npz`` arrays frame by frame (see the module docstring)."""

    def __init__(self):
        self._rows: list[dict] = []
        self._stamps: list[np.ndarray] = []
        self._assoc: tuple[list, list, list] = ([], [], [])
        self._ego: list[tuple] = []

    def add(self, fs: FrameState) -> None:
        st = fs.stamp_ns
        self._rows.append(fs.states)
        self._stamps.append(np.full(len(fs.states["agent_id"]), st, np.int64))
        self._assoc[0].append(np.full(len(fs.tracks.track_id), st, np.int64))
        self._assoc[1].append(fs.tracks.track_id)
        self._assoc[2].append(fs.tracks.agent_id)
        self._ego.append((st, fs.ego[0], fs.ego[1], fs.ego[2]))

    def arrays(self) -> dict[str, np.ndarray]:
        gt = {"stamp_ns": np.concatenate(self._stamps)}
        for k in self._rows[0]:
            gt[k] = np.concatenate([r[k] for r in self._rows])
        gt["assoc_stamp_ns"] = np.concatenate(self._assoc[0])
        gt["assoc_track_id"] = np.concatenate(self._assoc[1]).astype(np.int64)
        gt["assoc_agent_id"] = np.concatenate(self._assoc[2]).astype(np.int64)
        ego = np.array(self._ego, dtype=np.float64)
        gt["ego_stamp_ns"] = np.array([r[0] for r in self._ego], np.int64)
        gt["ego_x_m"], gt["ego_y_m"], gt["ego_yaw_rad"] = ego[:, 1], ego[:, 2], ego[:, 3]
        return gt


def write_sidecars(out_dir: Path, sc: Scenario, gt: dict[str, np.ndarray], duration_s: float, n_frames: int,
                   extra: dict | None = None) -> RecordingPaths:
    """Write ``ground_truth.npz``, ``extrinsics.yaml``, ``scenario.json`` and ``lane_graph.json``
    of a recording into ``out_dir``; ``extra`` adds keys to ``scenario.json``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    gt_path = out_dir / "ground_truth.npz"
    np.savez_compressed(gt_path, **gt)
    ext_path = out_dir / "extrinsics.yaml"
    ext_path.write_text(yaml.safe_dump(sc.rig.to_dict(), sort_keys=False))
    topics = recording_topics(sc.camera is not None)
    scen_path = out_dir / "scenario.json"
    scen_path.write_text(json.dumps({
        "version": SIM_VERSION, "seed": int(sc.seed), "layout": sc.layout, "duration_s": float(duration_s),
        "frames": n_frames, "frame_dt_s": FRAME_DT_S, "epoch_ns": EPOCH_NS, "agent_counts": sc.counts,
        "lanes_per_direction": sc.world.lanes_per_direction, "beams": int(sc.rig.lidar_beams),
        "camera": sc.camera is not None, "parked_agents": len(sc.parked["agent_id"]) if sc.parked is not None else 0,
        **({"parking_lane_m": PARKING_LANE_WIDTH_M} if sc.kerb_parking else {}),
        "topics": {t: TOPIC_TYPES[t] for t in topics}, **(extra or {}),
    }, indent=2))
    lg_path = write_lane_graph(sc.world, out_dir / "lane_graph.json")
    return RecordingPaths(out_dir=out_dir, bag_path=out_dir / "bag", ground_truth_path=gt_path,
                          extrinsics_path=ext_path, scenario_path=scen_path, lane_graph_path=lg_path)


class BagSink:
    """Writes frame messages into a rosbag2 (CDR, Jazzy typestore)."""

    def __init__(self, bag_path: Path, storage: str, camera: bool):
        plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
        self._writer = Writer(bag_path, version=9, storage_plugin=plugin)
        self._writer.open()
        ts = msgs.TYPESTORE
        self._conns = {t: self._writer.add_connection(t, TOPIC_TYPES[t], typestore=ts) for t in recording_topics(camera)}

    def write(self, stamp_ns: int, messages: list[tuple[str, object]]) -> None:
        for topic, msg in messages:
            self._writer.write(self._conns[topic], stamp_ns,
                               bytes(msgs.TYPESTORE.serialize_cdr(msg, TOPIC_TYPES[topic])))

    def close(self) -> None:
        self._writer.close()


def generate_recording(out_dir: Path, seed: int, duration_s: float, storage: str = "mcap", layout: str | None = None,
                       num_agents: int | None = None, beams: int = 32, camera: bool = True,
                       parked_agents: bool = False, kerb_parking: bool = False) -> RecordingPaths:
    """Simulate ``duration_s`` seconds of scenario ``seed`` and write it under ``out_dir``
    (``parked_agents``: the parked cars are tracked agents too; ``kerb_parking``: they stand in a
    parking lane at the kerb)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bag_path = out_dir / "bag"
    if bag_path.exists():
        raise FileExistsError(f"{bag_path} exists; choose an empty output directory")
    sc = Scenario(seed, layout=layout, num_agents=num_agents, beams=beams, camera=camera, parked_agents=parked_agents,
                  kerb_parking=kerb_parking)
    n_frames = max(1, int(round(duration_s / FRAME_DT_S)))
    LOG.info("scenario seed=%d layout=%s counts=%s frames=%d", seed, sc.layout, sc.counts, n_frames)
    log = GroundTruthLog()
    sink = BagSink(bag_path, storage, camera)
    try:
        for _ in range(n_frames):
            fs = sc.render(sc.observe())
            sink.write(fs.stamp_ns, frame_messages(sc, fs))
            log.add(fs)
            sc.advance()
    finally:
        sink.close()
    return write_sidecars(out_dir, sc, log.arrays(), duration_s, n_frames, {"storage": storage})
