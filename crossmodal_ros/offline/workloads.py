"""Scaled benchmark workloads built from recorded messages (attribute-access message objects,
e.g. from ``rosbags``): denser clouds and more tracked agents than a recording has. Used by
``crossmodal-bench`` (offline) and ``ros/bench_dds`` (over DDS)."""

from __future__ import annotations

import dataclasses

import numpy as np


def densify_cloud(msg, target_points: int, seed: int = 0):
    """A copy of a PointCloud2 (rosbags object) with ``target_points`` points: the cloud tiled,
    each extra copy jittered by 5 cm (x, y, z float32 at offsets 0/4/8)."""
    n = int(msg.width) * int(msg.height)
    step = int(msg.point_step)
    if target_points <= n or n == 0:
        return msg
    raw = np.asarray(msg.data, dtype=np.uint8).reshape(n, step)
    reps = -(-target_points // n)
    out = np.tile(raw, (reps, 1))[:target_points].copy()
    fields = {f.name: f for f in msg.fields}
    if all(k in fields and fields[k].datatype == 7 for k in "xyz") and not msg.is_bigendian:
        rng = np.random.default_rng(seed)
        for k in "xyz":
            off = fields[k].offset
            col = out[n:, off:off + 4].copy().view(np.float32)[:, 0]
            col += rng.normal(0.0, 0.05, col.shape).astype(np.float32)
            out[n:, off:off + 4] = col.astype(np.float32).view(np.uint8).reshape(-1, 4)
    return dataclasses.replace(msg, height=1, width=target_points, row_step=target_points * step,
                               data=out.reshape(-1))


def replica_offsets(copies: int) -> list[tuple[float, float]]:
    """(dx, dy) metres for copy c of the tracks: copy 0 is the original, the others on a grid of
    8 m x 3.5 m cells around it (stable per copy so every replica is a consistent track)."""
    offsets = [(0.0, 0.0)]
    ring = 1
    while len(offsets) < copies:
        for ix in range(-ring, ring + 1):
            for iy in range(-ring, ring + 1):
                if max(abs(ix), abs(iy)) == ring and len(offsets) < copies:
                    offsets.append((8.0 * ix, 3.5 * iy))
        ring += 1
    return offsets


def replicate_tracks(msg, agents: int):
    """A MarkerArray (rosbags object) with ``agents`` markers: the original objects and jittered
    copies (ids + 100000 x copy, fixed offset per copy), cut to ``agents``."""
    src = [m for m in msg.markers]
    if not src:
        return msg
    copies = -(-agents // len(src))
    out = []
    for c, (dx, dy) in enumerate(replica_offsets(copies)):
        for m in src:
            if len(out) >= agents:
                break
            if c == 0:
                out.append(m)
                continue
            p = m.pose.position
            pose = dataclasses.replace(m.pose, position=dataclasses.replace(p, x=p.x + dx, y=p.y + dy))
            out.append(dataclasses.replace(m, id=int(m.id) + 100000 * c, pose=pose))
    return dataclasses.replace(msg, markers=out)
