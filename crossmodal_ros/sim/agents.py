"""Traffic: vehicles (IDM car following on the lane graph, turning, lane changes, stop lines,
yielding, turn indicators and brake lights), pedestrians (walkway graph, crosswalk gap acceptance, collision avoidance), cyclists (lane
edges) and the ego vehicle. States are in ``odom`` (m, rad, m/s); ``step(dt_s)`` integrates.

Vehicle positions are box centres; the ego's ``base_link`` is its rear axle,
``EGO_REAR_AXLE_TO_CENTRE_M`` behind the box centre. Randomness comes only from the
``numpy.random.Generator`` given at construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from crossmodal_ros.core.types import CLASS_ID, CITYSCAPES_TRAIN_IDS
from crossmodal_ros.sim.boxes import LAMP_BRAKE, LAMP_LEFT, LAMP_RIGHT, BoxSet
from crossmodal_ros.sim.paths import Path
from crossmodal_ros.sim.world import SIDEWALK_WIDTH_M, World

EGO_REAR_AXLE_TO_CENTRE_M = 1.35
EGO_EXTENT_M = (4.6, 1.9, 1.55)
LOOKAHEAD_SAMPLES = 48


@dataclass(frozen=True)
class ClassSpec:
    """Size ranges (m) and dynamic limits of one agent class."""

    length_m: tuple[float, float]
    width_m: tuple[float, float]
    height_m: tuple[float, float]
    speed_factor: tuple[float, float]  # of the lane limit (vehicles) or absolute m/s (peds, cyclists)
    max_accel_mps2: float
    comfort_decel_mps2: float
    max_decel_mps2: float
    max_lateral_accel_mps2: float
    max_speed_mps: float


CLASS_SPECS: dict[str, ClassSpec] = {
    "car": ClassSpec((4.0, 4.9), (1.7, 1.95), (1.4, 1.7), (0.85, 1.05), 2.2, 2.5, 7.0, 2.2, 16.0),
    "truck": ClassSpec((6.5, 9.0), (2.3, 2.5), (2.8, 3.5), (0.75, 0.9), 1.3, 2.0, 5.5, 1.6, 14.0),
    "bus": ClassSpec((10.0, 12.0), (2.5, 2.55), (3.0, 3.2), (0.7, 0.85), 1.1, 1.8, 5.0, 1.4, 13.0),
    "cyclist": ClassSpec((1.7, 1.9), (0.6, 0.7), (1.7, 1.8), (4.0, 6.5), 1.2, 2.0, 4.0, 2.0, 7.0),
    "pedestrian": ClassSpec((0.5, 0.7), (0.5, 0.7), (1.6, 1.9), (1.0, 1.6), 1.0, 2.5, 3.0, 4.0, 1.7),
}
CLASS_LABEL = {"car": CITYSCAPES_TRAIN_IDS["car"], "truck": CITYSCAPES_TRAIN_IDS["truck"],
               "bus": CITYSCAPES_TRAIN_IDS["bus"], "cyclist": CITYSCAPES_TRAIN_IDS["rider"],
               "pedestrian": CITYSCAPES_TRAIN_IDS["person"]}
TURN_WEIGHTS = {"straight": 1.0, "left": 1.0, "right": 1.0}
#: Lane changes: attempts per second of a car or truck on a multi-lane road, the indicator time
#: before moving (s), the manoeuvre duration range (s), and the free gap needed in the target
#: lane behind and ahead (m, centre to centre).
LANE_CHANGE_RATE_HZ = 0.08
LANE_CHANGE_SIGNAL_S = 1.5
#: Attempts per second to reach the lane of the intended turn before a junction.
INTENT_LANE_CHANGE_RATE_HZ = 0.5
LANE_CHANGE_DURATION_S = (3.0, 4.5)
LANE_CHANGE_GAP_M = (12.0, 18.0)
#: Turn indicators come on this far (m) before a turning connector; blink period and on time (s).
INDICATOR_LEAD_M = 35.0
BLINK_PERIOD_S = 0.7
BLINK_ON_S = 0.45
#: Brake lights: lit below this acceleration (m/s^2) or when (nearly) standing.
BRAKE_LIGHT_ACCEL_MPS2 = -0.8
BRAKE_LIGHT_SPEED_MPS = 0.3


def _route_path(lanes: list[Path]) -> tuple[Path, list[float]]:
    """Exact concatenation (no resampling) and the start arc length of every lane."""
    pts = [lanes[0].xy_m]
    starts = [0.0]
    for p in lanes[1:]:
        starts.append(starts[-1] + lanes[len(starts) - 1].length_m)
        pts.append(p.xy_m[1:])
    xy = np.concatenate(pts, axis=0)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    d = np.gradient(xy, axis=0)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    curv = np.gradient(heading) / np.maximum(np.gradient(s), 1e-6)
    if len(curv) >= 5:
        curv = np.convolve(np.pad(curv, 2, mode="edge"), np.ones(5) / 5.0, mode="valid")
    # recompute starts from the actual cumulative length so joints are exact
    starts_exact = [0.0]
    idx = 0
    for p in lanes[:-1]:
        idx += len(p.xy_m) - 1
        starts_exact.append(float(s[idx]))
    return Path(xy, s, heading, curv), starts_exact


@dataclass
class Vehicle:
    agent_id: int
    cls: str
    extent_m: np.ndarray  # (3,) l, w, h
    route: list[int]
    path: Path
    lane_starts_m: list[float]
    s_m: float
    speed_mps: float
    desired_speed_mps: float
    lateral_m: float = 0.0
    headway_s: float = 1.4
    min_gap_m: float = 2.0
    stop_done: set = field(default_factory=set)
    stop_timer_s: float = 0.0
    accel_mps2: float = 0.0
    entered_s: float | None = None
    is_ego: bool = False
    alive: bool = True
    lc_target: int | None = None  # lane index of a signalled, not yet started lane change
    lc_pending_s: float = 0.0  # indicator time left before the lane change starts
    lc_lat0_m: float = 0.0  # lateral offset from the new lane at the start of the manoeuvre
    lc_elapsed_s: float = 0.0
    lc_duration_s: float = 0.0  # 0: no manoeuvre in progress
    indicator: int = 0  # +1 left, -1 right, 0 off
    indicator_since_s: float = 0.0
    intent: str | None = None  # turn wanted at the junction: "straight", "left" or "right"


@dataclass
class Pedestrian:
    agent_id: int
    extent_m: np.ndarray
    xy_m: np.ndarray
    heading_rad: float
    speed_mps: float
    desired_speed_mps: float
    edge: int
    forward: bool
    next_edge: int | None
    next_forward: bool
    lateral_m: float = 0.0
    lateral_target_m: float = 0.0
    blocked_s: float = 0.0
    avoid_lat_m: float = 0.0
    avoid_timer_s: float = 0.0
    cls: str = "pedestrian"
    alive: bool = True


class Traffic:
    """All moving agents of a scenario. ``counts`` maps class name to the target number alive."""

    def __init__(self, world: World, rng: np.random.Generator, counts: dict[str, int]):
        self.world = world
        self.rng = rng
        self.counts = dict(counts)
        self.next_id = 1
        self.time_s = 0.0
        self.vehicles: list[Vehicle] = []
        self.peds: list[Pedestrian] = []
        self._rev_cache: dict[int, Path] = {}
        self._span_cache: dict = {}
        cw_edges = [i for i, e in enumerate(world.walk_edges) if e.kind == "crosswalk"]
        self._edge_to_crosswalk = {e: k for k, e in enumerate(cw_edges)}
        self._cw_geom = []
        for cw in world.crosswalks:
            a, b, c_, d = cw.corners_m
            t = (a - b) / np.linalg.norm(a - b)
            n = (a - d) / np.linalg.norm(a - d)
            self._cw_geom.append((cw.centre_m, t, n, 0.5 * np.linalg.norm(a - b), 0.5 * np.linalg.norm(a - d)))
        self.ego = self._spawn_ego()
        for cls in ("bus", "truck", "car", "cyclist"):
            for _ in range(self.counts.get(cls, 0)):
                self._spawn_vehicle(cls, initial=True)
        for _ in range(self.counts.get("pedestrian", 0)):
            self._spawn_ped(initial=True)

    # ------------------------------------------------------------------ spawning
    def _new_id(self) -> int:
        i = self.next_id
        self.next_id += 1
        return i

    def _sample_size(self, cls: str) -> np.ndarray:
        sp = CLASS_SPECS[cls]
        return np.array([self.rng.uniform(*sp.length_m), self.rng.uniform(*sp.width_m), self.rng.uniform(*sp.height_m)])

    def _choose_successor(self, lane_idx: int, intent: str | None = None) -> int | None:
        """Next lane: the successor turning as ``intent`` when this lane has one, else a random
        one (``TURN_WEIGHTS``)."""
        succ = self.world.lanes[lane_idx].successors
        if not succ:
            return None
        matching = [j for j in succ if self.world.lanes[j].turn == intent]
        if matching:
            return int(matching[0])
        w = np.array([TURN_WEIGHTS[self.world.lanes[j].turn] for j in succ], dtype=float)
        return int(succ[int(self.rng.choice(len(succ), p=w / w.sum()))])

    def _intent_lane(self, v: Vehicle) -> int | None:
        """An adjacent lane whose junction successors include ``v``'s intended turn when the
        current lane's do not (a left turn leaves from the left lane), else None."""
        lane = self.world.lanes[v.route[_lane_index(v)]]
        if v.intent is None or lane.kind != "lane" or not lane.successors:
            return None
        turns = {self.world.lanes[j].turn for j in lane.successors}
        if v.intent in turns:
            return None
        for a in lane.adjacent:
            if v.intent in {self.world.lanes[j].turn for j in self.world.lanes[a].successors}:
                return int(a)
        return None

    def _make_vehicle(self, cls: str, lane_idx: int, s_m: float, speed_frac: float, is_ego=False) -> Vehicle:
        sp = CLASS_SPECS[cls]
        lane = self.world.lanes[lane_idx]
        ext = np.array(EGO_EXTENT_M) if is_ego else self._sample_size(cls)
        if cls == "cyclist":
            v_des = float(self.rng.uniform(*sp.speed_factor))
            lateral = -(3.5 / 2.0 - 0.75)
        else:
            v_des = float(min(lane.speed_limit_mps * self.rng.uniform(*sp.speed_factor), sp.max_speed_mps - 0.5))
            lateral = 0.0
        route = [lane_idx]
        names = list(TURN_WEIGHTS)
        w = np.array([TURN_WEIGHTS[k] for k in names])
        intent = str(names[int(self.rng.choice(len(names), p=w / w.sum()))])
        path, starts = _route_path([lane.path])
        veh = Vehicle(agent_id=-1 if is_ego else self._new_id(), cls=cls, extent_m=ext, route=route, path=path,
                      lane_starts_m=starts, s_m=s_m, speed_mps=speed_frac * v_des, desired_speed_mps=v_des,
                      lateral_m=lateral, headway_s=float(self.rng.uniform(1.1, 1.7)),
                      min_gap_m=float(self.rng.uniform(1.5, 2.5)), is_ego=is_ego, intent=intent)
        self._extend_route(veh)
        return veh

    def _extend_route(self, veh: Vehicle, horizon_m: float = 90.0) -> None:
        changed = False
        while veh.path.length_m - veh.s_m < horizon_m:
            nxt = self._choose_successor(veh.route[-1], veh.intent)
            if nxt is None:
                break
            veh.route.append(nxt)
            changed = True
        if changed:
            veh.path, veh.lane_starts_m = _route_path([self.world.lanes[i].path for i in veh.route])

    def _positions(self) -> np.ndarray:
        pts = [self.vehicle_pose(v)[0] for v in self.vehicles if v.alive]
        pts += [p.xy_m for p in self.peds if p.alive]
        if self.ego is not None:
            pts.append(self.vehicle_pose(self.ego)[0])
        return np.array(pts).reshape(-1, 2)

    def _spawn_ego(self) -> Vehicle:
        w = self.world
        cands = [i for i, ln in enumerate(w.lanes) if ln.spawn]
        if w.junction_centre_m is not None:
            lane_idx = int(cands[int(self.rng.integers(len(cands)))])
            L = w.lanes[lane_idx].path.length_m
            s = L - float(self.rng.uniform(45.0, 90.0))
        else:
            lane_idx = int(cands[int(self.rng.integers(len(cands)))])
            s = float(self.rng.uniform(30.0, 60.0))
        return self._make_vehicle("car", lane_idx, s, float(self.rng.uniform(0.5, 0.9)), is_ego=True)

    def _spawn_vehicle(self, cls: str, initial: bool) -> bool:
        w = self.world
        occupied = self._positions()
        ego_xy = self.vehicle_pose(self.ego)[0]
        for _ in range(20):
            if initial and w.junction_centre_m is not None and self.rng.random() < 0.7:
                # most vehicles start within reach of the junction so turns happen early
                cands = [i for i, ln in enumerate(w.lanes) if ln.kind == "lane" and ln.successors]
                lane_idx = int(cands[int(self.rng.integers(len(cands)))])
                L = w.lanes[lane_idx].path.length_m
                s = float(L - self.rng.uniform(8.0, 100.0))
            elif initial:
                cands = [i for i, ln in enumerate(w.lanes) if ln.kind == "lane"]
                lens = np.array([w.lanes[i].path.length_m for i in cands])
                lane_idx = int(cands[int(self.rng.choice(len(cands), p=lens / lens.sum()))])
                s = float(self.rng.uniform(5.0, w.lanes[lane_idx].path.length_m - 10.0))
            else:
                cands = [i for i, ln in enumerate(w.lanes) if ln.spawn]
                lane_idx = int(cands[int(self.rng.integers(len(cands)))])
                s = 1.0
            (xy,), _ = w.lanes[lane_idx].path.at([s])
            if len(occupied) and np.min(np.linalg.norm(occupied - xy, axis=1)) < (14.0 if initial else 22.0):
                continue
            if not initial and np.linalg.norm(ego_xy - xy) < 45.0:
                continue
            veh = self._make_vehicle(cls, lane_idx, s, float(self.rng.uniform(0.6, 1.0)) if initial else 0.8)
            self.vehicles.append(veh)
            return True
        return False

    def _edge_path(self, edge: int, forward: bool) -> Path:
        e = self.world.walk_edges[edge]
        if forward:
            return e.path
        if edge not in self._rev_cache:
            self._rev_cache[edge] = e.path.reversed()
        return self._rev_cache[edge]

    def _edge_end_node(self, edge: int, forward: bool) -> int:
        e = self.world.walk_edges[edge]
        return e.node_b if forward else e.node_a

    def _choose_next_edge(self, edge: int, forward: bool) -> tuple[int | None, bool]:
        w = self.world
        node = self._edge_end_node(edge, forward)
        if w.walk_node_exit[node]:
            return None, True
        opts = [e for e in w.walk_node_edges[node] if e != edge]
        if not opts:
            opts = [edge]
        weights = np.array([3.0 if w.walk_edges[e].kind == "crosswalk" else 1.0 for e in opts])
        nxt = int(opts[int(self.rng.choice(len(opts), p=weights / weights.sum()))])
        return nxt, w.walk_edges[nxt].node_a == node

    def _spawn_ped(self, initial: bool) -> bool:
        w = self.world
        occupied = self._positions()
        ego_xy = self.vehicle_pose(self.ego)[0]
        sidewalks = [i for i, e in enumerate(w.walk_edges) if e.kind == "sidewalk"]
        lens = np.array([w.walk_edges[i].path.length_m for i in sidewalks])
        for _ in range(20):
            preset_next = None
            if self._edge_to_crosswalk and self.rng.random() < 0.4:
                # start a few metres before a crosswalk, heading for it
                cw_edge = int(list(self._edge_to_crosswalk)[int(self.rng.integers(len(self._edge_to_crosswalk)))])
                ce = w.walk_edges[cw_edge]
                node = ce.node_a if self.rng.random() < 0.5 else ce.node_b
                opts = [e for e in w.walk_node_edges[node] if w.walk_edges[e].kind == "sidewalk"]
                if not opts:
                    continue
                edge = int(opts[int(self.rng.integers(len(opts)))])
                forward = w.walk_edges[edge].node_b == node
                path = self._edge_path(edge, forward)
                if path.length_m < 2.5:
                    continue
                s = float(path.length_m - self.rng.uniform(1.0, min(10.0, path.length_m - 0.5)))
                preset_next = (cw_edge, ce.node_a == node)
            else:
                edge = int(sidewalks[int(self.rng.choice(len(sidewalks), p=lens / lens.sum()))])
                forward = bool(self.rng.random() < 0.5)
                path = self._edge_path(edge, forward)
                if path.length_m < 3.0:
                    continue
                s = float(self.rng.uniform(1.0, path.length_m - 1.0))
            (xy,), (h,) = path.at([s])
            if len(occupied) and np.min(np.linalg.norm(occupied - xy, axis=1)) < 2.0:
                continue
            if not initial and np.linalg.norm(ego_xy - xy) < 40.0:
                continue
            if initial and np.linalg.norm(ego_xy - xy) < 8.0:
                continue
            sp = CLASS_SPECS["pedestrian"]
            nxt, nfwd = preset_next if preset_next is not None else self._choose_next_edge(edge, forward)
            v_des = float(self.rng.uniform(*sp.speed_factor))
            self.peds.append(Pedestrian(agent_id=self._new_id(), extent_m=self._sample_size("pedestrian"), xy_m=xy.copy(),
                                        heading_rad=float(h), speed_mps=v_des * 0.8, desired_speed_mps=v_des,
                                        edge=edge, forward=forward, next_edge=nxt, next_forward=nfwd))
            return True
        return False

    # ------------------------------------------------------------------ poses
    def vehicle_pose(self, v: Vehicle) -> tuple[np.ndarray, float]:
        (xy,), (h,) = v.path.at([v.s_m])
        lc_off, lc_rate = _lane_change_offset(v)
        lat = v.lateral_m + lc_off
        if lat:
            xy = xy + lat * np.array([-np.sin(h), np.cos(h)])
        if lc_rate:
            h = h + float(np.arctan2(lc_rate, max(v.speed_mps, 1.0)))
        return xy, float(h)

    def ego_base_link(self) -> tuple[float, float, float, float]:
        """Ego ``base_link`` (rear axle) x, y (m), yaw (rad) in odom and forward speed (m/s)."""
        xy, h = self.vehicle_pose(self.ego)
        rear = xy - EGO_REAR_AXLE_TO_CENTRE_M * np.array([np.cos(h), np.sin(h)])
        return float(rear[0]), float(rear[1]), float(np.angle(np.exp(1j * h))), float(self.ego.speed_mps)

    def agent_states(self) -> dict[str, np.ndarray]:
        """Exact states of all alive agents except the ego (odom; box centre on the ground)."""
        rows = []
        for v in self.vehicles:
            if v.alive:
                xy, h = self.vehicle_pose(v)
                rows.append((v.agent_id, CLASS_ID[v.cls], xy[0], xy[1], h, v.speed_mps * np.cos(h), v.speed_mps * np.sin(h), *v.extent_m))
        for p in self.peds:
            if p.alive:
                rows.append((p.agent_id, CLASS_ID["pedestrian"], p.xy_m[0], p.xy_m[1], p.heading_rad,
                             p.speed_mps * np.cos(p.heading_rad), p.speed_mps * np.sin(p.heading_rad), *p.extent_m))
        arr = np.array(rows, dtype=np.float64).reshape(-1, 10)
        return {
            "agent_id": arr[:, 0].astype(np.int64), "class_id": arr[:, 1].astype(np.int64),
            "x_m": arr[:, 2], "y_m": arr[:, 3], "yaw_rad": np.angle(np.exp(1j * arr[:, 4])),
            "vx_mps": arr[:, 5], "vy_mps": arr[:, 6], "length_m": arr[:, 7], "width_m": arr[:, 8], "height_m": arr[:, 9],
        }

    def boxes(self) -> BoxSet:
        """Boxes of all alive agents except the ego (for the sensors)."""
        st = self.agent_states()
        n = len(st["agent_id"])
        from crossmodal_ros.core.types import AGENT_CLASSES
        labels = np.array([CLASS_LABEL[AGENT_CLASSES[c]] for c in st["class_id"]], np.uint8)
        rgb = np.array([_agent_colour(int(i), AGENT_CLASSES[c]) for i, c in zip(st["agent_id"], st["class_id"])]).reshape(-1, 3)
        half = np.stack([st["length_m"], st["width_m"], st["height_m"]], axis=1) / 2.0
        centre = np.stack([st["x_m"], st["y_m"], half[:, 2]], axis=1)
        refl = np.where(st["class_id"] == CLASS_ID["pedestrian"], 0.3, 0.7)
        lamps = self._lamps(st["agent_id"])
        return BoxSet(centre, st["yaw_rad"].copy(), half, labels, rgb.astype(float), refl, st["agent_id"].copy(),
                      lamps) if n else BoxSet.empty()

    def _lamps(self, agent_ids: np.ndarray) -> np.ndarray:
        """``LAMP_*`` bits lit now for each agent id (vehicles other than cyclists; blinking
        indicators are lit for ``BLINK_ON_S`` of every ``BLINK_PERIOD_S`` from when they came on)."""
        by_id = {v.agent_id: v for v in self.vehicles if v.alive and v.cls != "cyclist"}
        out = np.zeros(len(agent_ids), np.uint8)
        for k, aid in enumerate(agent_ids):
            v = by_id.get(int(aid))
            if v is None:
                continue
            bits = 0
            if v.accel_mps2 < BRAKE_LIGHT_ACCEL_MPS2 or v.speed_mps < BRAKE_LIGHT_SPEED_MPS:
                bits |= LAMP_BRAKE
            if v.indicator and (self.time_s - v.indicator_since_s) % BLINK_PERIOD_S < BLINK_ON_S:
                bits |= LAMP_LEFT if v.indicator > 0 else LAMP_RIGHT
            out[k] = bits
        return out

    # ------------------------------------------------------------------ dynamics
    def step(self, dt_s: float) -> None:
        """Advance all agents by ``dt_s`` seconds."""
        vehicles = [v for v in self.vehicles if v.alive] + [self.ego]
        peds = [p for p in self.peds if p.alive]
        nv, npd = len(vehicles), len(peds)
        # all agents: positions, headings, velocities, extents, is_ped
        P = np.zeros((nv + npd, 2))
        Hd = np.zeros(nv + npd)
        V = np.zeros((nv + npd, 2))
        E = np.zeros((nv + npd, 2))
        for i, v in enumerate(vehicles):
            P[i], Hd[i] = self.vehicle_pose(v)
            V[i] = v.speed_mps * np.array([np.cos(Hd[i]), np.sin(Hd[i])])
            E[i] = v.extent_m[:2]
        for k, p in enumerate(peds):
            i = nv + k
            P[i], Hd[i] = p.xy_m, p.heading_rad
            V[i] = p.speed_mps * np.array([np.cos(p.heading_rad), np.sin(p.heading_rad)])
            E[i] = p.extent_m[:2]
        is_ped = np.arange(nv + npd) >= nv
        accels = self._vehicle_accels(vehicles, P, Hd, V, E, is_ped, dt_s)
        for v, a in zip(vehicles, accels):
            sp = CLASS_SPECS[v.cls]
            a = float(np.clip(a, -sp.max_decel_mps2, sp.max_accel_mps2))
            v.accel_mps2 = a
            new_speed = max(0.0, v.speed_mps + a * dt_s)
            v.s_m += 0.5 * (v.speed_mps + new_speed) * dt_s
            v.speed_mps = new_speed
            self._extend_route(v)
            if v.s_m >= v.path.length_m - 0.5 * v.extent_m[0] - 0.5:
                if v.is_ego:
                    v.s_m = min(v.s_m, v.path.length_m - 0.5 * v.extent_m[0] - 0.5)
                    v.speed_mps = 0.0
                else:
                    v.alive = False
        for v in vehicles:
            if v.alive:
                self._step_lane_change(v, dt_s)
        self._step_peds(peds, P, Hd, V, E, nv, dt_s)
        self.time_s += dt_s
        for v in vehicles:
            if v.alive:
                self._update_indicator(v)
        # keep the population
        self.vehicles = [v for v in self.vehicles if v.alive]
        self.peds = [p for p in self.peds if p.alive]
        for cls in ("bus", "truck", "car", "cyclist"):
            alive = sum(1 for v in self.vehicles if v.cls == cls)
            if alive < self.counts.get(cls, 0) and self.rng.random() < 0.05:
                self._spawn_vehicle(cls, initial=False)
        if len(self.peds) < self.counts.get("pedestrian", 0) and self.rng.random() < 0.05:
            self._spawn_ped(initial=False)

    # ------------------------------------------------------------------ lane changes, signals
    def _lane_change_free(self, v: Vehicle, target: int) -> bool:
        """True when no other vehicle is in lane ``target`` within the lane-change gap of ``v``."""
        path = self.world.lanes[target].path
        xy, _ = self.vehicle_pose(v)
        s_me, _ = path.project(xy)
        behind, ahead = LANE_CHANGE_GAP_M
        for o in self.vehicles + [self.ego]:
            if o is v or not o.alive:
                continue
            oxy, _ = self.vehicle_pose(o)
            if np.linalg.norm(oxy - xy) > behind + ahead + 10.0:
                continue
            s_o, lat_o = path.project(oxy)
            if abs(lat_o) < 2.5 and -behind < s_o - s_me < ahead:
                return False
            if o.lc_target == target or (o.lc_duration_s > 0 and o.route[_lane_index(o)] == target):
                if abs(s_o - s_me) < behind + ahead:
                    return False
        return True

    def _step_lane_change(self, v: Vehicle, dt_s: float) -> None:
        """Signal, start, progress and finish lane changes (cars and trucks on multi-lane roads)."""
        if v.lc_duration_s > 0:
            v.lc_elapsed_s += dt_s
            if v.lc_elapsed_s >= v.lc_duration_s:
                v.lc_duration_s, v.lc_elapsed_s, v.lc_lat0_m = 0.0, 0.0, 0.0
            return
        li = _lane_index(v)
        lane = self.world.lanes[v.route[li]]
        remaining = v.lane_starts_m[li] + lane.path.length_m - v.s_m
        if v.lc_target is not None:
            v.lc_pending_s -= dt_s
            if v.lc_pending_s > 0:
                return
            target = v.lc_target
            v.lc_target = None
            if remaining > 25.0 and self._lane_change_free(v, target):
                self._start_lane_change(v, target)
            return
        if v.is_ego or v.cls not in ("car", "truck") or lane.kind != "lane" or not lane.adjacent:
            return
        if v.speed_mps < 3.0:
            return
        target = self._intent_lane(v)
        if target is not None:  # into the lane of the intended turn
            if remaining < 30.0 or self.rng.random() >= INTENT_LANE_CHANGE_RATE_HZ * dt_s:
                return
        else:
            if remaining < 50.0 or self.rng.random() >= LANE_CHANGE_RATE_HZ * dt_s:
                return
            target = int(lane.adjacent[int(self.rng.integers(len(lane.adjacent)))])
        if self._lane_change_free(v, target):
            v.lc_target, v.lc_pending_s = target, LANE_CHANGE_SIGNAL_S

    def _start_lane_change(self, v: Vehicle, target: int) -> None:
        """Move ``v`` onto lane ``target`` (route re-planned from it), keeping its position: the
        lateral offset to the new lane then decays to zero over the manoeuvre."""
        xy, _ = self.vehicle_pose(v)
        lane = self.world.lanes[target]
        s_new, lat = lane.path.project(xy)
        v.route = [target]
        v.path, v.lane_starts_m = _route_path([lane.path])
        v.s_m = s_new
        v.lc_lat0_m = lat - v.lateral_m
        v.lc_elapsed_s = 0.0
        v.lc_duration_s = float(self.rng.uniform(*LANE_CHANGE_DURATION_S))
        v.stop_done = set()
        self._extend_route(v)

    def _update_indicator(self, v: Vehicle) -> None:
        """Indicator: towards a signalled or running lane change, else towards the turn of the
        next turning connector within ``INDICATOR_LEAD_M`` (or the one being driven)."""
        want = 0
        if v.lc_target is not None:
            want = _side_of(self.world.lanes[v.lc_target].path, self.vehicle_pose(v)[0])
        elif v.lc_duration_s > 0:
            want = 1 if v.lc_lat0_m < 0 else -1
        else:
            li = _lane_index(v)
            for pos in range(li, len(v.route)):
                lane = self.world.lanes[v.route[pos]]
                if v.lane_starts_m[pos] - v.s_m > INDICATOR_LEAD_M:
                    break
                if lane.kind == "connector" and lane.turn in ("left", "right"):
                    want = 1 if lane.turn == "left" else -1
                    break
        if want != v.indicator:
            v.indicator, v.indicator_since_s = want, self.time_s

    def _junction_clear(self, me: Vehicle, vehicles: list[Vehicle], P: np.ndarray, V: np.ndarray) -> bool:
        w = self.world
        if w.junction_centre_m is None:
            return True
        J = w.junction_half_m
        my_arm = w.lanes[me.route[0]].arm
        for j, o in enumerate(vehicles):
            if o is me:
                continue
            if np.all(np.abs(P[j] - w.junction_centre_m) < J + 1.0) and o.speed_mps > 0.3:
                return False
            lane = w.lanes[o.route[_lane_index(o)]]
            if lane.kind == "lane" and lane.successors and not lane.stop_at_end and lane.arm != my_arm:
                lane_end = o.lane_starts_m[_lane_index(o)] + lane.path.length_m
                dist = lane_end - o.s_m
                if dist < 60.0 and dist / max(o.speed_mps, 0.5) < 4.5:
                    return False
            if lane.kind == "connector" and lane.arm != my_arm:
                return False
        return True

    def _vehicle_accels(self, vehicles, P, Hd, V, E, is_ped, dt_s) -> np.ndarray:
        self._span_cache = {}  # _box_span per vehicle: positions do not change within this call
        nv = len(vehicles)
        na = P.shape[0]
        K = LOOKAHEAD_SAMPLES
        ds = np.zeros((nv, K))
        Q = np.zeros((nv, K, 2))
        HQ = np.zeros((nv, K))
        KQ = np.zeros((nv, K))
        for i, v in enumerate(vehicles):
            look = float(np.clip(v.speed_mps * 3.5 + 20.0, 25.0, 60.0))
            d = v.extent_m[0] / 2.0 + np.linspace(0.0, look, K)
            ds[i] = d
            q, h = v.path.at(v.s_m + d)
            lat = v.lateral_m + _lane_change_offset(v)[0]  # mid-lane-change: look ahead where it is
            if lat:
                q = q + lat * np.stack([-np.sin(h), np.cos(h)], axis=1)
            Q[i], HQ[i] = q, h
            KQ[i] = v.path.curvature_at(v.s_m + d)
            # beyond the route end: no samples
            ds[i] = np.where(v.s_m + d <= v.path.length_m + 1e-6, d, np.inf)
        # obstacles: real agents and ghosts (constant velocity +1 s, +2 s) for crossing movers
        ghosts_t = (0.0, 1.0, 2.0)
        best_gap = np.full((nv, na), np.inf)
        best_vlead = np.zeros((nv, na))
        for t in ghosts_t:
            Pj = P + V * t
            rel = Pj[None, None, :, :] - Q[:, :, None, :]  # (nv, K, na, 2)
            dist2 = np.sum(rel ** 2, axis=-1)
            k_star = np.argmin(dist2, axis=1)  # (nv, na)
            ii = np.arange(nv)[:, None]
            hq = HQ[ii, k_star]
            r = rel[ii, k_star, np.arange(na)[None, :]]
            c, s = np.cos(hq), np.sin(hq)
            lon = c * r[..., 0] + s * r[..., 1]
            lat = np.abs(-s * r[..., 0] + c * r[..., 1])
            dh = Hd[None, :] - hq
            ext_lat = np.abs(np.sin(dh)) * E[None, :, 0] / 2 + np.abs(np.cos(dh)) * E[None, :, 1] / 2
            ext_lon = np.abs(np.cos(dh)) * E[None, :, 0] / 2 + np.abs(np.sin(dh)) * E[None, :, 1] / 2
            # mid-lane-change the corridor spans both lanes (the lookahead runs at the current offset)
            my_w = np.array([v.extent_m[1] + 2.0 * abs(_lane_change_offset(v)[0]) for v in vehicles])[:, None]
            margin = np.where(is_ped[None, :], 0.6, 0.35)
            my_half_len = np.array([v.extent_m[0] / 2.0 for v in vehicles])[:, None]
            gap = ds[ii, k_star] - my_half_len + lon - ext_lon
            spacing = (ds[:, 1] - ds[:, 0])[:, None]
            ok = (lat < my_w / 2 + ext_lat + margin) & (np.abs(lon) < spacing + ext_lon) & np.isfinite(ds[ii, k_star])
            ok &= gap > -2.0
            if t > 0:
                crossing = (np.abs(np.sin(dh)) > 0.5) & (np.linalg.norm(V, axis=1)[None, :] > 1.0)
                ok &= crossing
            ok[np.arange(nv), np.arange(nv)] = False
            vlead = np.maximum(0.0, V[None, :, 0] * np.cos(hq) + V[None, :, 1] * np.sin(hq)) if t == 0 else np.zeros((nv, na))
            better = ok & (gap < best_gap)
            best_gap = np.where(better, gap, best_gap)
            best_vlead = np.where(better, vlead, best_vlead)
        # crossing conflicts between vehicles: a strict priority order (inside the junction
        # first, by entry time; then by distance to it) so waiting never forms a cycle
        keys = self._priority_keys(vehicles, P)
        blk = np.isfinite(best_gap[:, :nv])
        for i, j in zip(*np.nonzero(blk)):
            aligned = np.cos(Hd[i] - Hd[j]) > 0.7
            if aligned:
                if blk[j, i]:  # same direction, both see each other: the rear one follows
                    fwd = np.cos(Hd[i]) * (P[j, 0] - P[i, 0]) + np.sin(Hd[i]) * (P[j, 1] - P[i, 1])
                    if fwd < 0:
                        best_gap[i, j] = np.inf
                continue
            if keys[i] < keys[j] and best_gap[i, j] > 3.0:
                best_gap[i, j] = np.inf
        cw_gaps = self._crosswalk_gaps(vehicles, Q, ds)
        accels = np.zeros(nv)
        for i, v in enumerate(vehicles):
            sp = CLASS_SPECS[v.cls]
            a_max, b = sp.max_accel_mps2, sp.comfort_decel_mps2
            vv = v.speed_mps
            # curvature-limited free speed
            curv = np.abs(KQ[i]) + 1e-6
            v_curve = np.sqrt(sp.max_lateral_accel_mps2 / curv)
            fin = np.isfinite(ds[i])
            v_allow = np.sqrt(v_curve[fin] ** 2 + 2.0 * b * np.maximum(ds[i][fin] - v.extent_m[0] / 2.0, 0.0))
            v0 = max(0.5, min(v.desired_speed_mps, float(v_allow.min()) if v_allow.size else v.desired_speed_mps))
            a_free = a_max * (1.0 - (vv / v0) ** 4)
            gaps = list(best_gap[i][np.isfinite(best_gap[i])])
            vleads = list(best_vlead[i][np.isfinite(best_gap[i])])
            for g_cw, waiting_only in cw_gaps.get(i, []):
                if waiting_only and (g_cw < vv * vv / (2.0 * b) + 2.0 or keys[i][0] == 0):
                    continue  # cannot stop comfortably for a pedestrian still on the kerb
                gaps.append(g_cw)
                vleads.append(0.0)
            g_box = self._box_entry_gap(i, vehicles, P, Hd, keys)
            if g_box is not None:
                gaps.append(g_box)
                vleads.append(0.0)
            # stop line
            stop = self._stop_line_gap(v)
            if stop is not None:
                lane_pos, gap = stop
                if gap < v.min_gap_m + 1.0 and vv < 0.3:
                    v.stop_timer_s += dt_s
                    if v.stop_timer_s >= 1.0 and (self._junction_clear(v, vehicles, P, V) or v.stop_timer_s > 20.0):
                        v.stop_done.add(lane_pos)
                        v.stop_timer_s = 0.0
                        stop = None
                if stop is not None:
                    gaps.append(gap)
                    vleads.append(0.0)
            # end of the world for the ego
            if v.is_ego:
                gaps.append(v.path.length_m - v.s_m - v.extent_m[0] / 2.0 - 1.0)
                vleads.append(0.0)
            a = a_free
            if gaps:
                g = np.maximum(np.array(gaps), 0.1)
                vl = np.array(vleads)
                s_star = v.min_gap_m + np.maximum(0.0, vv * v.headway_s + vv * (vv - vl) / (2.0 * np.sqrt(a_max * b)))
                a_int = a_max * (1.0 - (vv / v0) ** 4 - (s_star / g) ** 2)
                a = min(a, float(a_int.min()))
            accels[i] = a
        return accels

    def _box_span(self, v: Vehicle) -> tuple[float, float] | None:
        """Route arc lengths (entry, exit) of the vehicle centre through the junction box, from
        the vehicle's current position on (None when the route ahead does not enter it)."""
        cache = self._span_cache
        key = (id(v), v.s_m)
        if key not in cache:
            cache[key] = self._compute_box_span(v)
        return cache[key]

    def _compute_box_span(self, v: Vehicle) -> tuple[float, float] | None:
        w = self.world
        s_grid = np.arange(v.s_m, min(v.s_m + 80.0, v.path.length_m), 0.5)
        if s_grid.size == 0:
            return None
        (xy, _) = v.path.at(s_grid)
        inside = np.max(np.abs(xy - w.junction_centre_m), axis=1) < w.junction_half_m
        if not inside.any():
            return None
        k0 = int(np.argmax(inside))
        after = ~inside[k0:]
        k1 = k0 + (int(np.argmax(after)) if after.any() else len(after))
        return float(s_grid[k0]), float(s_grid[min(k1, len(s_grid) - 1)])

    def _box_entry_gap(self, i: int, vehicles, P, Hd, keys) -> float | None:
        """Gap (m, front bumper) to the junction box edge when entering now would conflict with a
        vehicle inside it or one entering first; None when clear or not approaching the box."""
        w = self.world
        if w.junction_centre_m is None:
            return None
        v = vehicles[i]
        span = self._box_span(v)
        if span is None or span[0] <= v.s_m + 1e-6:
            return None  # no junction ahead, or already inside
        gap = span[0] - (v.s_m + v.extent_m[0] / 2.0) - 0.5
        if gap > 12.0 or gap < -v.extent_m[0] / 2.0:
            return None
        mine, _ = v.path.at(np.arange(span[0], span[1] + 0.5, 1.0))
        for j, o in enumerate(vehicles):
            if o is v:
                continue
            if np.cos(Hd[i] - Hd[j]) > 0.95 and np.linalg.norm(P[j] - P[i]) < 40.0:
                continue  # same direction (following / parallel lanes): IDM handles it
            o_span = self._box_span(o)
            if o_span is None:
                continue
            inside = o_span[0] <= o.s_m + 1e-6
            if not inside:
                o_gap = o_span[0] - (o.s_m + o.extent_m[0] / 2.0)
                if not (o_gap < o.speed_mps * 2.0 + 3.0 and keys[j] < keys[i]):
                    continue
            theirs, _ = o.path.at(np.arange(max(o.s_m - o.extent_m[0] / 2.0, 0.0), o_span[1] + o.extent_m[0] / 2.0 + 0.5, 1.0))
            d = np.min(np.linalg.norm(mine[:, None, :] - theirs[None, :, :], axis=-1))
            if d < 0.5 * (v.extent_m[1] + o.extent_m[1]) + 0.8:
                return gap
        return None

    def _priority_keys(self, vehicles, P) -> list[tuple]:
        w = self.world
        keys = []
        for i, v in enumerate(vehicles):
            if w.junction_centre_m is None:
                keys.append((1, 0.0, v.agent_id))
                continue
            rel = P[i] - w.junction_centre_m
            inside = float(np.max(np.abs(rel))) < w.junction_half_m + 0.5
            if inside:
                if v.entered_s is None:
                    v.entered_s = self.time_s
                keys.append((0, v.entered_s, v.agent_id))
            else:
                v.entered_s = None
                keys.append((1, float(np.linalg.norm(rel)), v.agent_id))
        return keys

    def _crosswalk_state(self) -> dict[int, bool]:
        """Crosswalk index -> True if only waiting (kerb) pedestrians, False if someone is on it."""
        occ: dict[int, bool] = {}
        for p in self.peds:
            if not p.alive:
                continue
            ci = self._edge_to_crosswalk.get(p.edge)
            if ci is not None:
                occ[ci] = False
                continue
            ci = self._edge_to_crosswalk.get(p.next_edge) if p.next_edge is not None else None
            if ci is not None:
                path = self._edge_path(p.edge, p.forward)
                if path.length_m - path.project(p.xy_m)[0] < 1.5:
                    occ.setdefault(ci, True)
        return occ

    def _crosswalk_gaps(self, vehicles, Q, ds) -> dict[int, list[tuple[float, bool]]]:
        """Per vehicle: (gap from the front bumper to an occupied crosswalk zone, waiting_only)."""
        out: dict[int, list[tuple[float, bool]]] = {}
        occ = self._crosswalk_state()
        for ci, waiting_only in occ.items():
            c, t, n, half_along, half_across = self._cw_geom[ci]
            rel = Q - c
            along = np.abs(rel[..., 0] * t[0] + rel[..., 1] * t[1])
            across = np.abs(rel[..., 0] * n[0] + rel[..., 1] * n[1])
            inside = (along < half_along + 0.8) & (across < half_across + 0.3) & np.isfinite(ds)
            for i in np.nonzero(inside.any(axis=1))[0]:
                k0 = int(np.argmax(inside[i]))
                if k0 == 0:
                    continue  # already in the zone: clear it
                out.setdefault(int(i), []).append((float(ds[i, k0] - vehicles[i].extent_m[0] / 2.0), waiting_only))
        return out

    def _stop_line_gap(self, v: Vehicle):
        """(route position, gap m from the front bumper) of the next pending stop line, or None."""
        idx = _lane_index(v)
        for pos in range(idx, len(v.route)):
            lane = self.world.lanes[v.route[pos]]
            if lane.stop_at_end and (v.route[pos], v.lane_starts_m[pos]) not in v.stop_done:
                stop_s = v.lane_starts_m[pos] + lane.path.length_m - (SIDEWALK_WIDTH_M + 0.8)
                gap = stop_s - (v.s_m + v.extent_m[0] / 2.0)
                if gap < -3.0:
                    return None
                if gap > 70.0:
                    return None
                return (v.route[pos], v.lane_starts_m[pos]), gap
        return None

    def _crossing_clear(self, edge: int, P: np.ndarray, V: np.ndarray, E: np.ndarray, nv: int) -> bool:
        """True when no vehicle is on the crosswalk of ``edge`` or reaches it within ~4 s."""
        c, t, n, half_along, half_across = self._cw_geom[self._edge_to_crosswalk[edge]]
        for j in range(nv):
            rel = P[j] - c
            along = abs(float(rel @ t))
            across = abs(float(rel @ n))
            ext = 0.5 * float(np.hypot(E[j, 0], E[j, 1]))
            if along < half_along + ext + 0.5 and across < half_across + ext:
                return False
            speed = float(np.linalg.norm(V[j]))
            if speed > 0.5 and across < half_across + 2.0 and along < 60.0:
                closing = -float(V[j] @ t) * np.sign(float(rel @ t))
                if closing > 0.5 and (along - half_along - ext) / closing < 4.0:
                    return False
            if speed > 0.5 and along < half_along + 12.0 and across < half_across + 12.0:
                return False  # turning traffic close to the crossing
        return True

    def _step_peds(self, peds, P, Hd, V, E, nv, dt_s) -> None:
        sp = CLASS_SPECS["pedestrian"]
        for k, p in enumerate(peds):
            me = nv + k
            path = self._edge_path(p.edge, p.forward)
            s_proj, _ = path.project(p.xy_m)
            if s_proj >= path.length_m - 0.35:
                if p.next_edge is None:
                    p.alive = False
                    continue
                p.edge, p.forward = p.next_edge, p.next_forward
                p.next_edge, p.next_forward = self._choose_next_edge(p.edge, p.forward)
                path = self._edge_path(p.edge, p.forward)
                s_proj, p.lateral_m = path.project(p.xy_m)  # offset from the new edge: no jump
            target_speed = p.desired_speed_mps
            remaining = path.length_m - s_proj
            if (p.next_edge is not None and self.world.walk_edges[p.next_edge].kind == "crosswalk"
                    and self.world.walk_edges[p.edge].kind != "crosswalk" and remaining < 1.2):
                if not self._crossing_clear(p.next_edge, P, V, E, nv):
                    target_speed = 0.0
            # avoidance: agents ahead in the walking cone
            c, s = np.cos(p.heading_rad), np.sin(p.heading_rad)
            rel = P - p.xy_m
            fwd = c * rel[:, 0] + s * rel[:, 1]
            lat = -s * rel[:, 0] + c * rel[:, 1]
            lat_lim = np.where(np.arange(len(P)) < nv, 0.5 + E.max(axis=1) / 2.0, 1.2)
            is_veh = np.arange(len(P)) < nv
            near = (np.where(is_veh, fwd > -0.5 * E.max(axis=1), fwd > 0.05)) & (fwd < 5.0 + E.max(axis=1) / 2.0) & (np.abs(lat) < lat_lim)
            near[me] = False
            lat_target = 0.0
            if p.blocked_s > 3.0:
                near[nv:] = False  # squeeze past other pedestrians after waiting
            blocked = False
            for j in np.nonzero(near)[0]:
                if j < nv:
                    # a vehicle across the path: distance to its footprint
                    cj, sj = np.cos(Hd[j]), np.sin(Hd[j])
                    rl = p.xy_m + 0.8 * np.array([c, s]) - P[j]
                    lx = abs(cj * rl[0] + sj * rl[1]) - E[j, 0] / 2
                    ly = abs(-sj * rl[0] + cj * rl[1]) - E[j, 1] / 2
                    if float(np.hypot(max(lx, 0.0), max(ly, 0.0))) < 0.35:
                        target_speed = 0.0
                        blocked = True
                    continue
                dist_clear = fwd[j] - 0.5 * (E[j].max() + p.extent_m.max())
                centre_clear = float(np.hypot(rel[j, 0], rel[j, 1])) - 0.5 * (E[j].max() + p.extent_m.max())
                standing = float(np.hypot(V[j, 0], V[j, 1])) < 0.1
                if centre_clear < 0.35 and (standing or p.agent_id > peds[j - nv].agent_id):
                    target_speed = 0.0  # about to touch: the younger agent gives way
                    blocked = True
                cos_rel = float(np.cos(Hd[j] - p.heading_rad))
                if cos_rel > 0.7:  # walking the same way: follow
                    if dist_clear < 0.8:
                        target_speed = min(target_speed, max(0.0, float(np.dot(V[j], [c, s]))))
                else:  # oncoming or crossing: keep right and slow down (never wait: no deadlocks)
                    lat_target = -0.9 if lat[j] >= -0.2 else 0.4
                    target_speed = min(target_speed, 0.7)
            if blocked or 3.0 < p.blocked_s < 5.0:
                p.blocked_s += dt_s
            else:
                p.blocked_s = 0.0
            half_w = self.world.walk_edges[p.edge].half_width_m
            ramp = float(np.clip(min(s_proj, remaining) / 0.5, 0.0, 1.0))
            lim = half_w * ramp
            if lat_target != 0.0:
                p.avoid_lat_m, p.avoid_timer_s = lat_target, 2.5
            elif p.avoid_timer_s > 0.0:
                p.avoid_timer_s -= dt_s
                lat_target = p.avoid_lat_m  # hold the side until well past each other
            p.lateral_target_m = float(np.clip(lat_target, -lim, lim))
            step = 0.8 * dt_s
            # rate-limited also when the ramp narrows towards a node (a hard clip there was a side jump)
            new_lat = float(p.lateral_m + np.clip(p.lateral_target_m - p.lateral_m, -step, step))
            (_,), (h_here,) = path.at([s_proj])
            # side-step directly (also while standing), then steer along the shifted path
            p.xy_m = p.xy_m + (new_lat - p.lateral_m) * np.array([-np.sin(h_here), np.cos(h_here)])
            p.lateral_m = new_lat
            # carrot on the current and next edge
            look = 1.5
            if s_proj + look <= path.length_m or p.next_edge is None:
                (carrot,), (hc,) = path.at([s_proj + look])
            else:
                npath = self._edge_path(p.next_edge, p.next_forward)
                (carrot,), (hc,) = npath.at([s_proj + look - path.length_m])
            carrot = carrot + p.lateral_m * np.array([-np.sin(hc), np.cos(hc)])
            desired_h = float(np.arctan2(carrot[1] - p.xy_m[1], carrot[0] - p.xy_m[0]))
            dh = float(np.angle(np.exp(1j * (desired_h - p.heading_rad))))
            max_rate = 2.0
            p.heading_rad = float(np.angle(np.exp(1j * (p.heading_rad + np.clip(dh, -max_rate * dt_s, max_rate * dt_s)))))
            if abs(dh) > 1.2:
                target_speed = min(target_speed, 0.4)
            dv = target_speed - p.speed_mps
            p.speed_mps = float(max(0.0, p.speed_mps + np.clip(dv, -sp.max_decel_mps2 * dt_s, sp.max_accel_mps2 * dt_s)))
            p.xy_m = p.xy_m + p.speed_mps * dt_s * np.array([np.cos(p.heading_rad), np.sin(p.heading_rad)])
            s_new, lat_new = path.project(p.xy_m)
            max_lat = half_w + 0.3
            if abs(lat_new) > max_lat and 0.0 < s_new < path.length_m:
                (q,), (hq,) = path.at([s_new])
                p.xy_m = q + np.sign(lat_new) * max_lat * np.array([-np.sin(hq), np.cos(hq)])


