"""What a planner consumes: Autoware-style PredictedObjects, built without any message package.

``build_predicted_objects`` turns one cycle's ``Predictions`` plus the tracker's message of that
cycle (``TrackedObjects``, with ``TrackDetails`` when the source is Autoware TrackedObjects) into
plain ``PredictedObject`` dataclasses, one per tracked object, as Autoware's learned predictors
(SIMPL, MTR) fill the message:

- ``object_id`` (UUID), ``classification`` (the original labels and probabilities, 8-11
  included), ``shape``, ``existence_probability`` and the initial pose/twist are the tracker's,
  passed through. Sources without them (MarkerArray / Detection3DArray tracks): the UUID is the
  track id as a 128-bit big-endian integer, the class maps to its Autoware label with
  probability 1, the shape is the box, existence probability 1.
- every path starts at the current pose (``path[0]``), then one pose per predicted step
  (``time_step`` = the model's 0.4 s, 10 steps = 4 s); yaw from consecutive points, held where
  the object moves less than ``STANDSTILL_STEP_M`` in a step (and the tracker's yaw until it first
  moves); z is the object's.
- ``confidence`` is the mode probability; paths sorted by it, modes of probability 0 dropped,
  at most ``MAX_PATHS`` (the message's bound).
- Every tracked object appears: an object the predictions lack (none should: the engine predicts
  every object) gets one kinematic path from the tracker's velocity, or a stationary one, and is
  counted in ``PredictedObjectsData.filled``.

``predicted_objects_cdr`` serialises the result as ``autoware_perception_msgs/msg/PredictedObjects``
CDR bytes (XCDR1 little endian, what rmw publishes and MCAP stores), so neither the node nor the
bag writer builds thousands of Pose objects per cycle.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.cdr import CdrWriter
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import CLASS_ID, Predictions, TrackedObjects

#: Autoware ObjectClassification label of each project class (BICYCLE for cyclists).
AUTOWARE_LABEL_OF_CLASS = {"car": 1, "truck": 2, "bus": 3, "pedestrian": 7, "cyclist": 6, "unknown": 0}
#: The classification of an object from a source without one: its class's label, probability 1.
_CLASSIFICATION_OF_CLASS_ID = {k: ((AUTOWARE_LABEL_OF_CLASS.get(n, 0), 1.0),) for n, k in reversed(CLASS_ID.items())}
_UNKNOWN_CLASSIFICATION = ((AUTOWARE_LABEL_OF_CLASS["unknown"], 1.0),)
#: autoware_perception_msgs/Shape types.
SHAPE_BOUNDING_BOX, SHAPE_CYLINDER, SHAPE_POLYGON = 0, 1, 2
#: PredictedObjectKinematics.predicted_paths is bounded to 10; PredictedPath.path to 100.
MAX_PATHS = 10
MAX_PATH_POSES = 100
#: A step shorter than this (metres) keeps the previous yaw (standstill: no direction).
STANDSTILL_STEP_M = 0.05


@dataclass(frozen=True)
class PredictedPath:
    """``poses`` (P, 7) x, y, z, qx, qy, qz, qw in the output frame; pose i at i * ``time_step_s``."""

    poses: np.ndarray
    time_step_s: float
    confidence: float


@dataclass(frozen=True)
class PredictedObject:
    """One object. ``initial_pose`` (7,) like a path pose; ``initial_twist`` (6,) linear xyz, angular
    xyz in the object frame; ``classification`` ((label, probability), ...); ``footprint`` (F, 3).
    Its paths, most confident first: ``path_poses`` (k, P, 7) like ``PredictedPath.poses``,
    ``path_confidences`` (k,), pose i at i * ``time_step_s`` (arrays, not one object per path: the
    node builds about 200 paths per cycle)."""

    uuid: bytes
    existence_probability: float
    classification: tuple
    initial_pose: np.ndarray
    initial_twist: np.ndarray
    path_poses: np.ndarray
    path_confidences: np.ndarray
    time_step_s: float
    shape_type: int
    footprint: np.ndarray
    dimensions: np.ndarray
    track_id: int

    @property
    def paths(self) -> tuple[PredictedPath, ...]:
        """The paths one by one."""
        return tuple(PredictedPath(poses=poses, time_step_s=self.time_step_s, confidence=float(c))
                     for poses, c in zip(self.path_poses, self.path_confidences))


@dataclass(frozen=True)
class PredictedObjectsData:
    """One cycle's objects, in ``frame_id`` at ``stamp_ns``; ``filled`` = objects that the predictions
    lacked and got a kinematic path here; ``stationary`` = objects given a stationary path."""

    stamp_ns: int
    frame_id: str
    objects: tuple
    filled: int = 0
    stationary: int = 0


def uuid_of_track_id(track_id: int) -> bytes:
    """16 bytes for a source without UUIDs: the track id as a big-endian 128-bit integer (so
    ``int.from_bytes(uuid, 'big')`` gives the id back)."""
    return int(track_id & ((1 << 128) - 1)).to_bytes(16, "big")


def path_yaws(xy: np.ndarray, initial_yaw, standstill_m: float = STANDSTILL_STEP_M) -> np.ndarray:
    """(..., P, 2) positions, point 0 the current one -> (..., P) yaw: ``initial_yaw`` (...) at 0,
    then the direction of each step from the previous point, held where a step is shorter than
    ``standstill_m`` (the last moving direction, or ``initial_yaw`` before any). Vectorised over
    the leading dimensions."""
    xy = np.asarray(xy, dtype=np.float64)
    init = np.broadcast_to(np.asarray(initial_yaw, dtype=np.float64), xy.shape[:-2])
    P = xy.shape[-2]
    yaw = np.empty(xy.shape[:-1])
    yaw[..., 0] = init
    if P > 1:
        d = np.diff(xy, axis=-2)
        moving = np.hypot(d[..., 0], d[..., 1]) >= standstill_m
        heading = np.arctan2(d[..., 1], d[..., 0])
        idx = np.where(moving, np.arange(1, P), 0)
        last = np.maximum.accumulate(idx, axis=-1)  # index of the last moving step <= i (0 = none yet)
        held = np.take_along_axis(heading, np.maximum(last, 1) - 1, axis=-1)
        yaw[..., 1:] = np.where(last > 0, held, init[..., None])
    return yaw


def _poses(xy: np.ndarray, z, yaw: np.ndarray) -> np.ndarray:
    """(..., P, 2), z (...), yaw (..., P) -> (..., P, 7) x, y, z, qx, qy, qz, qw."""
    out = np.zeros(xy.shape[:-1] + (7,))
    out[..., :2] = xy
    out[..., 2] = np.asarray(z, dtype=np.float64)[..., None]
    out[..., 5] = np.sin(yaw / 2.0)
    out[..., 6] = np.cos(yaw / 2.0)
    return out


def transform_xy_yaw(T_out_from_tracks: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SE(2) ``T_out_from_tracks`` (3, 3) applied to (N, 2) positions and (N,) yaws."""
    T = np.asarray(T_out_from_tracks, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64)
    return xy @ T[:2, :2].T + T[:2, 2], np.asarray(yaw, dtype=np.float64) + np.arctan2(T[1, 0], T[0, 0])


