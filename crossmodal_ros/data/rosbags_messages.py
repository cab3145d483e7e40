"""Build ``rosbags`` message objects with every field defaulted (rosbags classes have no defaults)."""

from __future__ import annotations

import numpy as np
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

_BASE_DEFAULTS = {"string": "", "bool": False, "float32": 0.0, "float64": 0.0}
_NUMPY = {"bool": np.bool_, "byte": np.uint8, "char": np.uint8, "int8": np.int8, "uint8": np.uint8,
          "int16": np.int16, "uint16": np.uint16, "int32": np.int32, "uint32": np.uint32,
          "int64": np.int64, "uint64": np.uint64, "float32": np.float32, "float64": np.float64}
_TYPESTORE: Typestore | None = None


def jazzy_typestore() -> Typestore:
    """The ROS 2 Jazzy typestore, created once."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def jazzy_typestore_with(definitions: dict[str, str]) -> Typestore:
    """A new ROS 2 Jazzy typestore with extra message types registered (full type name, e.g.
    ``vision_msgs/msg/Detection3DArray`` -> its .msg text); the shared one stays unchanged."""
    from rosbags.typesys import get_types_from_msg

    ts = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for name, text in definitions.items():
        types.update(get_types_from_msg(text, name))
    ts.register(types)
    return ts


def _default(ts: Typestore, node) -> object:
    kind, detail = node
    kind = int(kind)
    if kind == 1:  # BASE
        name = detail[0]
        return _BASE_DEFAULTS.get(name, 0)
    if kind == 2:  # NAME
        return default_message(ts, detail)
    inner, size = detail
    if int(inner[0]) == 1 and inner[1][0] in _NUMPY:
        return np.zeros(size if kind == 3 else 0, dtype=_NUMPY[inner[1][0]])
    return [_default(ts, inner) for _ in range(size)] if kind == 3 else []


def default_message(ts: Typestore, msgtype: str, **fields):
    """An instance of ``msgtype`` with zero/empty defaults, then ``fields`` applied."""
    cls = ts.types[msgtype]
    values = {name: _default(ts, node) for name, node in ts.fielddefs[msgtype][1]}
    unknown = set(fields) - set(values)
    if unknown:
        raise KeyError(f"{msgtype} has no field(s) {sorted(unknown)}")
    values.update(fields)
    return cls(**values)


#: ``autoware_perception_msgs`` definitions (Autoware's current .msg files; the package itself is
#: not installable from the package index this project uses). Bounded sequences as in the
#: originals (their CDR is that of unbounded ones).
AUTOWARE_PERCEPTION_MSGS: dict[str, str] = {
    "autoware_perception_msgs/msg/ObjectClassification":
        "uint8 UNKNOWN=0\nuint8 CAR=1\nuint8 TRUCK=2\nuint8 BUS=3\nuint8 TRAILER=4\nuint8 MOTORCYCLE=5\n"
        "uint8 BICYCLE=6\nuint8 PEDESTRIAN=7\nuint8 ANIMAL=8\nuint8 HAZARD=9\nuint8 OVER_DRIVABLE=10\n"
        "uint8 UNDER_DRIVABLE=11\nuint8 label\nfloat32 probability",
    "autoware_perception_msgs/msg/Shape":
        "uint8 BOUNDING_BOX=0\nuint8 CYLINDER=1\nuint8 POLYGON=2\nuint8 type\ngeometry_msgs/Polygon footprint\n"
        "geometry_msgs/Vector3 dimensions",
    "autoware_perception_msgs/msg/TrackedObjectKinematics":
        "uint8 UNAVAILABLE=0\nuint8 SIGN_UNKNOWN=1\nuint8 AVAILABLE=2\n"
        "geometry_msgs/PoseWithCovariance pose_with_covariance\ngeometry_msgs/TwistWithCovariance twist_with_covariance\n"
        "geometry_msgs/AccelWithCovariance acceleration_with_covariance\nuint8 orientation_availability\nbool is_stationary",
    "autoware_perception_msgs/msg/TrackedObject":
        "unique_identifier_msgs/UUID object_id\nfloat32 existence_probability\n"
        "autoware_perception_msgs/ObjectClassification[] classification\n"
        "autoware_perception_msgs/TrackedObjectKinematics kinematics\nautoware_perception_msgs/Shape shape",
    "autoware_perception_msgs/msg/TrackedObjects":
        "std_msgs/Header header\nautoware_perception_msgs/TrackedObject[] objects",
    "autoware_perception_msgs/msg/PredictedPath":
        "geometry_msgs/Pose[<=100] path\nbuiltin_interfaces/Duration time_step\nfloat32 confidence",
    "autoware_perception_msgs/msg/PredictedObjectKinematics":
        "geometry_msgs/PoseWithCovariance initial_pose_with_covariance\n"
        "geometry_msgs/TwistWithCovariance initial_twist_with_covariance\n"
        "geometry_msgs/AccelWithCovariance initial_acceleration_with_covariance\n"
        "autoware_perception_msgs/PredictedPath[<=10] predicted_paths",
    "autoware_perception_msgs/msg/PredictedObject":
        "unique_identifier_msgs/UUID object_id\nfloat32 existence_probability\n"
        "autoware_perception_msgs/ObjectClassification[] classification\n"
        "autoware_perception_msgs/PredictedObjectKinematics kinematics\nautoware_perception_msgs/Shape shape",
    "autoware_perception_msgs/msg/PredictedObjects":
        "std_msgs/Header header\nautoware_perception_msgs/PredictedObject[] objects",
}
_AUTOWARE_TYPESTORE: Typestore | None = None


def autoware_typestore() -> Typestore:
    """A ROS 2 Jazzy typestore with ``AUTOWARE_PERCEPTION_MSGS`` registered, created once; bags
    written with it carry the definitions, so Foxglove and Autoware tools decode the topics."""
    global _AUTOWARE_TYPESTORE
    if _AUTOWARE_TYPESTORE is None:
        _AUTOWARE_TYPESTORE = jazzy_typestore_with(AUTOWARE_PERCEPTION_MSGS)
    return _AUTOWARE_TYPESTORE
