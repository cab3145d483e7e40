"""A copy of a rosbag2 recording with some topics renamed, byte for byte (importable: pythonpath = test)."""

from __future__ import annotations

from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer

from crossmodal_ros.data.rosbags_messages import jazzy_typestore


def write_renamed_bag(src: Path, dst: Path, renames: dict[str, str]) -> Path:
    """``dst`` (MCAP): every message of ``src``, topic ``old`` written as ``renames[old]``."""
    ts = jazzy_typestore()
    with AnyReader([Path(src)]) as reader, Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {c.id: writer.add_connection(renames.get(c.topic, c.topic), c.msgtype, typestore=ts)
                 for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            writer.write(conns[conn.id], t_ns, bytes(raw))
    return dst
