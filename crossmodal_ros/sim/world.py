"""Procedural static world: road layouts, lane graph, walkways, ground raster and static boxes.

Everything is in the ``odom`` frame (metres, z up, ground at z = 0). Traffic is right-hand.
Layouts (``LAYOUTS``): ``straight`` and ``curved`` roads with mid-block crosswalks,
``four_way`` and ``t_junction`` intersections with crosswalks on every arm and stop lines on
the minor arms. The ground raster holds a Cityscapes label per cell (road, sidewalk, terrain)
and an RGB colour with lane markings and zebra stripes; ``walkable`` marks sidewalks and
crosswalks (where pedestrians may be).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.paths import Path, bezier

LAYOUTS: tuple[str, ...] = ("straight", "curved", "four_way", "t_junction")
LANE_WIDTH_M = 3.5
SIDEWALK_WIDTH_M = 3.0
RASTER_RES_M = 0.2
ARM_LENGTH_M = 190.0

ROAD = CITYSCAPES_TRAIN_IDS["road"]
SIDEWALK = CITYSCAPES_TRAIN_IDS["sidewalk"]
TERRAIN = CITYSCAPES_TRAIN_IDS["terrain"]
BUILDING = CITYSCAPES_TRAIN_IDS["building"]
WALL = CITYSCAPES_TRAIN_IDS["wall"]
POLE = CITYSCAPES_TRAIN_IDS["pole"]
VEGETATION = CITYSCAPES_TRAIN_IDS["vegetation"]
CAR = CITYSCAPES_TRAIN_IDS["car"]

ROAD_RGB = (72, 72, 78)
SIDEWALK_RGB = (158, 152, 146)
TERRAIN_RGB = (86, 118, 64)
MARKING_RGB = (232, 232, 228)
CENTRE_RGB = (222, 188, 64)


@dataclass
class Lane:
    """A directed lane centre line (``kind`` ``lane`` or ``connector`` inside a junction).

    ``successors`` are lane indices; a lane without successors leaves the world.
    ``stop_at_end``: a stop line at the end (vehicles halt, then gap-accept).
    ``spawn``: starts at the world boundary (new vehicles enter here).
    ``adjacent``: parallel lanes of the same road and direction (lane-change targets).
    """

    path: Path
    kind: str
    speed_limit_mps: float
    successors: list[int] = field(default_factory=list)
    stop_at_end: bool = False
    spawn: bool = False
    arm: int = -1
    turn: str = "straight"
    adjacent: list[int] = field(default_factory=list)


@dataclass
class WalkEdge:
    """A walkway segment between two walk nodes: ``kind`` ``sidewalk`` or ``crosswalk``."""

    path: Path
    node_a: int
    node_b: int
    kind: str
    half_width_m: float


@dataclass
class Crosswalk:
    """Zebra crossing: ``corners_m`` (4, 2) polygon and ``centre_m`` (2,)."""

    corners_m: np.ndarray
    centre_m: np.ndarray


@dataclass
class GroundRaster:
    """Top-down raster: cell (row, col) covers x = x0 + col*res, y = y0 + row*res (m)."""

    label: np.ndarray  # (H, W) uint8 Cityscapes ids
    colour: np.ndarray  # (H, W, 3) uint8 RGB
    walkable: np.ndarray  # (H, W) bool
    origin_m: tuple[float, float]
    res_m: float

    def cells(self, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row, col indices (clipped) and an inside mask for (..., 2) points."""
        col = np.floor((xy_m[..., 0] - self.origin_m[0]) / self.res_m).astype(np.int64)
        row = np.floor((xy_m[..., 1] - self.origin_m[1]) / self.res_m).astype(np.int64)
        h, w = self.label.shape
        inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        return np.clip(row, 0, h - 1), np.clip(col, 0, w - 1), inside

    def label_at(self, xy_m: np.ndarray) -> np.ndarray:
        r, c, inside = self.cells(xy_m)
        return np.where(inside, self.label[r, c], TERRAIN).astype(np.uint8)

    def walkable_at(self, xy_m: np.ndarray) -> np.ndarray:
        r, c, inside = self.cells(xy_m)
        return inside & self.walkable[r, c]

    def to_px(self, xy_m: np.ndarray) -> np.ndarray:
        """Float pixel coordinates (col, row) for cv2 drawing."""
        return np.stack([(xy_m[..., 0] - self.origin_m[0]) / self.res_m,
                         (xy_m[..., 1] - self.origin_m[1]) / self.res_m], axis=-1)


