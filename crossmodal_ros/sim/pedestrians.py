"""Pedestrians on the walk graph: edge choice (crosswalks preferred), crosswalk gap acceptance,
avoidance of vehicles and other pedestrians, lateral side-stepping.

``PedestrianDynamics`` is a mixin of ``sim.agents.Traffic`` (it uses the traffic's world, rng
and pedestrians).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.geometry import wrap_angle
from crossmodal_ros.sim.agent_classes import CLASS_SPECS
from crossmodal_ros.sim.paths import Path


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



class PedestrianDynamics:
    """Pedestrian methods of ``Traffic``."""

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
            dh = float(wrap_angle(desired_h - p.heading_rad))
            max_rate = 2.0
            p.heading_rad = float(wrap_angle(p.heading_rad + np.clip(dh, -max_rate * dt_s, max_rate * dt_s)))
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

