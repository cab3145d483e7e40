"""Traffic: vehicles (IDM car following on the lane graph, turning, lane changes, stop lines,
yielding, turn indicators and brake lights), pedestrians (walkway graph, crosswalk gap
acceptance, collision avoidance), cyclists (lane edges) and the ego vehicle. States are in
``odom`` (m, rad, m/s); ``step(dt_s)`` integrates.

``Traffic`` holds the population (spawning, poses, states, boxes) and the step; the behaviour
lives by concept in ``sim.vehicle_dynamics`` (longitudinal control), ``sim.lane_changes``
(lane changes, indicators, brake lights) and ``sim.pedestrians``; the agent types in
``sim.agent_classes`` and ``sim.vehicles``.

Vehicle positions are box centres; the ego's ``base_link`` is its rear axle,
``EGO_REAR_AXLE_TO_CENTRE_M`` behind the box centre. Randomness comes only from the
``numpy.random.Generator`` given at construction.
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.core.types import AGENT_CLASSES, CLASS_ID
from crossmodal_ros.sim.agent_classes import (
    CLASS_LABEL,
    CLASS_SPECS,
    ClassSpec,
    agent_colour,
)
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.lane_changes import (
    BLINK_ON_S,
    BLINK_PERIOD_S,
    LANE_CHANGE_SIGNAL_S,
    LaneChanges,
    lane_change_offset,
)
from crossmodal_ros.sim.paths import Path
from crossmodal_ros.sim.pedestrians import Pedestrian, PedestrianDynamics
from crossmodal_ros.sim.vehicle_dynamics import VehicleDynamics
from crossmodal_ros.sim.vehicles import (
    EGO_EXTENT_M,
    EGO_REAR_AXLE_TO_CENTRE_M,
    TURN_WEIGHTS,
    Vehicle,
    lane_index,
    route_path,
)
from crossmodal_ros.sim.world import World

__all__ = ["BLINK_ON_S", "BLINK_PERIOD_S", "CLASS_LABEL", "CLASS_SPECS", "ClassSpec", "EGO_EXTENT_M",
           "EGO_REAR_AXLE_TO_CENTRE_M", "LANE_CHANGE_SIGNAL_S", "Pedestrian", "Traffic", "Vehicle", "lane_index"]


class Traffic(VehicleDynamics, LaneChanges, PedestrianDynamics):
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
        path, starts = route_path([lane.path])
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
            veh.path, veh.lane_starts_m = route_path([self.world.lanes[i].path for i in veh.route])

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

    def vehicle_pose(self, v: Vehicle) -> tuple[np.ndarray, float]:
        (xy,), (h,) = v.path.at([v.s_m])
        lc_off, lc_rate = lane_change_offset(v)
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
        return float(rear[0]), float(rear[1]), float(wrap_angle(h)), float(self.ego.speed_mps)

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
            "x_m": arr[:, 2], "y_m": arr[:, 3], "yaw_rad": wrap_angle(arr[:, 4]),
            "vx_mps": arr[:, 5], "vy_mps": arr[:, 6], "length_m": arr[:, 7], "width_m": arr[:, 8], "height_m": arr[:, 9],
        }

    def boxes(self) -> BoxSet:
        """Boxes of all alive agents except the ego (for the sensors)."""
        st = self.agent_states()
        n = len(st["agent_id"])
        labels = np.array([CLASS_LABEL[AGENT_CLASSES[c]] for c in st["class_id"]], np.uint8)
        rgb = np.array([agent_colour(int(i), AGENT_CLASSES[c]) for i, c in zip(st["agent_id"], st["class_id"])]).reshape(-1, 3)
        half = np.stack([st["length_m"], st["width_m"], st["height_m"]], axis=1) / 2.0
        centre = np.stack([st["x_m"], st["y_m"], half[:, 2]], axis=1)
        refl = np.where(st["class_id"] == CLASS_ID["pedestrian"], 0.3, 0.7)
        lamps = self._lamps(st["agent_id"])
        return BoxSet(centre, st["yaw_rad"].copy(), half, labels, rgb.astype(float), refl, st["agent_id"].copy(),
                      lamps) if n else BoxSet.empty()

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