@dataclass
class World:
    """Static world of one scenario."""

    layout: str
    lanes_per_direction: int
    lanes: list[Lane]
    walk_edges: list[WalkEdge]
    walk_node_edges: list[list[int]]
    walk_node_exit: np.ndarray  # (N,) bool: node at the world boundary
    crosswalks: list[Crosswalk]
    junction_centre_m: np.ndarray | None
    junction_half_m: float
    raster: GroundRaster
    static_boxes: BoxSet


# ---------------------------------------------------------------------------------------------
# layout construction


@dataclass
class _Road:
    centre: Path
    start_at_junction: bool  # the road starts at the junction box edge (an arm)
    arm: int = -1


def _curved_centreline(rng: np.random.Generator) -> np.ndarray:
    """A road of ~380 m with alternating constant-curvature bends."""
    pts = [np.array([0.0, 0.0])]
    heading = 0.0
    total = 0.0
    ds = 0.5
    while total < 380.0:
        seg_len = float(rng.uniform(30.0, 70.0))
        if rng.random() < 0.75:
            radius = float(rng.uniform(35.0, 90.0))
            k = (1 if rng.random() < 0.5 else -1) / radius
        else:
            k = 0.0
        for _ in range(int(seg_len / ds)):
            heading += k * ds
            heading = float(np.clip(heading, -1.2, 1.2))
            pts.append(pts[-1] + ds * np.array([np.cos(heading), np.sin(heading)]))
        total += seg_len
    arr = np.array(pts)
    return arr - arr.mean(axis=0)


def _roads_for_layout(layout: str, rng: np.random.Generator, half_box_m: float) -> list[_Road]:
    if layout == "straight":
        L = ARM_LENGTH_M
        return [_Road(Path.from_points([[-L, 0.0], [L, 0.0]]), False)]
    if layout == "curved":
        return [_Road(Path.from_points(_curved_centreline(rng)), False)]
    angles = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi) if layout == "four_way" else (0.0, 0.5 * np.pi, np.pi)
    roads = []
    for a_idx, ang in enumerate(angles):
        d = np.array([np.cos(ang), np.sin(ang)])
        roads.append(_Road(Path.from_points([half_box_m * d, ARM_LENGTH_M * d]), True, arm=a_idx))
    return roads


def _dashes(path_pts: np.ndarray, on_m: float, off_m: float) -> list[np.ndarray]:
    p = Path.from_points(path_pts, spacing_m=0.5)
    out = []
    s = 0.0
    while s < p.length_m:
        idx = (p.s_m >= s) & (p.s_m <= min(s + on_m, p.length_m))
        if idx.sum() >= 2:
            out.append(p.xy_m[idx])
        s += on_m + off_m
    return out


def _band_polygon(path: Path, left_m: float, right_m: float) -> np.ndarray:
    """Polygon between lateral offsets ``right_m`` < ``left_m`` of ``path``."""
    return np.concatenate([path.offset(left_m), path.offset(right_m)[::-1]], axis=0)


CURB_RADIUS_M = 5.0


#: Share of the verge slots that hold a parked car (the rest: trees, then poles); more with
#: ``build_world(parked_share=PARKED_SHARE_TRACKED)``, the worlds whose parked cars are tracked.
PARKED_SHARE = 0.35
PARKED_SHARE_TRACKED = 0.7
#: Width of the kerbside parking lane of ``build_world(parking_lane_m=...)``: real parked cars
#: stand here, beside the outer traffic lane (in the two Argoverse 2 logs the median stationary
#: vehicle is 2.6-4.0 m from a lane centre), not beyond the sidewalk.
PARKING_LANE_WIDTH_M = 2.2
#: A parked car's half length and half width (its box's footprint, metres).
PARKED_CAR_HALF_LENGTH_M = 2.3
PARKED_CAR_HALF_WIDTH_M = 0.95