def build_predicted_objects(predictions: Predictions | None, tracks: TrackedObjects,
                            T_out_from_tracks: np.ndarray | None = None, frame_id: str | None = None,
                            dt_s: float = 0.4, steps: int = 10, stationary_classes: frozenset = frozenset()
                            ) -> PredictedObjectsData:
    """One ``PredictedObject`` per object of ``tracks`` (in their order).

    ``predictions`` (output frame ``predictions.frame_id``) give the paths of the objects they
    hold (matched by track id); ``T_out_from_tracks`` (3, 3) moves the tracks' poses into that frame
    (identity when the tracks already are in it). Objects of a class id in ``stationary_classes``
    (``predict.classes`` switched off) and objects the predictions lack get one path of probability
    1: stationary for the former, from the tracker's velocity (constant velocity; stationary when
    it has none) for the latter."""
    T = np.eye(3) if T_out_from_tracks is None else np.asarray(T_out_from_tracks, dtype=np.float64)
    frame = frame_id or (predictions.frame_id if predictions is not None else tracks.frame_id)
    time_step = float(predictions.dt_s) if predictions is not None else float(dt_s)
    xy_out, yaw_out = transform_xy_yaw(T, tracks.xy_m, tracks.yaw_rad)
    det = tracks.details
    row_of: dict[int, int] = {}
    all_poses = probs = None
    if predictions is not None and predictions.num_agents:
        row_of = {int(t): i for i, t in enumerate(predictions.track_ids)}
        traj = np.asarray(predictions.trajectories, dtype=np.float64)
        probs = np.asarray(predictions.probabilities, dtype=np.float64).reshape(predictions.num_agents, -1)
        if traj.ndim == 3:
            traj = traj[:, None]
        # every path of every predicted agent at once: the object's current pose, then the modes
        obj_of_row = np.full(predictions.num_agents, -1)
        for i, t in enumerate(tracks.track_ids):
            r = row_of.get(int(t))
            if r is not None:
                obj_of_row[r] = i
        have = obj_of_row >= 0
        o = np.where(have, obj_of_row, 0)
        K = traj.shape[1]
        start = np.broadcast_to(xy_out[o][:, None, None, :], (len(o), K, 1, 2))
        pts = np.concatenate([start, traj[:, :, : MAX_PATH_POSES - 1]], axis=2)
        yaw0 = np.broadcast_to(yaw_out[o][:, None], (len(o), K))
        all_poses = _poses(pts, np.broadcast_to(tracks.z_m[o][:, None], (len(o), K)), path_yaws(pts, yaw0))
        finite = np.isfinite(all_poses).all(axis=(2, 3))
    rot = np.arctan2(T[1, 0], T[0, 0])
    n_obj = tracks.num_objects
    # the initial poses and twists of every object at once
    poses0 = np.zeros((n_obj, 7))
    poses0[:, :2] = xy_out
    poses0[:, 2] = tracks.z_m
    if det is not None:
        q = np.asarray(det.orientation_xyzw, dtype=np.float64).reshape(-1, 4)
        rz, rw = np.sin(rot / 2.0), np.cos(rot / 2.0)  # rotate the sent orientation about z into the output frame
        poses0[:, 3:] = np.stack([rw * q[:, 0] - rz * q[:, 1], rw * q[:, 1] + rz * q[:, 0],
                                  rw * q[:, 2] + rz * q[:, 3], rw * q[:, 3] - rz * q[:, 2]], axis=1)
        twists = np.asarray(det.twist, dtype=np.float64).reshape(-1, 6)
    else:
        poses0[:, 5], poses0[:, 6] = np.sin(yaw_out / 2.0), np.cos(yaw_out / 2.0)
        v = np.asarray(tracks.velocity_mps, dtype=np.float64).reshape(-1, 2)
        c, s_ = np.cos(tracks.yaw_rad), np.sin(tracks.yaw_rad)
        twists = np.zeros((n_obj, 6))
        ok = np.isfinite(v).all(axis=1)
        twists[ok, 0] = (c * v[:, 0] + s_ * v[:, 1])[ok]
        twists[ok, 1] = (-s_ * v[:, 0] + c * v[:, 1])[ok]
    track_ids = [int(t) for t in tracks.track_ids]
    class_ids = [int(c) for c in tracks.class_ids]
    z_m, yaw_list = np.asarray(tracks.z_m, dtype=np.float64).tolist(), yaw_out.tolist()
    dimensions = np.asarray(tracks.extent_m, dtype=np.float64).reshape(n_obj, 3)
    if all_poses is not None:
        # the paths' order, kept modes and confidences for every predicted agent at once (the
        # loop below only slices): most probable first, probability > 0 and finite, at most
        # MAX_PATHS, confidences renormalised over the kept ones
        order_all = np.argsort(-probs, axis=1, kind="stable")
        p_sorted = np.take_along_axis(probs, order_all, axis=1)
        keep_all = (p_sorted > 0) & np.take_along_axis(finite, order_all, axis=1)
        keep_all &= np.cumsum(keep_all, axis=1) <= MAX_PATHS
        kept_sum = np.where(keep_all, p_sorted, 0.0).sum(axis=1, keepdims=True)
        conf_all = p_sorted / np.maximum(kept_sum, 1e-300)
        all_poses[:, :, 0] = poses0[o][:, None]  # every path starts at the object's current pose
        # the kept paths of all rows, row by row in rank order; row r's are [first[r], first[r + 1])
        kept_row, kept_rank = np.nonzero(keep_all)
        kept_poses = all_poses[kept_row, order_all[kept_row, kept_rank]]
        kept_conf = conf_all[kept_row, kept_rank]
        first = np.concatenate([[0], np.cumsum(keep_all.sum(axis=1))]).tolist()
    objects, filled, stationary = [], 0, 0
    for i in range(n_obj):
        tid, cid = track_ids[i], class_ids[i]
        z = z_m[i]
        yaw0 = yaw_list[i]
        pose0, twist = poses0[i], twists[i]
        row = row_of.get(tid)
        if cid in stationary_classes or row is None:
            if cid in stationary_classes or not np.all(np.isfinite(twist[:2])):
                future = np.repeat(xy_out[i][None], steps, axis=0)
                stationary += 1
            else:  # constant velocity from the tracker's twist (object frame -> output frame)
                c, s = np.cos(yaw0), np.sin(yaw0)
                v_out = np.array([c * twist[0] - s * twist[1], s * twist[0] + c * twist[1]])
                future = xy_out[i][None] + v_out[None] * (np.arange(1, steps + 1) * time_step)[:, None]
            filled += row is None and cid not in stationary_classes
            future = np.asarray(future, dtype=np.float64)[: MAX_PATH_POSES - 1]
            pts = np.concatenate([xy_out[i][None], future], axis=0)
            path_poses = _poses(pts, z, path_yaws(pts, yaw0))[None]
            path_poses[0, 0] = pose0
            path_conf = np.ones(1)
            if not np.all(np.isfinite(future)):
                path_poses, path_conf = path_poses[:0], path_conf[:0]
        else:
            path_poses = kept_poses[first[row]:first[row + 1]]
            path_conf = kept_conf[first[row]:first[row + 1]]
        if det is not None:
            uuid = bytes(det.uuid[i])
            existence = float(det.existence_probability[i])
            classification = tuple(det.classification[i])
            shape_type, footprint = int(det.shape_type[i]), np.asarray(det.footprint[i], np.float32).reshape(-1, 3)
        else:
            uuid = uuid_of_track_id(tid)
            existence = 1.0
            classification = _CLASSIFICATION_OF_CLASS_ID.get(cid, _UNKNOWN_CLASSIFICATION)
            shape_type, footprint = SHAPE_BOUNDING_BOX, np.zeros((0, 3), np.float32)
        objects.append(PredictedObject(
            uuid=uuid, existence_probability=existence, classification=classification, initial_pose=pose0,
            initial_twist=twist, path_poses=path_poses, path_confidences=path_conf, time_step_s=time_step,
            shape_type=shape_type, footprint=footprint,
            dimensions=dimensions[i], track_id=tid))
    return PredictedObjectsData(stamp_ns=int(tracks.stamp_ns if predictions is None else predictions.stamp_ns),
                                frame_id=frame, objects=tuple(objects), filled=int(filled), stationary=int(stationary))


