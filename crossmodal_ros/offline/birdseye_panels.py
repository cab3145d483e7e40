"""Bird's-eye panels of recorded cycles (``viz.birdseye.plot_birdseye`` draws them): the inputs a
recording delivered, the LiDAR sweep of a cycle in the odometry frame, and one cycle's past tracks,
published modes and true futures. Used by the demo and by ``crossmodal_ros.tools.birdseye``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from crossmodal_ros.core.geometry import se2_matrix, transform_points, transform_points_2d
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS, LIDAR, ODOMETRY, TRACKS
from crossmodal_ros.core.muting import MuteWindow
from crossmodal_ros.core.readers import read_odometry, read_pointcloud2, read_tracks_marker_array
from crossmodal_ros.core.stamps import NS_PER_S

LIDAR_TOPIC, TRACKS_TOPIC, ODOM_TOPIC = DEFAULT_TOPICS[LIDAR], DEFAULT_TOPICS[TRACKS], DEFAULT_TOPICS[ODOMETRY]


def read_inputs(bag: Path, mute: MuteWindow | None = None):
    """``(start_ns, tracks stamps, delivered LiDAR stamps, {stamp: tracks}, {stamp: ego pose})`` of a
    recording on the node's default topics (LiDAR stamps inside ``mute`` left out)."""
    tracks_stamps, lidar_stamps, tracks, ego = [], [], {}, {}
    with AnyReader([bag]) as reader:
        start = reader.start_time
        conns = [c for c in reader.connections if c.topic in (LIDAR_TOPIC, TRACKS_TOPIC, ODOM_TOPIC)]
        for conn, t_ns, raw in reader.messages(connections=conns):
            if conn.topic == LIDAR_TOPIC:
                if mute is None or not mute.covers(LIDAR_TOPIC, (t_ns - start) / NS_PER_S):
                    lidar_stamps.append(t_ns)
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == TRACKS_TOPIC:
                tr, _ = read_tracks_marker_array(msg)
                if tr.num_objects:
                    tracks_stamps.append(tr.stamp_ns)
                    tracks[tr.stamp_ns] = tr
            else:
                pose = read_odometry(msg)
                ego[pose.stamp_ns] = pose
    return start, tracks_stamps, lidar_stamps, tracks, ego


def cloud_in_odom(bag: Path, stamp_ns: int, ego_pose, T_ego_from_lidar: np.ndarray) -> np.ndarray:
    """The sweep within 50 ms of ``stamp_ns`` as (N, 2) odometry-frame points above 0.3 m (ego frame)."""
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == LIDAR_TOPIC]
        for conn, t_ns, raw in reader.messages(connections=conns, start=stamp_ns - NS_PER_S // 20, stop=stamp_ns + NS_PER_S // 20):
            cloud = read_pointcloud2(reader.deserialize(raw, conn.msgtype))
            pts = transform_points(T_ego_from_lidar, cloud.points_in_lidar.astype(np.float64))
            pts = pts[np.isfinite(pts).all(axis=1) & (pts[:, 2] > 0.3)]
            return transform_points_2d(se2_matrix(*ego_pose.xy_m, ego_pose.yaw_rad), pts[:, :2])
    return np.zeros((0, 2))


def birdseye_panel(title, cycle, tracks, ego, truth, bag, T_ego_from_lidar) -> dict:
    """The ``plot_birdseye`` panel of one ``CycleRecord``: 2 s of past tracks, the published modes
    with their probabilities, the true futures (``truth(track, stamp)``, optional) and the sweep."""
    stamps = np.array(sorted(tracks))
    ego_stamps = np.array(sorted(ego))
    pose = ego[int(ego_stamps[np.argmin(np.abs(ego_stamps - cycle.stamp_ns))])]
    past_stamps = stamps[(stamps <= cycle.stamp_ns) & (stamps > cycle.stamp_ns - 2 * NS_PER_S)]
    past, predicted, true, probabilities = {}, {}, {}, {}
    for k, tid in enumerate(cycle.track_ids):
        pts = []
        for t in past_stamps:
            tr = tracks[int(t)]
            hit = np.flatnonzero(tr.track_ids == tid)
            if hit.size:
                pts.append(tr.xy_m[hit[0]])
        if pts:
            past[int(tid)] = np.array(pts)
        predicted[int(tid)] = cycle.trajectories[k]
        if cycle.probabilities is not None:
            probabilities[int(tid)] = cycle.probabilities[k]
        gt = truth(int(tid), cycle.stamp_ns) if truth else None
        if gt is not None:
            true[int(tid)] = gt
    return {"title": title, "ego_xy": pose.xy_m, "points_xy": cloud_in_odom(bag, cycle.stamp_ns, pose, T_ego_from_lidar),
            "past": past, "predicted": predicted, "truth": true, "probabilities": probabilities}