def build_world(layout: str, rng: np.random.Generator, parked_share: float = PARKED_SHARE,
                parking_lane_m: float = 0.0) -> World:
    """Build the static world for ``layout`` from ``rng`` (deterministic); ``parked_share`` of the
    parking slots get a parked car. ``parking_lane_m`` > 0: every road has a parking lane that
    wide between its outer traffic lane and the kerb, and the parked cars stand in it (0: on the
    verge beyond the sidewalk, the corpus v2-v4 worlds)."""
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout {layout!r}; choose from {LAYOUTS}")
    n = int(rng.choice([1, 2], p=[0.4, 0.6]))
    hw = n * LANE_WIDTH_M + parking_lane_m  # the carriageway's half width, kerb to centreline
    junction = layout in ("four_way", "t_junction")
    J = hw + CURB_RADIUS_M if junction else 0.0
    roads = _roads_for_layout(layout, rng, J)
    speed_limit = float(rng.uniform(11.0, 14.0))
    lanes = _build_lanes(roads, layout, n, speed_limit, junction)
    walk = _WalkGraph(hw)
    if junction:
        _junction_walkways(walk, roads, J)
    else:
        _road_walkways(walk, roads[0].centre, rng)
    raster = _ground_raster(roads, walk.crosswalks, n, J, rng, parking_lane_m)
    boxes = _static_boxes(roads, raster, rng, hw, SIDEWALK_WIDTH_M, junction, parked_share, parking_lane_m,
                          walk.crosswalks)
    return World(
        layout=layout, lanes_per_direction=n, lanes=lanes, walk_edges=walk.edges,
        walk_node_edges=walk.node_edges(), walk_node_exit=np.array(walk.node_exit, bool),
        crosswalks=walk.crosswalks, junction_centre_m=np.zeros(2) if junction else None,
        junction_half_m=J, raster=raster, static_boxes=boxes,
    )


def _build_lanes(roads: list[_Road], layout: str, n: int, speed_limit: float, junction: bool) -> list[Lane]:
    """``n`` lanes per direction on every road (``adjacent`` linking parallel ones) and, at a
    junction, connectors from each inbound lane to the outbound lanes it may turn into (left
    turns from the leftmost lane, right turns from the rightmost), stop lines on the minor arms."""
    w = LANE_WIDTH_M
    lanes: list[Lane] = []
    inbound: dict[int, list[int]] = {}
    outbound: dict[int, list[int]] = {}
    for r in roads:
        first = len(lanes)
        for k in range(n):
            fwd = Path.from_points(r.centre.offset(-(k + 0.5) * w))
            bwd = Path.from_points(r.centre.offset((k + 0.5) * w)[::-1])
            if r.start_at_junction:
                outbound.setdefault(r.arm, []).append(len(lanes))
                lanes.append(Lane(fwd, "lane", speed_limit, arm=r.arm))
                inbound.setdefault(r.arm, []).append(len(lanes))
                lanes.append(Lane(bwd, "lane", speed_limit, spawn=True, arm=r.arm))
            else:
                lanes.append(Lane(fwd, "lane", speed_limit, spawn=True))
                lanes.append(Lane(bwd, "lane", speed_limit, spawn=True))
        for k in range(n - 1):  # lanes alternate fwd, bwd: lane k of a direction is first + 2k (+1)
            for d in (0, 1):
                a, b = first + 2 * k + d, first + 2 * (k + 1) + d
                lanes[a].adjacent.append(b)
                lanes[b].adjacent.append(a)
    if not junction:
        return lanes
    arms = sorted(inbound)
    minor_arms = {1, 3} if layout == "four_way" else {1}
    for a in arms:
        for b in arms:
            if a == b:
                continue
            turn_ang = float(wrap_angle(roads[b].centre.heading_rad[0] - (roads[a].centre.heading_rad[0] + np.pi)))
            turn = "straight" if abs(turn_ang) < 0.5 else ("left" if turn_ang > 0 else "right")
            pairs = [(k, k) for k in range(n)] if turn == "straight" else ([(0, 0)] if turn == "left" else [(n - 1, n - 1)])
            for ki, ko in pairs:
                li, lo = lanes[inbound[a][ki]], lanes[outbound[b][ko]]
                conn = bezier(li.path.xy_m[-1], li.path.heading_rad[-1], lo.path.xy_m[0], lo.path.heading_rad[0])
                lanes[inbound[a][ki]].successors.append(len(lanes))
                lanes.append(Lane(conn, "connector", speed_limit, successors=[outbound[b][ko]], arm=a, turn=turn))
        for li in inbound[a]:
            lanes[li].stop_at_end = a in minor_arms
    return lanes