# ------------------------------------------------------------------ CDR
#: An object's initial pose, twist and acceleration with their covariances: 127 float64 (pose 7,
#: covariance 36, twist 6, covariance 36, acceleration 6, covariance 36); the covariances and the
#: acceleration stay zero.
_KINEMATICS_DOUBLES = 127
_POSE_AT, _TWIST_AT = 0, 43
_U32 = struct.Struct("<I")
_HEAD = struct.Struct("<16sfI")
_CLASSIFICATION = struct.Struct("<B3xf")
_SHAPE = struct.Struct("<B3xI")
_DIMENSIONS = struct.Struct("<3d")
_PAD4 = bytes(4)


def _path_records(poses_per_path: int) -> np.dtype:
    """One PredictedPath as CDR bytes: pose count, poses, time_step (sec, nanosec), confidence.

    Packed, no padding: a path's pose count always lands 4 bytes past a multiple of 8 (the
    object's kinematics end 8-aligned and the path count follows), so its poses are 8-aligned, and
    each path is 4 + 56 P + 12 bytes, which keeps the next pose count 4 past a multiple of 8."""
    return np.dtype([("n", "<u4"), ("poses", "<f8", (poses_per_path, 7)), ("sec", "<i4"), ("nanosec", "<u4"),
                     ("confidence", "<f4")])


