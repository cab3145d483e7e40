"""Message readers: ROS messages -> core types, by attribute access only.

The same functions serve the live node (rclpy message objects) and the offline tools
(objects deserialised by ``rosbags``), so preprocessing cannot drift between them. Nothing
here imports a message package. Every reader raises ``MessageError`` with a short machine
reason (``code``) and a human sentence; callers log it (throttled) and report it in
``/diagnostics``. Readers never return NaN-laden data silently: clouds keep NaN rows so the
health monitor can count them; tracks with non-finite poses are dropped and counted.
"""

from __future__ import annotations

import hashlib

import numpy as np

from crossmodal_ros.core.geometry import yaw_from_quaternion
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import (
    CLASS_ID,
    CameraImage,
    CameraIntrinsics,
    EgoPose,
    PointCloud,
    TrackDetails,
    TrackedObjects,
)

#: sensor_msgs/PointField datatypes -> numpy base types.
POINTFIELD_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
#: Upper bound on points accepted in one cloud (a 128-beam sensor gives ~2.6 M).
MAX_CLOUD_POINTS = 4_000_000
#: Upper bound on image side length, px.
MAX_IMAGE_SIDE_PX = 8192
#: Upper bound on objects read from one tracks message; the rest are dropped (``tracks_too_many``).
MAX_TRACKED_OBJECTS = 2000

IMAGE_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}

#: Autoware ObjectClassification labels -> project classes.
AUTOWARE_LABELS = {0: "unknown", 1: "car", 2: "truck", 3: "bus", 4: "truck", 5: "cyclist",
                   6: "cyclist", 7: "pedestrian"}
#: Class-name synonyms seen in MarkerArray namespaces and vision_msgs class ids.
CLASS_SYNONYMS = {
    "vehicle": "car", "regular_vehicle": "car", "van": "car", "trailer": "truck",
    "person": "pedestrian", "walker": "pedestrian", "bicycle": "cyclist", "bike": "cyclist",
    "motorcycle": "cyclist", "motorcyclist": "cyclist", "bicyclist": "cyclist", "rider": "cyclist",
}


class MessageError(ValueError):
    """A message that cannot be used. ``code`` is a short stable reason for diagnostics."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def header_stamp_ns(msg) -> int | None:
    """``msg.header.stamp`` in nanoseconds, or None for a message without a usable header."""
    try:
        return stamp_to_ns(msg.header.stamp)
    except Exception:  # noqa: BLE001 - any malformed header
        return None


def _as_bytes_array(data) -> np.ndarray:
    """uint8 view of a message's ``data`` field (bytes, array.array, list or numpy)."""
    if isinstance(data, np.ndarray):
        return data.view(np.uint8).reshape(-1)
    if isinstance(data, (bytes, bytearray, memoryview)):
        return np.frombuffer(data, dtype=np.uint8)
    try:  # array.array('B') from rclpy supports the buffer protocol
        return np.frombuffer(memoryview(data), dtype=np.uint8)
    except TypeError:
        return np.asarray(data, dtype=np.uint8)


def class_id_from_name(name: str) -> int:
    """Project class id of a class name (case-insensitive, synonyms mapped; else ``unknown``)."""
    key = str(name).strip().lower()
    key = CLASS_SYNONYMS.get(key, key)
    return CLASS_ID.get(key, CLASS_ID["unknown"])


def stable_track_id(key: str | bytes) -> int:
    """A non-negative 62-bit integer id for a string or UUID key, the same in every process."""
    raw = key.encode() if isinstance(key, str) else bytes(key)
    return int.from_bytes(hashlib.blake2b(raw, digest_size=8).digest(), "little") >> 2