class _WalkGraph:
    """Walk nodes (merged within 0.3 m), edges and crosswalks under construction."""

    def __init__(self, road_half_width_m: float):
        self.hw = road_half_width_m
        self.nodes: list[np.ndarray] = []
        self.node_exit: list[bool] = []
        self.edges: list[WalkEdge] = []
        self.crosswalks: list[Crosswalk] = []

    def node(self, p, is_exit=False) -> int:
        p = np.asarray(p, dtype=np.float64)
        for i, q in enumerate(self.nodes):
            if np.linalg.norm(q - p) < 0.3:
                return i
        self.nodes.append(p)
        self.node_exit.append(is_exit)
        return len(self.nodes) - 1

    def add_edge(self, pts, kind, half_w, exit_end=False) -> None:
        pts = np.asarray(pts, dtype=np.float64)
        path = Path.from_points(pts)
        if path.length_m > 0.5:
            self.edges.append(WalkEdge(path, self.node(pts[0]), self.node(pts[-1], exit_end), kind, half_w))

    def add_crosswalk(self, centre_path: Path, s_c: float) -> None:
        sw, hw = SIDEWALK_WIDTH_M, self.hw
        off = hw + sw / 2.0
        (p,), (h,) = centre_path.at([s_c])
        t = np.array([np.cos(h), np.sin(h)])
        nrm = np.array([-np.sin(h), np.cos(h)])
        half_len = sw / 2.0
        corners = np.array([p + half_len * t + hw * nrm, p - half_len * t + hw * nrm,
                            p - half_len * t - hw * nrm, p + half_len * t - hw * nrm])
        self.crosswalks.append(Crosswalk(corners, p.copy()))
        self.add_edge(np.array([p - off * nrm, p + off * nrm]), "crosswalk", sw / 2.0 - 0.6)

    def node_edges(self) -> list[list[int]]:
        out: list[list[int]] = [[] for _ in self.nodes]
        for i, e in enumerate(self.edges):
            out[e.node_a].append(i)
            out[e.node_b].append(i)
        return out


WALK_HALF_M = SIDEWALK_WIDTH_M / 2.0 - 0.55


