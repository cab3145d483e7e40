"""Rolling input buffers and window assembly (resampling + ego-future elimination).

``InputPipeline`` is the single path from decoded messages to a ``Window``: the live node and
the offline tools (dataset extraction, predict-bag) feed it messages in arrival order and ask
for a window at each cycle's tracks stamp, so their preprocessing is identical.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.buffers import StampedBuffer
from crossmodal_ros.core.camera import PinholeCamera
from crossmodal_ros.core.geometry import invert_se2, se2_matrix, transform_points_2d, wrap_angle
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import (
    AgentHistory,
    CameraImage,
    CameraIntrinsics,
    EgoPose,
    PointCloud,
    TrackedObjects,
    Window,
)

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class BufferConfig:
    """How long inputs are kept and how far a message may be from the step it serves.

    ``horizon_s`` must exceed the observed span ((observed_steps - 1) x dt = 1.6 s) plus
    margin. ``clock_jump_back_s``: a tracks/odometry stamp this far behind the newest one
    (a bag loop, ``/clock`` going backwards) clears every buffer.
    """

    horizon_s: float = 3.0
    max_items: int = 64
    track_tolerance_s: float = 0.06
    sensor_tolerance_s: float = 0.06
    #: A step's LiDAR sweep may be up to half a 0.4 s step from it (placed with the ego pose at
    #: its own stamp), so a LiDAR that loses sweeps still fills the window (issue 15).
    cloud_tolerance_s: float = 0.2
    odometry_extrapolation_s: float = 0.25
    clock_jump_back_s: float = 0.5
    #: Odometry "teleports" (relocalisation): a jump of more than ``teleport_min_m`` +
    #: ``teleport_speed_mps`` x dt, or of more than ``teleport_min_rad`` + ``teleport_yaw_rate_radps``
    #: x dt in yaw, between consecutive odometry messages clears every buffer.
    teleport_min_m: float = 2.0
    teleport_speed_mps: float = 70.0
    teleport_min_rad: float = 0.5
    teleport_yaw_rate_radps: float = 3.0


@dataclass
class PipelineCounters:
    """What the pipeline has had to do that diagnostics should report."""

    resets: int = 0
    windows: int = 0
    capped_agents: int = 0
    windows_without_odometry: int = 0


class InputPipeline:
    """Buffers per input and ``window(stamp_ns)``.

    ``T_ego_from_lidar`` (4x4) and ``T_ego_from_camera`` (4x4, optical frame) are the sensor
    extrinsics (parameters: TF is not available from the package index).
    """

    def __init__(self, inputs: InputsConfig, T_ego_from_lidar: np.ndarray, T_ego_from_camera: np.ndarray,
                 buffers: BufferConfig | None = None):
        self.inputs = inputs
        self.buffers = buffers or BufferConfig()
        self.T_ego_from_lidar = np.asarray(T_ego_from_lidar, dtype=np.float64)
        self.T_ego_from_camera = np.asarray(T_ego_from_camera, dtype=np.float64)
        horizon_ns = int(self.buffers.horizon_s * NS_PER_S)
        n = self.buffers.max_items
        self.tracks: StampedBuffer[TrackedObjects] = StampedBuffer(horizon_ns, n)
        self.odometry: StampedBuffer[EgoPose] = StampedBuffer(horizon_ns, 4 * n)
        self.clouds: StampedBuffer[PointCloud] = StampedBuffer(horizon_ns, n)
        self.images: StampedBuffer[CameraImage] = StampedBuffer(horizon_ns, n)
        self.labels: StampedBuffer[CameraImage] = StampedBuffer(horizon_ns, n)
        self.camera_info: CameraIntrinsics | None = None
        self.counters = PipelineCounters()

    # ------------------------------------------------------------------ inputs
    def reset(self, reason: str = "") -> None:
        """Clear every buffer (clock jumped back, bag looped)."""
        for buf in (self.tracks, self.odometry, self.clouds, self.images, self.labels):
            buf.clear()
        self.counters.resets += 1
        logger.info("input buffers reset%s", f": {reason}" if reason else "")

    def _check_jump(self, buf: StampedBuffer, stamp_ns: int, name: str) -> bool:
        latest = buf.latest_stamp_ns
        if latest is not None and stamp_ns < latest - int(self.buffers.clock_jump_back_s * NS_PER_S):
            self.reset(f"{name} stamp went back {(latest - stamp_ns) / NS_PER_S:.2f} s")
            return True
        return False

    def add_tracks(self, tracks: TrackedObjects) -> bool:
        """Buffer tracks; returns True when the stamp jumped back and the buffers were reset."""
        jumped = self._check_jump(self.tracks, tracks.stamp_ns, "tracks")
        self.tracks.add(tracks.stamp_ns, tracks)
        return jumped

    def add_odometry(self, pose: EgoPose) -> bool:
        jumped = self._check_jump(self.odometry, pose.stamp_ns, "odometry")
        self.odometry.add(pose.stamp_ns, pose)
        return jumped

    def odometry_jump(self, pose: EgoPose) -> str | None:
        """Why ``pose`` is a teleport from the newest buffered odometry (None when it is not, or
        when it is not newer than it)."""
        latest = self.odometry.latest()
        if latest is None or pose.stamp_ns <= latest.stamp_ns:
            return None
        b = self.buffers
        dt_s = (pose.stamp_ns - latest.stamp_ns) / NS_PER_S
        dist = float(np.hypot(*(pose.xy_m - latest.xy_m)))
        dyaw = abs(float(wrap_angle(pose.yaw_rad - latest.yaw_rad)))
        if dist > b.teleport_min_m + b.teleport_speed_mps * dt_s or dyaw > b.teleport_min_rad + b.teleport_yaw_rate_radps * dt_s:
            return f"odometry jumped {dist:.1f} m and {dyaw:.2f} rad in {dt_s:.2f} s"
        return None

    def class_changes(self, tracks: TrackedObjects) -> int:
        """How many of ``tracks``' ids had another class in the newest earlier tracks message
        (an id reused for a different object: its history is not carried over)."""
        before, _ = self.tracks.bracket(tracks.stamp_ns - 1)
        if before is None or tracks.num_objects == 0 or before[1].num_objects == 0:
            return 0
        prev = before[1]
        common, i, j = np.intersect1d(tracks.track_ids, prev.track_ids, assume_unique=False, return_indices=True)
        return int(np.count_nonzero(tracks.class_ids[i] != prev.class_ids[j])) if len(common) else 0

    def add_cloud(self, cloud: PointCloud) -> None:
        self.clouds.add(cloud.stamp_ns, cloud)

    def add_image(self, image: CameraImage) -> None:
        self.images.add(image.stamp_ns, image)

    def add_labels(self, labels: CameraImage) -> None:
        self.labels.add(labels.stamp_ns, labels)

    def add_camera_info(self, info: CameraIntrinsics) -> None:
        self.camera_info = info

    @property
    def camera(self) -> PinholeCamera | None:
        if self.camera_info is None:
            return None
        return PinholeCamera(K=self.camera_info.K, width=self.camera_info.width,
                             height=self.camera_info.height, T_ego_from_camera=self.T_ego_from_camera)

    # ------------------------------------------------------------------ window
    def ego_pose_at(self, stamp_ns: int) -> np.ndarray | None:
        """(x, y, yaw) of the ego in odom at ``stamp_ns``, linearly interpolated between odometry
        messages, or extrapolated with the nearest message's speed and yaw rate up to
        ``odometry_extrapolation_s``; None beyond."""
        before, after = self.odometry.bracket(stamp_ns)
        if before is not None and after is not None:
            (t0, p0), (t1, p1) = before, after
            a = (stamp_ns - t0) / max(t1 - t0, 1)
            xy = (1 - a) * p0.xy_m + a * p1.xy_m
            yaw = p0.yaw_rad + a * float(wrap_angle(p1.yaw_rad - p0.yaw_rad))
            return np.array([xy[0], xy[1], yaw])
        ref = before or after
        if ref is None:
            return None
        t_ref, p = ref
        dt_s = (stamp_ns - t_ref) / NS_PER_S
        if abs(dt_s) > self.buffers.odometry_extrapolation_s:
            return None
        yaw = p.yaw_rad + p.yaw_rate_radps * dt_s
        mid = p.yaw_rad + 0.5 * p.yaw_rate_radps * dt_s
        xy = p.xy_m + p.speed_mps * dt_s * np.array([np.cos(mid), np.sin(mid)])
        return np.array([xy[0], xy[1], yaw])

    def window(self, stamp_ns: int) -> Window | None:
        """Assemble the window whose last observed step is ``stamp_ns`` (a tracks stamp).

        Returns None when no tracks message lies within tolerance of ``stamp_ns``.
        """
        cfg, bcfg = self.inputs, self.buffers
        track_tol = int(bcfg.track_tolerance_s * NS_PER_S)
        current = self.tracks.nearest(stamp_ns, track_tol)
        if current is None:
            return None
        T_obs = cfg.observed_steps
        dt_ns = int(round(cfg.dt_s * NS_PER_S))
        steps = np.array([stamp_ns - (T_obs - 1 - k) * dt_ns for k in range(T_obs)], dtype=np.int64)

        ego = [self.ego_pose_at(int(t)) for t in steps]
        have_odometry = all(p is not None for p in ego)
        if have_odometry:
            ego_arr = np.stack(ego)
            T_odom_from_window = se2_matrix(*ego_arr[0])
            odom_frame = self.odometry.latest().frame_id
            child_frame = self.odometry.latest().child_frame_id
        else:
            ego_arr = np.zeros((T_obs, 3))
            T_odom_from_window = np.eye(3)
            odom_frame = current.frame_id
            child_frame = None
            self.counters.windows_without_odometry += 1
        T_window_from_odom = invert_se2(T_odom_from_window)

        ids = current.track_ids
        K = len(ids)
        xy = np.zeros((K, T_obs, 2))
        yaw = np.zeros((K, T_obs))
        valid = np.zeros((K, T_obs), dtype=bool)
        order = np.argsort(ids, kind="stable")
        sorted_ids = ids[order]
        for k, t in enumerate(steps):
            msg = current if k == T_obs - 1 else self.tracks.nearest(int(t), track_tol)
            if msg is None or msg.num_objects == 0:
                continue
            pos = np.searchsorted(sorted_ids, msg.track_ids)
            pos = np.clip(pos, 0, max(K - 1, 0))
            hit = (K > 0) & (sorted_ids[pos] == msg.track_ids) if K else np.zeros(msg.num_objects, bool)
            if K:  # an id seen with another class is another object: do not join their histories
                hit &= current.class_ids[order[pos]] == msg.class_ids
            rows = order[pos[hit]]
            pts, yaws = msg.xy_m[hit], msg.yaw_rad[hit]
            if have_odometry and child_frame is not None and msg.frame_id == child_frame:
                # tracks in the ego frame: move them to odom with the ego pose at that stamp
                T_odom_from_ego = se2_matrix(*ego_arr[k])
                pts = transform_points_2d(T_odom_from_ego, pts)
                yaws = yaws + ego_arr[k, 2]
            xy[rows, k] = transform_points_2d(T_window_from_odom, pts)
            yaw[rows, k] = wrap_angle(yaws - (ego_arr[0, 2] if have_odometry else 0.0))
            valid[rows, k] = True
        _fill_gaps(xy, yaw, valid)

        def in_window(poses_in_odom: np.ndarray) -> np.ndarray:  # (n, 3) odom poses -> window frame
            return np.column_stack([transform_points_2d(T_window_from_odom, poses_in_odom[:, :2]),
                                    wrap_angle(poses_in_odom[:, 2] - ego_arr[0, 2])])

        ego_in_window = in_window(ego_arr) if have_odometry else np.zeros((T_obs, 3))

        # the tracker's velocity at the last step, rotated into the window frame (tracks in the
        # ego frame: first by the ego's yaw then; ego motion is not added)
        vel = np.asarray(current.velocity_mps, dtype=np.float64).reshape(K, 2)
        rot = -(ego_arr[0, 2] if have_odometry else 0.0)
        if have_odometry and child_frame is not None and current.frame_id == child_frame:
            rot += ego_arr[-1, 2]
        c, s = np.cos(rot), np.sin(rot)
        vel = vel @ np.array([[c, s], [-s, c]])
        keep = np.argsort(np.linalg.norm(xy[:, -1] - ego_in_window[-1, :2], axis=1), kind="stable")
        if K > cfg.max_agents:
            self.counters.capped_agents += K - cfg.max_agents
            keep = keep[: cfg.max_agents]
        keep = np.sort(keep)
        agents = AgentHistory(
            track_ids=ids[keep].copy(), class_ids=current.class_ids[keep].copy(),
            past_xy_m=xy[keep], past_yaw_rad=yaw[keep], past_valid=valid[keep],
            extent_m=current.extent_m[keep].copy(), z_m=current.z_m[keep].copy(),
            neighbor_idx=nearest_neighbors(xy[keep, -1], cfg.num_neighbors), velocity_mps=vel[keep],
        )
        sensor_tol = int(bcfg.sensor_tolerance_s * NS_PER_S)
        clouds = tuple(self.clouds.nearest(int(t), int(bcfg.cloud_tolerance_s * NS_PER_S)) for t in steps)
        cloud_ego = ego_in_window.copy()
        if have_odometry:
            for k, cloud in enumerate(clouds):
                pose = self.ego_pose_at(cloud.stamp_ns) if cloud is not None and cloud.stamp_ns != steps[k] else None
                if pose is not None:
                    cloud_ego[k] = in_window(pose[None])[0]
        self.counters.windows += 1
        return Window(
            stamp_ns=int(stamp_ns), step_stamps_ns=steps, dt_s=cfg.dt_s, odom_frame_id=odom_frame,
            T_odom_from_window=T_odom_from_window, ego_xyyaw_in_window=ego_in_window, agents=agents,
            clouds=clouds, cloud_ego_xyyaw_in_window=cloud_ego,
            images=tuple(self.images.nearest(int(t), sensor_tol) for t in steps),
            labels=tuple(self.labels.nearest(int(t), sensor_tol) for t in steps),
            T_ego_from_lidar=self.T_ego_from_lidar, camera=self.camera,
        )


def _fill_gaps(xy: np.ndarray, yaw: np.ndarray, valid: np.ndarray) -> None:
    """In place: linear interpolation between valid steps, hold at the ends (per agent); yaw is
    unwrapped along the valid steps first (as ``np.unwrap`` of them, then ``np.interp``).

    Vectorised over agents (no per-agent Python loop); same values as the per-agent
    ``np.interp``/``np.unwrap`` formulation, bit for bit (tested)."""
    K, T = valid.shape
    if K == 0 or valid.all():
        return
    rows = np.nonzero(~valid.all(axis=1) & valid.any(axis=1))[0]
    if rows.size == 0:
        return
    v = valid[rows]
    t = np.arange(T)
    prev = np.maximum.accumulate(np.where(v, t, -1), axis=1)  # last valid step <= t (-1: none)
    nxt = np.minimum.accumulate(np.where(v, t, T)[:, ::-1], axis=1)[:, ::-1]  # first valid step >= t (T: none)
    lo = np.where(prev < 0, nxt, prev)  # hold the first valid value before it
    hi = np.where(nxt >= T, lo, nxt)  # hold the last valid value after it
    lo = np.where(nxt >= T, hi, lo)
    span = (hi - lo).astype(np.float64)
    frac_num = (t[None, :] - lo).astype(np.float64)
    r = np.arange(rows.size)[:, None]

    def interp(f: np.ndarray) -> np.ndarray:  # f: (R, T) with valid entries meaningful
        f_lo, f_hi = f[r, lo], f[r, hi]
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = (f_hi - f_lo) / span
            out = slope * frac_num + f_lo
        return np.where(span > 0, out, f_lo)

    for d in range(2):
        xy[rows, :, d] = interp(xy[rows, :, d])
    # np.unwrap over the valid steps of each agent
    y = yaw[rows]
    pv = np.maximum.accumulate(np.where(v, t, -1), axis=1)
    before = np.concatenate([np.full((rows.size, 1), -1), pv[:, :-1]], axis=1)  # previous valid step < t
    has_prev = v & (before >= 0)
    dd = np.where(has_prev, y - y[r, np.maximum(before, 0)], 0.0)
    ddmod = wrap_angle(dd)
    ddmod = np.where((ddmod == -np.pi) & (dd > 0), np.pi, ddmod)
    correct = ddmod - dd
    correct = np.where(np.abs(dd) < np.pi, 0.0, correct)
    correct = np.where(has_prev, correct, 0.0)
    unwrapped = np.where(v, y + np.cumsum(correct, axis=1), 0.0)
    yaw[rows] = interp(unwrapped)


def nearest_neighbors(points_xy: np.ndarray, m: int) -> np.ndarray:
    """(K, m) indices of each point's m nearest other points (by distance), -1 padded."""
    K = points_xy.shape[0]
    out = np.full((K, m), -1, dtype=np.int64)
    if K <= 1 or m <= 0:
        return out
    d = np.linalg.norm(points_xy[:, None, :] - points_xy[None, :, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    take = min(m, K - 1)
    idx = np.argsort(d, axis=1, kind="stable")[:, :take]
    out[:, :take] = idx
    return out