def _paths_cdr(objects) -> tuple[memoryview, list[int]]:
    """Every object's paths as CDR bytes, all at once, and where each object's begin and end
    (object i's are ``bytes[at[i]:at[i + 1]]``)."""
    lengths = {obj.path_poses.shape[1] for obj in objects if len(obj.path_confidences)}
    if len(lengths) > 1:  # paths of different lengths (none of the builder's): object by object
        parts = [_paths_cdr((obj,))[0].tobytes() for obj in objects]
        return memoryview(b"".join(parts)), np.concatenate([[0], np.cumsum([len(p) for p in parts])]).tolist()
    dtype = _path_records(lengths.pop() if lengths else 0)
    records = np.empty(sum(len(obj.path_confidences) for obj in objects), dtype)
    if len(records):
        records["n"] = dtype["poses"].shape[0]
        records["poses"] = np.concatenate([obj.path_poses for obj in objects])
        step_ns = np.concatenate([np.full(len(obj.path_confidences), round(obj.time_step_s * NS_PER_S), np.int64)
                                  for obj in objects])
        records["sec"], records["nanosec"] = step_ns // NS_PER_S, step_ns % NS_PER_S
        records["confidence"] = np.concatenate([obj.path_confidences for obj in objects])
    counts = np.cumsum([0] + [len(obj.path_confidences) for obj in objects])
    return memoryview(records.tobytes()), (counts * dtype.itemsize).tolist()