def _junction_walkways(walk: _WalkGraph, roads: list[_Road], J: float) -> None:
    """A crosswalk on every arm, sidewalks along both sides of each arm and around the corners
    (an arc around the curb at a right angle)."""
    sw = SIDEWALK_WIDTH_M
    off = walk.hw + sw / 2.0
    for r in roads:
        walk.add_crosswalk(r.centre, sw / 2.0)
        cut = r.centre.s_m >= sw / 2.0
        for side in (-1.0, 1.0):
            pts = r.centre.offset(side * off)
            walk.add_edge(pts[cut], "sidewalk", WALK_HALF_M, exit_end=True)
            walk.add_edge(pts[~cut].tolist() + [pts[cut][0].tolist()], "sidewalk", WALK_HALF_M)
    for i, r in enumerate(roads):
        nxt = roads[(i + 1) % len(roads)]
        da = r.centre.xy_m[-1] / np.linalg.norm(r.centre.xy_m[-1])
        db = nxt.centre.xy_m[-1] / np.linalg.norm(nxt.centre.xy_m[-1])
        p_left = r.centre.offset(off)[0]
        p_right = nxt.centre.offset(-off)[0]
        if abs(float(np.dot(da, db))) < 0.1:  # 90 degree corner: arc around the curb
            C = J * da + J * db
            rho = CURB_RADIUS_M - sw / 2.0
            phi = np.linspace(0.5 * np.pi, 0.0, 12)
            arc = C[None] - rho * (np.cos(phi)[:, None] * da[None] + np.sin(phi)[:, None] * db[None])
            walk.add_edge(arc, "sidewalk", WALK_HALF_M)
        else:
            walk.add_edge(np.array([p_left, p_right]), "sidewalk", WALK_HALF_M)


def _road_walkways(walk: _WalkGraph, c: Path, rng: np.random.Generator) -> None:
    """Mid-block crosswalks every 40-70 m along a single road and sidewalks between them."""
    off = walk.hw + SIDEWALK_WIDTH_M / 2.0
    L = c.length_m
    s_cws = []
    s_next = float(rng.uniform(0.1, 0.2)) * L
    while s_next < 0.9 * L:
        s_cws.append(s_next)
        s_next += float(rng.uniform(40.0, 70.0))
    for s_c in s_cws:
        walk.add_crosswalk(c, s_c)
    for side in (-1.0, 1.0):
        pts_all = c.offset(side * off)
        marks = [0.0] + s_cws + [L]
        for j, (s0, s1) in enumerate(zip(marks[:-1], marks[1:])):
            sel = (c.s_m > s0 + 0.1) & (c.s_m < s1 - 0.1)
            q0 = c.offset(side * off)[np.argmin(np.abs(c.s_m - s0))]
            q1 = c.offset(side * off)[np.argmin(np.abs(c.s_m - s1))]
            pts = np.concatenate([[q0], pts_all[sel], [q1]])
            if j == 0:
                pts = pts[::-1]  # run towards the world edge so the exit node is the end
                walk.add_edge(pts, "sidewalk", WALK_HALF_M, exit_end=True)
            elif j == len(marks) - 2:
                walk.add_edge(pts, "sidewalk", WALK_HALF_M, exit_end=True)
            else:
                walk.add_edge(pts, "sidewalk", WALK_HALF_M)


def _ground_raster(roads: list[_Road], crosswalks: list[Crosswalk], n: int, J: float,
                   rng: np.random.Generator, parking_lane_m: float = 0.0) -> GroundRaster:
    """The labelled, coloured ground raster with its walkable mask."""
    hw, sw = n * LANE_WIDTH_M + parking_lane_m, SIDEWALK_WIDTH_M
    all_pts = np.concatenate([r.centre.xy_m for r in roads], axis=0)
    margin = 45.0
    x0, y0 = all_pts.min(axis=0) - margin
    x1, y1 = all_pts.max(axis=0) + margin
    H = int(np.ceil((y1 - y0) / RASTER_RES_M))
    W = int(np.ceil((x1 - x0) / RASTER_RES_M))
    label = np.full((H, W), TERRAIN, np.uint8)
    raster = GroundRaster(label, np.zeros((H, W, 3), np.uint8), np.zeros((H, W), bool), (float(x0), float(y0)), RASTER_RES_M)
    road_mask = _road_mask(raster, roads, hw, J)
    k = int(round(sw / RASTER_RES_M))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * k + 1, 2 * k + 1))
    near = cv2.dilate(road_mask, kernel)
    label[near > 0] = SIDEWALK
    label[road_mask > 0] = ROAD
    walk = (label == SIDEWALK).astype(np.uint8)
    for cw in crosswalks:  # widened across so the zebra meets the (possibly curved) kerb
        a, b, c_, d = cw.corners_m
        across = (a - d) / np.linalg.norm(a - d)
        _fill(raster, walk, [a + 0.6 * across, b + 0.6 * across, c_ - 0.6 * across, d - 0.6 * across], 1)
    raster.walkable[:] = walk.astype(bool)
    _paint_ground(raster, roads, crosswalks, n, rng)
    return raster


