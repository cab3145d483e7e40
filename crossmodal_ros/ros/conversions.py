"""Core results -> rclpy messages (markers, diagnostics, branch). The only place these are built."""

from __future__ import annotations

import struct

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from crossmodal_ros.core.cdr import CdrWriter
from crossmodal_ros.core.diagnostics import Status
from crossmodal_ros.core.markers import LineStrip, TextLabel
from crossmodal_ros.core.stamps import NS_PER_S


def time_msg(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // NS_PER_S), nanosec=int(stamp_ns % NS_PER_S))


def duration_msg(seconds: float) -> Duration:
    ns = int(round(seconds * NS_PER_S))
    return Duration(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def marker_array(strips: list[LineStrip], stamp_ns: int, frame_id: str, lifetime_s: float, width_m: float,
                 labels: list[TextLabel] = ()) -> MarkerArray:
    """DELETEALL first, then one LINE_STRIP per strip (width ``width_m`` x its ``width_scale``),
    then one TEXT_VIEW_FACING per label, stamped with the tracks' stamp."""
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
        m.scale.x = float(width_m) * float(s.width_scale)
        m.color = ColorRGBA(r=s.rgba[0], g=s.rgba[1], b=s.rgba[2], a=s.rgba[3])
        m.lifetime = lifetime
        m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in s.points_xyz_m]
        out.markers.append(m)
    for t in labels:
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frame_id
        m.ns, m.id = t.ns, t.marker_id
        m.type, m.action = Marker.TEXT_VIEW_FACING, Marker.ADD
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in t.position_xyz_m)
        m.pose.orientation.w = 1.0
        m.scale.z = float(t.height_m)
        m.color = ColorRGBA(r=t.rgba[0], g=t.rgba[1], b=t.rgba[2], a=t.rgba[3])
        m.lifetime = lifetime
        m.text = t.text
        out.markers.append(m)
    return out


_LINE_STRIP, _ADD, _DELETEALL, _TEXT = Marker.LINE_STRIP, Marker.ADD, Marker.DELETEALL, Marker.TEXT_VIEW_FACING
_I_I = struct.Struct("<iI")
_3I = struct.Struct("<iii")
_POSE_SCALE = struct.Struct("<10d")
_COLOR_LIFE = struct.Struct("<4fiI")


def _marker_cdr(w: CdrWriter, sec: int, nanosec: int, frame: bytes, ns: bytes, marker_id: int, mtype: int,
                action: int, scale_x: float, rgba, lifetime: tuple[int, int], points: np.ndarray | None,
                position=(0.0, 0.0, 0.0), scale_z: float = 0.0, text: bytes = b"\x00") -> None:
    """One visualization_msgs/Marker (unrotated pose at ``position``, empty colors/texture/uv/mesh;
    ``text`` = UTF-8 + NUL)."""
    w.align(4)
    w.buf += _I_I.pack(sec, nanosec)
    w.string_bytes(frame)
    w.string_bytes(ns)
    w.align(4)
    w.buf += _3I.pack(marker_id, mtype, action)
    w.align(8)
    w.buf += _POSE_SCALE.pack(float(position[0]), float(position[1]), float(position[2]), 0.0, 0.0, 0.0, 1.0,
                              scale_x, 0.0, scale_z)
    w.buf += _COLOR_LIFE.pack(rgba[0], rgba[1], rgba[2], rgba[3], lifetime[0], lifetime[1])
    w.buf += b"\x00"  # frame_locked
    n = 0 if points is None else len(points)
    w.u32(n)
    if n:
        w.align(8)
        w.buf += np.ascontiguousarray(points, dtype="<f8").tobytes()
    w.u32(0)  # colors
    w.string_bytes(b"\x00")  # texture_resource
    w.align(4)
    w.buf += _I_I.pack(0, 0)  # texture.header.stamp
    w.string_bytes(b"\x00")  # texture.header.frame_id
    w.string_bytes(b"\x00")  # texture.format
    w.u32(0)  # texture.data
    w.u32(0)  # uv_coordinates
    w.string_bytes(text)
    w.string_bytes(b"\x00")  # mesh_resource
    w.string_bytes(b"\x00")  # mesh_file.filename
    w.u32(0)  # mesh_file.data
    w.buf += b"\x00"  # mesh_use_embedded_materials


#: After a marker's points (8-aligned: Point is 3 float64) everything up to the end of the
#: marker is constant: empty colors, texture_resource, texture (zero header, format, data),
#: uv_coordinates, text, mesh_resource, mesh_file, mesh_use_embedded_materials = false.
_EMPTY_STR = struct.pack("<I", 1) + b"\x00\x00\x00\x00"  # length 1, NUL, pad to 4
_MARKER_TAIL = (struct.pack("<I", 0) + struct.pack("<I", 1) + b"\x00\x00\x00\x00"
                + _I_I.pack(0, 0) + _EMPTY_STR + _EMPTY_STR + struct.pack("<I", 0) + struct.pack("<I", 0)
                + _EMPTY_STR + _EMPTY_STR + _EMPTY_STR + struct.pack("<I", 0) + b"\x00")
