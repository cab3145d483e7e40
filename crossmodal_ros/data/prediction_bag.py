"""Write the node's outputs (markers, branch, diagnostics, PredictedObjects) to a rosbag2 with ``rosbags``.

The bag's typestore registers ``autoware_perception_msgs`` from the .msg definitions
(``autoware_typestore``), so the MCAP carries their schemas and Foxglove / Autoware tools decode
``PredictedObjects`` without the package installed."""

from __future__ import annotations

from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer

from crossmodal_ros.core.diagnostics import Status
from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.markers import LineStrip, TextLabel
from crossmodal_ros.core.node_config import MarkersConfig
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.data.rosbags_messages import autoware_typestore, default_message

MARKERS_TOPIC = "/crossmodal_predictor/markers"
BRANCH_TOPIC = "/crossmodal_predictor/active_branch"
#: Where the bag holds PredictedObjects unless the writer is given another topic: the node's
#: ``~/predicted_objects`` (Autoware's own predictor publishes /perception/object_recognition/objects;
#: a bag replayed into a stack beside it must not collide with it).
PREDICTED_OBJECTS_TOPIC = "/crossmodal_predictor/predicted_objects"
PREDICTED_OBJECTS_TYPE = "autoware_perception_msgs/msg/PredictedObjects"
LINE_STRIP, TEXT_VIEW_FACING, ADD, DELETEALL = 4, 9, 0, 3


def _time(ts, stamp_ns: int):
    return default_message(ts, "builtin_interfaces/msg/Time", sec=stamp_ns // NS_PER_S, nanosec=stamp_ns % NS_PER_S)


class PredictionBagWriter:
    """One MCAP bag with ``/crossmodal_predictor/markers``, ``.../active_branch``, ``/diagnostics`` and
    the PredictedObjects topic (``objects_topic``)."""

    def __init__(self, path: Path, objects_topic: str = PREDICTED_OBJECTS_TOPIC):
        self.ts = autoware_typestore()
        self.writer = Writer(Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.conns = {
            "markers": self.writer.add_connection(MARKERS_TOPIC, "visualization_msgs/msg/MarkerArray", typestore=self.ts),
            "branch": self.writer.add_connection(BRANCH_TOPIC, "std_msgs/msg/String", typestore=self.ts),
            "diag": self.writer.add_connection(DIAGNOSTICS_TOPIC, "diagnostic_msgs/msg/DiagnosticArray", typestore=self.ts),
            "objects": self.writer.add_connection(objects_topic or PREDICTED_OBJECTS_TOPIC, PREDICTED_OBJECTS_TYPE,
                                                  typestore=self.ts),
        }
        self._last_branch: str | None = None

    def _write(self, key: str, stamp_ns: int, msg) -> None:
        conn = self.conns[key]
        self.writer.write(conn, stamp_ns, self.ts.serialize_cdr(msg, conn.msgtype))

    def write_cycle(self, stamp_ns: int, frame_id: str, strips: list[LineStrip], cfg: MarkersConfig, branch: str,
                    statuses: list[Status], predicted_objects_cdr: bytes | None = None,
                    labels: tuple[TextLabel, ...] | list[TextLabel] = ()) -> None:
        """One cycle's outputs; ``predicted_objects_cdr`` = ``core.predicted_objects.predicted_objects_cdr``
        bytes, written as they are (the node publishes the same bytes)."""
        ts = self.ts
        header = default_message(ts, "std_msgs/msg/Header", stamp=_time(ts, stamp_ns), frame_id=frame_id)
        life_ns = int(round(cfg.lifetime_s * NS_PER_S))
        lifetime = default_message(ts, "builtin_interfaces/msg/Duration", sec=life_ns // NS_PER_S,
                                   nanosec=life_ns % NS_PER_S)
        markers = [default_message(ts, "visualization_msgs/msg/Marker", header=header, action=DELETEALL)]
        for s in strips:
            pose = default_message(ts, "geometry_msgs/msg/Pose")
            pose.orientation.w = 1.0
            markers.append(default_message(
                ts, "visualization_msgs/msg/Marker", header=header, ns=s.ns, id=s.marker_id, type=LINE_STRIP,
                action=ADD, pose=pose,
                scale=default_message(ts, "geometry_msgs/msg/Vector3", x=float(cfg.line_width_m) * float(s.width_scale)),
                color=default_message(ts, "std_msgs/msg/ColorRGBA", r=s.rgba[0], g=s.rgba[1], b=s.rgba[2], a=s.rgba[3]),
                lifetime=lifetime,
                points=[default_message(ts, "geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2]))
                        for p in s.points_xyz_m],
            ))
        for t in labels:
            pose = default_message(ts, "geometry_msgs/msg/Pose")
            pose.position.x, pose.position.y, pose.position.z = (float(v) for v in t.position_xyz_m)
            pose.orientation.w = 1.0
            markers.append(default_message(
                ts, "visualization_msgs/msg/Marker", header=header, ns=t.ns, id=t.marker_id, type=TEXT_VIEW_FACING,
                action=ADD, pose=pose, scale=default_message(ts, "geometry_msgs/msg/Vector3", z=float(t.height_m)),
                color=default_message(ts, "std_msgs/msg/ColorRGBA", r=t.rgba[0], g=t.rgba[1], b=t.rgba[2], a=t.rgba[3]),
                lifetime=lifetime, text=t.text))
        self._write("markers", stamp_ns, default_message(ts, "visualization_msgs/msg/MarkerArray", markers=markers))
        if predicted_objects_cdr is not None:
            self.writer.write(self.conns["objects"], stamp_ns, predicted_objects_cdr)
        if branch != self._last_branch:
            self._write("branch", stamp_ns, default_message(ts, "std_msgs/msg/String", data=branch))
            self._last_branch = branch
        self._write("diag", stamp_ns, default_message(
            ts, "diagnostic_msgs/msg/DiagnosticArray", header=header,
            status=[default_message(ts, "diagnostic_msgs/msg/DiagnosticStatus", level=s.level, name=s.name,
                                    message=s.message, hardware_id="crossmodal_predictor",
                                    values=[default_message(ts, "diagnostic_msgs/msg/KeyValue", key=k, value=v)
                                            for k, v in s.values.items()])
                    for s in statuses]))

    def close(self) -> None:
        self.writer.close()