def _poly_px(raster: GroundRaster, poly) -> np.ndarray:
    """Polygon in odom metres -> cv2 fixed-point (shift 3) pixel coordinates."""
    return np.round(raster.to_px(np.asarray(poly, dtype=np.float64)) * 8).astype(np.int32).reshape(-1, 1, 2)


def _fill(raster: GroundRaster, img: np.ndarray, poly, value) -> None:
    cv2.fillPoly(img, [_poly_px(raster, poly)], value, lineType=cv2.LINE_8, shift=3)


def _road_mask(raster: GroundRaster, roads: list[_Road], hw: float, J: float) -> np.ndarray:
    """(H, W) uint8: 1 on the carriageways (arms extended into a paved junction box with
    fillets cut by the curb radius at right-angle corners)."""
    H, W = raster.label.shape
    road_mask = np.zeros((H, W), np.uint8)
    for r in roads:
        p = r.centre
        if r.start_at_junction:  # extend arms into the junction centre so the box is paved
            p = Path.from_points(np.concatenate([[[0.0, 0.0]], p.xy_m]))
        _fill(raster, road_mask, _band_polygon(p, hw, -hw), 1)
    if J > 0:
        fillets = []
        for i, r in enumerate(roads):
            nxt = roads[(i + 1) % len(roads)]
            da = r.centre.xy_m[-1] / np.linalg.norm(r.centre.xy_m[-1])
            db = nxt.centre.xy_m[-1] / np.linalg.norm(nxt.centre.xy_m[-1])
            if abs(float(np.dot(da, db))) < 0.1:
                _fill(raster, road_mask, [hw * da + hw * db, J * da + hw * db, J * da + J * db, hw * da + J * db], 1)
                fillets.append(J * da + J * db)
        for C in fillets:
            cpx = raster.to_px(C)
            cv2.circle(road_mask, (int(round(cpx[0] * 8)), int(round(cpx[1] * 8))), int(round(CURB_RADIUS_M / RASTER_RES_M * 8)), 0,
                       thickness=-1, lineType=cv2.LINE_8, shift=3)
    return road_mask


