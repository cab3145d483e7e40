"""The lane graph a scenario drives with, as the ``lane_graph.json`` sidecar of a recording.

Format (version 1, odom frame, metres)::

    {"version": 1, "frame_id": "odom",
     "lanes": [{"id": int, "points_m": [[x, y], ...], "successors": [ids], "speed_limit_mps": float}],
     "walk_paths": [{"id": int, "kind": "crosswalk" | "walkway", "points_m": [...], "successors": [ids]}]}

Lanes are directed centre lines (``id`` = index in ``World.lanes``; junction connectors are
lanes too, so a lane's successors across a junction are its connectors). Walk paths are
directed: every walkway or crosswalk edge of the (undirected) walk graph appears twice,
``id = 2 * edge`` along its stored direction and ``2 * edge + 1`` reversed; the successors of
a walk path are the walk paths leaving its end node, except its own reverse (unless the node
has no other edge). Points are every ``POINT_SPACING_M`` along the path plus its last point.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from crossmodal_ros.sim.world import World

LANE_GRAPH_VERSION = 1
POINT_SPACING_M = 1.0


def _points(xy_m: np.ndarray, s_m: np.ndarray) -> list[list[float]]:
    keep = np.unique(np.searchsorted(s_m, np.arange(0.0, float(s_m[-1]), POINT_SPACING_M)))
    keep = np.append(keep[keep < len(s_m) - 1], len(s_m) - 1)
    return [[round(float(x), 3), round(float(y), 3)] for x, y in xy_m[keep]]


def lane_graph(world: World) -> dict:
    """The ``lane_graph.json`` content of ``world`` (see the module docstring)."""
    lanes = [{"id": i, "points_m": _points(ln.path.xy_m, ln.path.s_m), "successors": [int(j) for j in ln.successors],
              "speed_limit_mps": float(ln.speed_limit_mps)} for i, ln in enumerate(world.lanes)]
    starts: dict[int, list[int]] = {}  # node -> directed walk paths starting there
    ends = {}
    for e, edge in enumerate(world.walk_edges):
        for d, (a, b) in enumerate(((edge.node_a, edge.node_b), (edge.node_b, edge.node_a))):
            starts.setdefault(a, []).append(2 * e + d)
            ends[2 * e + d] = b
    walk = []
    for e, edge in enumerate(world.walk_edges):
        kind = "crosswalk" if edge.kind == "crosswalk" else "walkway"
        for d in (0, 1):
            pid = 2 * e + d
            xy = edge.path.xy_m if d == 0 else edge.path.xy_m[::-1]
            s = edge.path.s_m if d == 0 else edge.path.s_m[-1] - edge.path.s_m[::-1]
            nxt = [q for q in starts.get(ends[pid], []) if q // 2 != e]
            if not nxt and not bool(world.walk_node_exit[ends[pid]]):
                nxt = [pid ^ 1]
            walk.append({"id": pid, "kind": kind, "points_m": _points(xy, s), "successors": nxt})
    return {"version": LANE_GRAPH_VERSION, "frame_id": "odom", "lanes": lanes, "walk_paths": walk}


def write_lane_graph(world: World, path: str | Path) -> Path:
    """Write ``lane_graph(world)`` as JSON to ``path``; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(lane_graph(world)))
    return path