def read_pointcloud2(msg) -> PointCloud:
    """sensor_msgs/PointCloud2 -> PointCloud (points in the message frame, metres).

    Accepts any field order and padding, float32/float64 coordinates, organised clouds
    (flattened) and big-endian data. Raises ``MessageError`` on missing x/y/z, inconsistent
    ``point_step``/``row_step``/``data`` lengths, or more than ``MAX_CLOUD_POINTS`` points.
    """
    fields = {f.name: f for f in msg.fields}
    for axis in ("x", "y", "z"):
        if axis not in fields:
            raise MessageError("cloud_missing_field", f"PointCloud2 has no '{axis}' field (fields: {sorted(fields)})")
    width, height = int(msg.width), int(msg.height)
    point_step, row_step = int(msg.point_step), int(msg.row_step)
    n = width * height
    if n > MAX_CLOUD_POINTS:
        raise MessageError("cloud_too_large", f"PointCloud2 has {n} points (limit {MAX_CLOUD_POINTS})")
    if point_step <= 0 and n > 0:
        raise MessageError("cloud_bad_layout", f"PointCloud2 point_step is {point_step}")
    if row_step < width * point_step:
        raise MessageError("cloud_bad_layout", f"PointCloud2 row_step {row_step} < width {width} x point_step {point_step}")
    data = _as_bytes_array(msg.data)
    if data.size < row_step * height:
        raise MessageError("cloud_bad_layout", f"PointCloud2 data has {data.size} bytes, expected {row_step * height}")
    endian = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for name in ("x", "y", "z", "intensity", "ring"):
        f = fields.get(name)
        if f is None:
            continue
        base = POINTFIELD_DTYPES.get(int(f.datatype))
        if base is None:
            raise MessageError("cloud_bad_datatype", f"PointCloud2 field '{name}' has unknown datatype {f.datatype}")
        if name in "xyz" and base not in ("f4", "f8"):
            raise MessageError("cloud_bad_datatype", f"PointCloud2 field '{name}' is {base}, expected float32/float64")
        if int(f.offset) + np.dtype(base).itemsize > point_step:
            raise MessageError("cloud_bad_layout", f"PointCloud2 field '{name}' at offset {f.offset} exceeds point_step {point_step}")
        names.append(name)
        formats.append(endian + base)
        offsets.append(int(f.offset))
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": point_step})
    if n == 0:
        rows = np.zeros(0, dtype=dtype)
    elif row_step == width * point_step:
        rows = data[: n * point_step].view(dtype)
    else:  # padded rows (organised cloud): drop each row's padding in one vectorised copy
        packed = np.ascontiguousarray(data[: row_step * height].reshape(height, row_step)[:, : width * point_step])
        rows = packed.reshape(-1).view(dtype)
    xyz = np.empty((n, 3), dtype=np.float32)
    xyz[:, 0], xyz[:, 1], xyz[:, 2] = rows["x"], rows["y"], rows["z"]
    intensity = rows["intensity"].astype(np.float32) if "intensity" in names else np.zeros(0, np.float32)
    ring = rows["ring"].astype(np.uint16) if "ring" in names else np.zeros(0, np.uint16)
    return PointCloud(stamp_ns=stamp_to_ns(msg.header.stamp), frame_id=str(msg.header.frame_id),
                      points_in_lidar=xyz, intensity=intensity, ring=ring)


