"""A recording's lane graph (the simulator's ``lane_graph.json`` sidecar), read-only, numpy.

Format (version 1, written by ``sim.lane_graph``; odom frame, metres)::

    {"version": 1, "frame_id": "odom",
     "lanes": [{"id", "points_m": [[x, y], ...], "successors": [ids], "speed_limit_mps"}],
     "walk_paths": [{"id", "kind": "crosswalk" | "walkway", "points_m", "successors"}]}

Lanes and walk paths are directed polylines; successors continue them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crossmodal_ros.core.geometry import transform_points_2d

LANE_GRAPH_VERSION = 1


@dataclass(frozen=True)
class GraphPath:
    """One directed polyline: ``points_m`` (P, 2), ``successors`` ids in the same network."""

    id: int
    points_m: np.ndarray
    successors: tuple[int, ...]
    kind: str = "lane"


@dataclass(frozen=True)
class LaneGraph:
    """``lanes`` and ``walk_paths`` by id, in ``frame_id``."""

    frame_id: str
    lanes: dict[int, GraphPath]
    walk_paths: dict[int, GraphPath]

    @staticmethod
    def from_dict(data: dict) -> LaneGraph:
        if int(data.get("version", -1)) != LANE_GRAPH_VERSION:
            raise ValueError(f"lane graph version {data.get('version')} != {LANE_GRAPH_VERSION}")

        def paths(items, kind_default):
            out = {}
            for item in items:
                pts = np.asarray(item["points_m"], dtype=np.float64).reshape(-1, 2)
                if len(pts) >= 2:
                    out[int(item["id"])] = GraphPath(int(item["id"]), pts, tuple(int(s) for s in item["successors"]),
                                                     str(item.get("kind", kind_default)))
            return out

        return LaneGraph(str(data.get("frame_id", "odom")), paths(data.get("lanes", []), "lane"),
                         paths(data.get("walk_paths", []), "walkway"))

    @staticmethod
    def load(path: str | Path) -> LaneGraph:
        return LaneGraph.from_dict(json.loads(Path(path).read_text()))

    def transformed(self, T_to_from_graph: np.ndarray, frame_id: str) -> LaneGraph:
        """The same graph with every point moved by the 3x3 SE(2) ``T_to_from_graph``."""

        def move(paths):
            return {i: GraphPath(p.id, transform_points_2d(T_to_from_graph, p.points_m), p.successors, p.kind)
                    for i, p in paths.items()}

        return LaneGraph(frame_id, move(self.lanes), move(self.walk_paths))