def _lane_change_offset(v: Vehicle) -> tuple[float, float]:
    """Lateral offset (m, + left) from the route's lane during a lane change and its rate (m/s):
    a half-cosine from ``lc_lat0_m`` to zero over ``lc_duration_s``."""
    if v.lc_duration_s <= 0:
        return 0.0, 0.0
    u = min(v.lc_elapsed_s / v.lc_duration_s, 1.0)
    off = v.lc_lat0_m * 0.5 * (1.0 + np.cos(np.pi * u))
    rate = -v.lc_lat0_m * 0.5 * np.pi * np.sin(np.pi * u) / v.lc_duration_s
    return float(off), float(rate)


def _side_of(path: Path, xy_m: np.ndarray) -> int:
    """+1 when ``path`` lies to the left of a point heading along it, -1 to the right."""
    _, lat = path.project(xy_m)
    return 1 if lat < 0 else -1


def _lane_index(v: Vehicle) -> int:
    """Index in ``v.route`` of the lane under the vehicle centre."""
    idx = 0
    for i, s0 in enumerate(v.lane_starts_m):
        if v.s_m >= s0:
            idx = i
    return idx


def _agent_colour(agent_id: int, cls: str) -> tuple[float, float, float]:
    """Deterministic body colour per agent (RGB 0..255)."""
    h = (agent_id * 2654435761) % 2**32
    r, g, b = (h & 255), (h >> 8) & 255, (h >> 16) & 255
    if cls == "pedestrian":
        return (60 + r % 150, 40 + g % 120, 40 + b % 150)
    if cls == "cyclist":
        return (200, 60 + g % 100, 40)
    if cls == "bus":
        return (200, 170, 40)
    if cls == "truck":
        return (180 + r % 60, 180 + g % 60, 185)
    return (30 + r % 200, 30 + g % 200, 30 + b % 200)