def read_image(msg, expect_mono: bool = False) -> CameraImage:
    """sensor_msgs/Image -> CameraImage: RGB (H, W, 3) uint8, or (H, W) uint8 for labels.

    Supported encodings: rgb8, bgr8, rgba8, bgra8, mono8 (mono8 only when ``expect_mono``, the
    semantic label topic). Raises ``MessageError`` on other encodings, zero or huge sizes, or a
    ``step``/``data`` mismatch.
    """
    encoding = str(msg.encoding).lower()
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if encoding not in IMAGE_CHANNELS or (expect_mono != (encoding == "mono8")):
        wanted = "mono8" if expect_mono else "rgb8/bgr8/rgba8/bgra8"
        raise MessageError("image_bad_encoding", f"Image encoding '{msg.encoding}' not supported here (want {wanted})")
    if height <= 0 or width <= 0:
        raise MessageError("image_empty", f"Image is {width}x{height}")
    if height > MAX_IMAGE_SIDE_PX or width > MAX_IMAGE_SIDE_PX:
        raise MessageError("image_too_large", f"Image is {width}x{height} (limit {MAX_IMAGE_SIDE_PX} px a side)")
    channels = IMAGE_CHANNELS[encoding]
    if step < width * channels:
        raise MessageError("image_bad_step", f"Image step {step} < width {width} x {channels} channels")
    data = _as_bytes_array(msg.data)
    if data.size < step * height:
        raise MessageError("image_bad_step", f"Image data has {data.size} bytes, expected step x height = {step * height}")
    rows = data[: step * height].reshape(height, step)[:, : width * channels]
    pixels = rows.reshape(height, width, channels) if channels > 1 else rows.reshape(height, width)
    if encoding in ("bgr8", "bgra8"):
        pixels = pixels[:, :, 2::-1]
    elif encoding == "rgba8":
        pixels = pixels[:, :, :3]
    return CameraImage(stamp_ns=stamp_to_ns(msg.header.stamp), frame_id=str(msg.header.frame_id),
                       pixels=np.ascontiguousarray(pixels))


def read_camera_info(msg) -> CameraIntrinsics:
    """sensor_msgs/CameraInfo -> CameraIntrinsics. Raises on zero/NaN focal lengths or size."""
    K = np.asarray(msg.k, dtype=np.float64).reshape(-1)
    if K.size != 9:
        raise MessageError("camera_info_bad_intrinsics", f"CameraInfo K has {K.size} values, expected 9")
    K = K.reshape(3, 3)
    width, height = int(msg.width), int(msg.height)
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 or K[2, 2] != 1.0:
        raise MessageError("camera_info_bad_intrinsics", f"CameraInfo K is not a valid pinhole matrix: {K.ravel().tolist()}")
    if width <= 0 or height <= 0:
        raise MessageError("camera_info_bad_size", f"CameraInfo size is {width}x{height}")
    return CameraIntrinsics(width=width, height=height, K=K, frame_id=str(msg.header.frame_id))


class DropCounts(int):
    """How many objects a tracks reader dropped (the int value), and why.

    ``details`` maps a problem code to a count: codes of dropped objects (``tracks_nonfinite_pose``,
    ``tracks_duplicate_id``, ``tracks_foreign_frame``, ``tracks_too_many``) and of objects kept
    but worth reporting (``tracks_unknown_class``, ``tracks_quaternion_not_normalised``).
    ``unknown_classes`` holds the class names that mapped to ``unknown``.
    """

    details: dict[str, int]
    unknown_classes: set[str]

    def __new__(cls, details: dict[str, int] | None = None, unknown_classes: set[str] | None = None):
        details = {k: v for k, v in (details or {}).items() if v}
        obj = super().__new__(cls, sum(v for k, v in details.items() if k in DROP_CODES))
        obj.details = details
        obj.unknown_classes = set(unknown_classes or ())
        return obj


#: ``DropCounts`` codes that mean the object was dropped.
DROP_CODES = ("tracks_nonfinite_pose", "tracks_duplicate_id", "tracks_foreign_frame", "tracks_too_many")
#: A quaternion whose norm is further than this from 1 is reported (and normalised).
QUATERNION_NORM_TOLERANCE = 1e-3


def quaternion_is_normalised(q) -> bool:
    """True when ``q`` (x, y, z, w attributes) has unit norm within ``QUATERNION_NORM_TOLERANCE``
    (non-finite or zero quaternions are reported elsewhere, as non-finite poses)."""
    n = float(np.sqrt(float(q.x) ** 2 + float(q.y) ** 2 + float(q.z) ** 2 + float(q.w) ** 2))
    return not np.isfinite(n) or n < 1e-9 or abs(n - 1.0) <= QUATERNION_NORM_TOLERANCE