def predicted_objects_cdr(data: PredictedObjectsData) -> bytes:
    """``autoware_perception_msgs/msg/PredictedObjects`` CDR bytes of ``data`` (covariances zero,
    acceleration zero). Decodes with the message definitions (tested with ``rosbags``)."""
    w = CdrWriter()
    w.pack(4, "iI", int(data.stamp_ns // NS_PER_S), int(data.stamp_ns % NS_PER_S))
    w.string(data.frame_id)
    objects = data.objects
    w.pack(4, "I", len(objects))
    if not objects:
        return bytes(w.buf)
    kinematics = np.zeros((len(objects), _KINEMATICS_DOUBLES), "<f8")
    kinematics[:, _POSE_AT:_POSE_AT + 7] = [obj.initial_pose for obj in objects]
    kinematics[:, _TWIST_AT:_TWIST_AT + 6] = [obj.initial_twist for obj in objects]
    kinematics_bytes = memoryview(kinematics.tobytes())
    size = 8 * _KINEMATICS_DOUBLES
    paths_bytes, path_at = _paths_cdr(objects)
    buf = w.buf
    for i, obj in enumerate(objects):
        # UUID uint8[16] (no length), existence_probability, classification: 4-aligned throughout
        # (each ObjectClassification is a uint8 label, 3 bytes of padding and a float32)
        buf += _HEAD.pack(bytes(obj.uuid)[:16], obj.existence_probability, len(obj.classification))
        for label, prob in obj.classification:
            buf += _CLASSIFICATION.pack(int(label), float(prob))
        if (len(buf) - 4) % 8:
            buf += _PAD4  # the kinematics are float64: 8-aligned
        buf += kinematics_bytes[i * size:(i + 1) * size]
        buf += _U32.pack(len(obj.path_confidences))  # 8-aligned here: no padding before it
        buf += paths_bytes[path_at[i]:path_at[i + 1]]
        # Shape: type (the paths end 4 past a multiple of 8), footprint Point32[], dimensions Vector3
        buf += _SHAPE.pack(int(obj.shape_type), len(obj.footprint))
        if len(obj.footprint):
            buf += np.ascontiguousarray(obj.footprint, dtype="<f4").tobytes()
        if (len(buf) - 4) % 8:
            buf += _PAD4
        buf += _DIMENSIONS.pack(*map(float, obj.dimensions))
    return bytes(w.buf)


def cycle_tracks(pipeline, predictions: Predictions) -> tuple[TrackedObjects, np.ndarray] | None:
    """The tracks message at the predictions' stamp (from ``pipeline``, a
    ``core.windows.InputPipeline``) and ``T_out_from_tracks`` (3, 3): tracks in the odometry child
    frame (``base_link``) are moved with the ego pose at the stamp, as the window does. None when
    the message is gone (a reset in between). Fast: the node calls it under its intake lock."""
    tracks = pipeline.tracks.nearest(int(predictions.stamp_ns), 0)
    if tracks is None:
        return None
    T = np.eye(3)
    odom = pipeline.odometry.latest()
    if tracks.frame_id != predictions.frame_id and odom is not None and tracks.frame_id == odom.child_frame_id:
        ego = pipeline.ego_pose_at(int(predictions.stamp_ns))
        if ego is not None:
            c, s = np.cos(ego[2]), np.sin(ego[2])
            T = np.array([[c, -s, ego[0]], [s, c, ego[1]], [0.0, 0.0, 1.0]])
    return tracks, T


def cycle_predicted_objects(pipeline, predictions: Predictions, stationary_classes: frozenset = frozenset()
                            ) -> PredictedObjectsData | None:
    """The PredictedObjects of one engine cycle: every object of the tracks message at the
    predictions' stamp, in the predictions' frame (``cycle_tracks`` + ``build_predicted_objects``)."""
    got = cycle_tracks(pipeline, predictions)
    if got is None:
        return None
    tracks, T = got
    return build_predicted_objects(predictions, tracks, T_out_from_tracks=T, stationary_classes=stationary_classes)
