"""Core results -> rclpy messages (markers, diagnostics, branch). The only place these are built."""

from __future__ import annotations

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from crossmodal_ros.core.diagnostics import Status
from crossmodal_ros.core.markers import LineStrip


def time_msg(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000))


def duration_msg(seconds: float) -> Duration:
    ns = int(round(seconds * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def marker_array(strips: list[LineStrip], stamp_ns: int, frame_id: str, lifetime_s: float, width_m: float) -> MarkerArray:
    """DELETEALL first, then one LINE_STRIP per strip, stamped with the tracks' stamp."""
    stamp = time_msg(stamp_ns)
    out = MarkerArray()
    clear = Marker()
    clear.header.stamp, clear.header.frame_id = stamp, frame_id
    clear.action = Marker.DELETEALL
    out.markers.append(clear)
    lifetime = duration_msg(lifetime_s)
    for s in strips:
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frame_id
        m.ns, m.id = s.ns, s.marker_id
        m.type, m.action = Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = float(width_m)
        m.color = ColorRGBA(r=s.rgba[0], g=s.rgba[1], b=s.rgba[2], a=s.rgba[3])
        m.lifetime = lifetime
        m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in s.points_xyz_m]
        out.markers.append(m)
    return out


def diagnostic_array(statuses: list[Status], stamp_ns: int, hardware_id: str) -> DiagnosticArray:
    out = DiagnosticArray()
    out.header.stamp = time_msg(stamp_ns)
    for s in statuses:
        out.status.append(DiagnosticStatus(
            level=bytes([s.level]), name=s.name, message=s.message, hardware_id=hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in s.values.items()],
        ))
    return out