_CLASS_CACHE: dict[str, tuple[int, bool]] = {}


def _class_of(name: str, unknown: set[str]) -> int:
    """Class id of ``name``; names that are not a known class (nor 'unknown') go into ``unknown``."""
    name = str(name)
    hit = _CLASS_CACHE.get(name)
    if hit is None:
        cid = class_id_from_name(name)
        key = name.strip().lower()
        hit = (cid, cid == CLASS_ID["unknown"] and CLASS_SYNONYMS.get(key, key) != "unknown")
        if len(_CLASS_CACHE) < 1024:  # bounded: hostile publishers may send endless new names
            _CLASS_CACHE[name] = hit
    if hit[1]:
        unknown.add(name)
    return hit[0]


def _capped(objects, counts: dict[str, int]) -> list:
    """At most ``MAX_TRACKED_OBJECTS`` of ``objects`` (the first ones); the rest are counted."""
    objects = list(objects)
    if len(objects) > MAX_TRACKED_OBJECTS:
        counts["tracks_too_many"] = len(objects) - MAX_TRACKED_OBJECTS
        objects = objects[:MAX_TRACKED_OBJECTS]
    return objects


def _finalise_tracks(stamp_ns, frame_id, ids, classes, poses, extents, velocities,
                     counts: dict[str, int] | None = None, unknown: set[str] | None = None,
                     details: TrackDetails | None = None) -> tuple[TrackedObjects, DropCounts]:
    """Arrays from per-object lists; drops non-finite poses and duplicate ids (first kept).

    Returns the tracks and the ``DropCounts`` (``counts`` carries what the caller already counted).
    """
    counts = dict(counts or {})
    if not ids:
        return TrackedObjects.empty(stamp_ns, frame_id), DropCounts(counts, unknown)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 4)  # x, y, z, yaw
    extents = np.asarray(extents, dtype=np.float64).reshape(-1, 3)
    velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
    ids = np.asarray(ids, dtype=np.int64)
    finite = np.all(np.isfinite(poses), axis=1) & np.all(np.isfinite(extents), axis=1)
    counts["tracks_nonfinite_pose"] = int((~finite).sum())
    _, first = np.unique(ids[finite], return_index=True)
    unique_mask = np.zeros(len(ids), bool)
    unique_mask[np.nonzero(finite)[0][first]] = True
    counts["tracks_duplicate_id"] = int(finite.sum()) - len(first)
    keep = unique_mask
    dropped = DropCounts(counts, unknown)
    return TrackedObjects(
        stamp_ns=stamp_ns, frame_id=frame_id, track_ids=ids[keep],
        class_ids=np.asarray(classes, dtype=np.int64)[keep],
        xy_m=poses[keep, :2], z_m=poses[keep, 2], yaw_rad=poses[keep, 3],
        extent_m=np.abs(extents[keep]), velocity_mps=velocities[keep],
        details=details.take(keep) if details is not None else None,
    ), dropped


def _pose_xyzyaw(pose) -> list[float]:
    p, q = pose.position, pose.orientation
    return [float(p.x), float(p.y), float(p.z), yaw_from_quaternion(q.x, q.y, q.z, q.w)]


MARKER_DELETE = 2
MARKER_DELETEALL = 3