def _paint_ground(raster: GroundRaster, roads: list[_Road], crosswalks: list[Crosswalk], n: int,
                  rng: np.random.Generator) -> None:
    """Colours by label with noise and paving joints, lane markings, stop lines and zebras."""
    w, sw = LANE_WIDTH_M, SIDEWALK_WIDTH_M
    hw = n * w
    label, colour = raster.label, raster.colour
    H, W = label.shape
    lut = np.zeros((256, 3), np.uint8)
    lut[ROAD], lut[SIDEWALK], lut[TERRAIN] = ROAD_RGB, SIDEWALK_RGB, TERRAIN_RGB
    colour[:] = lut[label]
    noise = rng.normal(0.0, 7.0, size=(H // 2 + 1, W // 2 + 1)).astype(np.float32)
    noise = cv2.resize(noise, (W // 2 * 2 + 2, H // 2 * 2 + 2), interpolation=cv2.INTER_NEAREST)[:H, :W]
    colour[:] = np.clip(colour.astype(np.float32) + noise[..., None], 0, 255).astype(np.uint8)
    joints = (((np.arange(W)[None, :] % 8) == 0) | ((np.arange(H)[:, None] % 8) == 0)) & (label == SIDEWALK)
    colour[joints] = (colour[joints] * 0.82).astype(np.uint8)

    def line(pts, rgb, thick=1):
        cv2.polylines(colour, [_poly_px(raster, pts)], False, rgb, thickness=thick, lineType=cv2.LINE_8, shift=3)

    for r in roads:
        c = r.centre
        keep = c.s_m >= (sw + 1.0 if r.start_at_junction else 0.0)
        if keep.sum() < 2:
            continue
        sub = Path.from_points(c.xy_m[keep])
        line(sub.offset(0.12), CENTRE_RGB, 1)
        line(sub.offset(-0.12), CENTRE_RGB, 1)
        for side in (-1.0, 1.0):
            line(sub.offset(side * (hw - 0.25)), MARKING_RGB, 1)
            for kk in range(1, n):
                for d in _dashes(sub.offset(side * kk * w), 3.0, 6.0):
                    line(d, MARKING_RGB, 1)
        if r.start_at_junction:  # stop line before the crosswalk on inbound lanes
            (p,), (h,) = c.at([sw + 0.6])
            nrm = np.array([-np.sin(h), np.cos(h)])
            line(np.array([p + 0.3 * nrm, p + (hw - 0.3) * nrm]), MARKING_RGB, 2)
    for cw in crosswalks:
        a, b, _, d = cw.corners_m
        across = d - a
        for f in np.arange(0.05, 0.95, 0.12):
            p0 = a + f * across
            p1 = b + f * across
            cv2.fillPoly(colour, [_poly_px(raster, np.array([p0, p1, p1 + 0.05 * across, p0 + 0.05 * across]))], MARKING_RGB, shift=3)


def _static_boxes(roads: list[_Road], raster: GroundRaster, rng: np.random.Generator, hw: float, sw: float,
                  junction: bool, parked_share: float = PARKED_SHARE, parking_lane_m: float = 0.0,
                  crosswalks: tuple[Crosswalk, ...] | list[Crosswalk] = ()) -> BoxSet:
    centres, yaws, halves, labels, colours, refl = [], [], [], [], [], []
    # trees keep their share of the slots that are not parked cars (0.65 exactly by default)
    tree_below = 0.65 if parked_share == PARKED_SHARE else parked_share + 0.3 / 0.65 * (1.0 - parked_share)

    def footprint_free(cx, cy, yaw, hl, hwid, pad=0.5, on=TERRAIN) -> bool:
        """Every sample of the (padded) box footprint has the ground label ``on``."""
        u = np.linspace(-hl - pad, hl + pad, 7)
        v = np.linspace(-hwid - pad, hwid + pad, 5)
        uu, vv = np.meshgrid(u, v)
        c, s = np.cos(yaw), np.sin(yaw)
        pts = np.stack([cx + c * uu - s * vv, cy + s * uu + c * vv], axis=-1)
        lab = raster.label_at(pts)
        return bool(np.all(lab == on))

    # a zebra's centre is on the centreline: a parking-lane car keeps 4.5 m from it along the road
    # (half a zebra + half a car), pedestrians cross there
    zebra_clear_m = float(np.hypot(hw - parking_lane_m / 2.0, 4.5))

    def parking_free(cx, cy, yaw) -> bool:
        """A parking-lane car: on the carriageway and clear of the zebras."""
        clear = all(np.hypot(cx - cw.centre_m[0], cy - cw.centre_m[1]) > zebra_clear_m for cw in crosswalks)
        return clear and footprint_free(cx, cy, yaw, PARKED_CAR_HALF_LENGTH_M, PARKED_CAR_HALF_WIDTH_M, pad=0.0, on=ROAD)

    occupied: list[tuple[float, float, float]] = []

    def overlaps(cx, cy, radius) -> bool:
        return any((cx - ox) ** 2 + (cy - oy) ** 2 < (radius + orad) ** 2 for ox, oy, orad in occupied)

    def add(cx, cy, cz, yaw, hl, hwid, hh, lab, rgb, r, radius=None):
        centres.append((cx, cy, cz))
        yaws.append(yaw)
        halves.append((hl, hwid, hh))
        labels.append(lab)
        colours.append(rgb)
        refl.append(r)
        if radius is not None:
            occupied.append((cx, cy, radius))

    for r in roads:
        c = r.centre
        for side in (-1.0, 1.0):
            # buildings / walls
            s = float(rng.uniform(0.0, 10.0)) + (sw + 4.0 if r.start_at_junction else 0.0)
            setback = float(rng.uniform(4.0, 9.0))
            while s < c.length_m:
                length = float(rng.uniform(8.0, 26.0))
                depth = float(rng.uniform(8.0, 16.0))
                (p,), (h,) = c.at([s + length / 2.0])
                nrm = np.array([-np.sin(h), np.cos(h)])
                if rng.random() < 0.15:
                    d_off = hw + sw + setback - 1.0
                    q = p + side * d_off * nrm
                    if footprint_free(q[0], q[1], h, length / 2, 0.2, pad=0.2) and not overlaps(q[0], q[1], length / 2):
                        g = float(rng.uniform(120, 170))
                        add(q[0], q[1], 1.1, h, length / 2, 0.15, 1.1, WALL, (g, g * 0.95, g * 0.9), 0.5, length / 2)
                else:
                    d_off = hw + sw + setback + depth / 2.0
                    q = p + side * d_off * nrm
                    height = float(rng.uniform(6.0, 22.0))
                    if footprint_free(q[0], q[1], h, length / 2, depth / 2) and not overlaps(q[0], q[1], 0.5 * np.hypot(length, depth)):
                        base = rng.uniform(90, 200, size=3)
                        add(q[0], q[1], height / 2, h, length / 2, depth / 2, height / 2, BUILDING, tuple(base), 0.35,
                            0.5 * np.hypot(length, depth))
                s += length + float(rng.uniform(2.0, 9.0))
            # parked cars on the verge, trees and poles
            s = float(rng.uniform(5.0, 20.0)) + (sw + 6.0 if r.start_at_junction else 0.0)
            while s < c.length_m - 3.0:
                (p,), (h,) = c.at([s])
                nrm = np.array([-np.sin(h), np.cos(h)])
                u = rng.random()
                if u < parked_share:
                    if parking_lane_m > 0.0:
                        q = p + side * (hw - parking_lane_m / 2.0) * nrm
                        yaw = h if side < 0 else h + np.pi  # with the traffic of its side
                        free = parking_free(q[0], q[1], yaw)
                    else:
                        q, yaw = p + side * (hw + sw + 1.4) * nrm, h
                        free = footprint_free(q[0], q[1], h, PARKED_CAR_HALF_LENGTH_M, PARKED_CAR_HALF_WIDTH_M, pad=0.2)
                    if free and not overlaps(q[0], q[1], 2.5):
                        rgb = tuple(rng.uniform(30, 220, size=3))
                        add(q[0], q[1], 0.75, yaw, PARKED_CAR_HALF_LENGTH_M, PARKED_CAR_HALF_WIDTH_M, 0.75, CAR, rgb, 0.8, 2.5)
                    s += float(rng.uniform(5.5, 9.0))
                elif u < tree_below:
                    q = p + side * (hw + sw + 1.6) * nrm
                    if footprint_free(q[0], q[1], h, 1.6, 1.6, pad=0.1) and not overlaps(q[0], q[1], 1.8):
                        add(q[0], q[1], 1.5, h, 0.2, 0.2, 1.5, VEGETATION, (90, 70, 50), 0.4, 0.3)
                        g = rng.uniform(60, 110)
                        add(q[0], q[1], 4.5, h + 0.4, 1.6, 1.6, 1.6, VEGETATION, (g * 0.6, g, g * 0.45), 0.3, 1.8)
                    s += float(rng.uniform(8.0, 20.0))
                else:
                    q = p + side * (hw + 0.25) * nrm
                    add(q[0], q[1], 3.5, h, 0.12, 0.12, 3.5, POLE, (150, 150, 155), 0.6, None)
                    s += float(rng.uniform(15.0, 30.0))
    if not centres:
        return BoxSet.empty()
    n = len(centres)
    return BoxSet(np.array(centres, float), np.array(yaws, float), np.array(halves, float), np.array(labels, np.uint8),
                  np.array(colours, float), np.array(refl, float), np.full(n, -1, np.int64))