_BODY = struct.Struct("<10d4fiI?3xI")  # pose, scale, color, lifetime, frame_locked, pad, len(points)


def _cdr_string_padded(text: str) -> bytes:
    """A CDR string starting 4-aligned, padded so that what follows is 4-aligned."""
    encoded = text.encode() + b"\x00"
    out = struct.pack("<I", len(encoded)) + encoded
    return out + bytes(-len(out) % 4)


def marker_array_cdr(strips: list[LineStrip], stamp_ns: int, frame_id: str, lifetime_s: float, width_m: float,
                     labels: list[TextLabel] = ()) -> bytes:
    """The serialised (CDR) bytes of ``marker_array(...)``, built directly: what the node publishes
    (``Publisher.publish(bytes)``). Building rclpy Marker/Point objects and serialising them costs
    ~25 ms for 32 agents x 6 modes on the development VM; this takes about 1 ms. Decodes to the
    same message as ``rclpy.serialization.serialize_message(marker_array(...))`` (tested; only
    padding bytes may differ)."""
    stamp = time_msg(stamp_ns)
    sec, nanosec = int(stamp.sec), int(stamp.nanosec)
    life = duration_msg(lifetime_s)
    lifetime = (int(life.sec), int(life.nanosec))
    frame = frame_id.encode() + b"\x00"
    w = CdrWriter()
    w.u32(len(strips) + len(labels) + 1)
    _marker_cdr(w, sec, nanosec, frame, b"\x00", 0, 0, _DELETEALL, 0.0, (0.0, 0.0, 0.0, 0.0), (0, 0), None)
    buf = w.buf
    stamp_frame = _I_I.pack(sec, nanosec) + _cdr_string_padded(frame_id)
    heads: dict[str, bytes] = {}
    width = float(width_m)
    for s in strips:
        head = heads.get(s.ns)
        if head is None:
            head = heads[s.ns] = stamp_frame + _cdr_string_padded(s.ns)
        pad = -(len(buf) - 4) % 4
        if pad:
            buf += bytes(pad)
        buf += head
        buf += _3I.pack(int(s.marker_id), _LINE_STRIP, _ADD)
        pad = -(len(buf) - 4) % 8
        if pad:
            buf += bytes(pad)
        pts = s.points_xyz_m
        r = s.rgba
        buf += _BODY.pack(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, width * s.width_scale, 0.0, 0.0, r[0], r[1], r[2], r[3],
                          lifetime[0], lifetime[1], False, len(pts))
        if len(pts):
            buf += np.ascontiguousarray(pts, dtype="<f8").tobytes()
        buf += _MARKER_TAIL
    for t in labels:
        _marker_cdr(w, sec, nanosec, frame, t.ns.encode() + b"\x00", int(t.marker_id), _TEXT, _ADD, 0.0, t.rgba,
                    lifetime, None, position=t.position_xyz_m, scale_z=float(t.height_m),
                    text=t.text.encode() + b"\x00")
    return bytes(buf)


def diagnostic_array(statuses: list[Status], stamp_ns: int, hardware_id: str) -> DiagnosticArray:
    out = DiagnosticArray()
    out.header.stamp = time_msg(stamp_ns)
    for s in statuses:
        out.status.append(DiagnosticStatus(
            level=bytes([s.level]), name=s.name, message=s.message, hardware_id=hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in s.values.items()],
        ))
    return out


def image_msg(stamp_ns: int, frame_id: str, pixels_rgb: np.ndarray) -> Image:
    """sensor_msgs/Image rgb8 of an (H, W, 3) uint8 array."""
    h, w = pixels_rgb.shape[:2]
    msg = Image(height=int(h), width=int(w), encoding="rgb8", is_bigendian=0, step=int(w) * 3)
    msg.header.stamp, msg.header.frame_id = time_msg(stamp_ns), frame_id
    msg.data = np.ascontiguousarray(pixels_rgb, dtype=np.uint8).tobytes()
    return msg


def compressed_image_msg(stamp_ns: int, frame_id: str, jpeg: bytes) -> CompressedImage:
    """sensor_msgs/CompressedImage of JPEG bytes (format as image_transport's compressed plugin writes)."""
    msg = CompressedImage(format="rgb8; jpeg compressed bgr8")
    msg.header.stamp, msg.header.frame_id = time_msg(stamp_ns), frame_id
    msg.data = jpeg
    return msg