def read_tracks_marker_array(msg) -> tuple[TrackedObjects, DropCounts]:
    """visualization_msgs/MarkerArray used as tracks (id = track id, ns = class, pose, scale = box).

    All markers must share one stamp and frame (the first marker's are used; others with a
    different frame are dropped and counted). DELETE/DELETEALL markers are ignored. An empty
    array gives empty tracks with stamp 0. Returns (tracks, dropped_count).
    """
    counts: dict[str, int] = {}
    markers = _capped((m for m in msg.markers if int(m.action) not in (MARKER_DELETE, MARKER_DELETEALL)), counts)
    if not markers:
        return TrackedObjects.empty(0, ""), DropCounts(counts)
    frame_id = str(markers[0].header.frame_id)
    stamp_ns = stamp_to_ns(markers[0].header.stamp)
    ids, classes, poses, extents, velocities = [], [], [], [], []
    unknown: set[str] = set()
    foreign = odd_q = 0
    for m in markers:
        if str(m.header.frame_id) != frame_id:
            foreign += 1
            continue
        ids.append(int(m.id))
        classes.append(_class_of(m.ns, unknown))
        poses.append(_pose_xyzyaw(m.pose))
        odd_q += not quaternion_is_normalised(m.pose.orientation)
        extents.append([float(m.scale.x), float(m.scale.y), float(m.scale.z)])
        velocities.append([np.nan, np.nan])
    counts.update(tracks_foreign_frame=foreign, tracks_quaternion_not_normalised=odd_q)
    counts["tracks_unknown_class"] = sum(c == CLASS_ID["unknown"] for c in classes) if unknown else 0
    return _finalise_tracks(stamp_ns, frame_id, ids, classes, poses, extents, velocities, counts, unknown)


def read_tracks_autoware(msg) -> tuple[TrackedObjects, DropCounts]:
    """autoware_perception_msgs/TrackedObjects -> TrackedObjects (UUIDs hashed to stable ints)."""
    ids, classes, poses, extents, velocities = [], [], [], [], []
    counts: dict[str, int] = {}
    unknown: set[str] = set()
    odd_q = 0
    uuids, existence, labels, shape_types, footprints, quats, twists = [], [], [], [], [], [], []
    for obj in _capped(msg.objects, counts):
        uuid = np.asarray(obj.object_id.uuid, dtype=np.uint8).reshape(-1)
        uuids.append(np.resize(uuid, 16) if uuid.size != 16 else uuid)
        ids.append(stable_track_id(bytes(uuid)))
        existence.append(float(obj.existence_probability))
        labels.append(tuple((int(c.label), float(c.probability)) for c in obj.classification))
        shape_types.append(int(obj.shape.type))
        footprints.append(np.array([[float(p.x), float(p.y), float(p.z)] for p in obj.shape.footprint.points],
                                   dtype=np.float32).reshape(-1, 3))
        q = obj.kinematics.pose_with_covariance.pose.orientation
        quats.append([float(q.x), float(q.y), float(q.z), float(q.w)])
        t = obj.kinematics.twist_with_covariance.twist
        twists.append([float(t.linear.x), float(t.linear.y), float(t.linear.z),
                       float(t.angular.x), float(t.angular.y), float(t.angular.z)])
        best = max(obj.classification, key=lambda c: float(c.probability), default=None)
        if best is not None and int(best.label) not in AUTOWARE_LABELS:
            unknown.add(f"label {int(best.label)}")
        classes.append(class_id_from_name(AUTOWARE_LABELS.get(int(best.label), "unknown")) if best else CLASS_ID["unknown"])
        kin = obj.kinematics
        xyzyaw = _pose_xyzyaw(kin.pose_with_covariance.pose)
        odd_q += not quaternion_is_normalised(kin.pose_with_covariance.pose.orientation)
        poses.append(xyzyaw)
        d = obj.shape.dimensions
        extents.append([float(d.x), float(d.y), float(d.z)])
        tw = kin.twist_with_covariance.twist.linear  # in the object's frame
        c, s = np.cos(xyzyaw[3]), np.sin(xyzyaw[3])
        velocities.append([c * tw.x - s * tw.y, s * tw.x + c * tw.y])
    counts["tracks_quaternion_not_normalised"] = odd_q
    counts["tracks_unknown_class"] = sum(c == CLASS_ID["unknown"] for c in classes) if unknown else 0
    details = TrackDetails(
        uuid=np.array(uuids, dtype=np.uint8).reshape(-1, 16), existence_probability=np.array(existence, np.float32),
        classification=tuple(labels), shape_type=np.array(shape_types, np.uint8), footprint=tuple(footprints),
        orientation_xyzw=np.array(quats, np.float64).reshape(-1, 4), twist=np.array(twists, np.float64).reshape(-1, 6))
    return _finalise_tracks(stamp_to_ns(msg.header.stamp), str(msg.header.frame_id), ids, classes, poses, extents,
                            velocities, counts, unknown, details if ids else None)


def read_tracks_detection3d(msg) -> tuple[TrackedObjects, DropCounts]:
    """vision_msgs/Detection3DArray -> TrackedObjects (``id`` string -> int; best hypothesis class)."""
    ids, classes, poses, extents, velocities = [], [], [], [], []
    counts: dict[str, int] = {}
    unknown: set[str] = set()
    odd_q = 0
    for i, det in enumerate(_capped(msg.detections, counts)):
        raw_id = str(det.id)
        ids.append(int(raw_id) if raw_id.isdigit() and len(raw_id) < 19 else stable_track_id(raw_id or f"index-{i}"))
        best = max(det.results, key=lambda r: float(r.hypothesis.score), default=None)
        classes.append(_class_of(best.hypothesis.class_id, unknown) if best else CLASS_ID["unknown"])
        poses.append(_pose_xyzyaw(det.bbox.center))
        odd_q += not quaternion_is_normalised(det.bbox.center.orientation)
        s = det.bbox.size
        extents.append([float(s.x), float(s.y), float(s.z)])
        velocities.append([np.nan, np.nan])
    counts["tracks_quaternion_not_normalised"] = odd_q
    counts["tracks_unknown_class"] = sum(c == CLASS_ID["unknown"] for c in classes) if unknown else 0
    return _finalise_tracks(stamp_to_ns(msg.header.stamp), str(msg.header.frame_id), ids, classes, poses, extents,
                            velocities, counts, unknown)


#: Tracked-objects adapters by ROS type name.
TRACK_READERS = {
    "visualization_msgs/msg/MarkerArray": read_tracks_marker_array,
    "autoware_perception_msgs/msg/TrackedObjects": read_tracks_autoware,
    "vision_msgs/msg/Detection3DArray": read_tracks_detection3d,
}


def read_odometry(msg) -> EgoPose:
    """nav_msgs/Odometry -> EgoPose. Raises on non-finite pose or a zero quaternion."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
    xy = np.array([float(p.x), float(p.y)])
    if not (np.all(np.isfinite(xy)) and np.isfinite(yaw) and np.isfinite(float(p.z))):
        raise MessageError("odometry_not_finite", "Odometry pose has NaN/Inf or a zero quaternion")
    tw = msg.twist.twist
    speed = float(tw.linear.x) if np.isfinite(float(tw.linear.x)) else 0.0
    yaw_rate = float(tw.angular.z) if np.isfinite(float(tw.angular.z)) else 0.0
    return EgoPose(stamp_ns=stamp_to_ns(msg.header.stamp), frame_id=str(msg.header.frame_id),
                   child_frame_id=str(msg.child_frame_id), xy_m=xy, z_m=float(p.z), yaw_rad=yaw,
                   speed_mps=speed, yaw_rate_radps=yaw_rate)


def read_tracks(msg) -> TrackedObjects:
    """Any supported tracked-objects message -> TrackedObjects, chosen by its fields.

    Objects with non-finite poses and duplicate ids are dropped; use the typed readers to
    learn how many.
    """
    if hasattr(msg, "markers"):
        return read_tracks_marker_array(msg)[0]
    if hasattr(msg, "objects"):
        return read_tracks_autoware(msg)[0]
    if hasattr(msg, "detections"):
        return read_tracks_detection3d(msg)[0]
    raise MessageError("tracks_unknown_type", f"{type(msg).__name__} is not a supported tracked-objects message")
