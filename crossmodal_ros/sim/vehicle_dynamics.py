"""Longitudinal vehicle control: IDM car following on the route lookahead, with obstacles
(agents and constant-velocity ghosts of crossing movers), junction priority, crosswalks, stop
lines and the curvature speed limit.

``VehicleDynamics`` is a mixin of ``sim.agents.Traffic`` (it uses the traffic's world,
pedestrians and clock).
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.sim.agent_classes import CLASS_SPECS
from crossmodal_ros.sim.lane_changes import lane_change_offset
from crossmodal_ros.sim.vehicles import Vehicle, lane_index
from crossmodal_ros.sim.world import SIDEWALK_WIDTH_M

LOOKAHEAD_SAMPLES = 48


class VehicleDynamics:
    """Acceleration methods of ``Traffic``."""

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
            lane = w.lanes[o.route[lane_index(o)]]
            if lane.kind == "lane" and lane.successors and not lane.stop_at_end and lane.arm != my_arm:
                lane_end = o.lane_starts_m[lane_index(o)] + lane.path.length_m
                dist = lane_end - o.s_m
                if dist < 60.0 and dist / max(o.speed_mps, 0.5) < 4.5:
                    return False
            if lane.kind == "connector" and lane.arm != my_arm:
                return False
        return True

    def _vehicle_accels(self, vehicles, P, Hd, V, E, is_ped, dt_s) -> np.ndarray:
        """IDM acceleration (m/s^2) of every vehicle; ``P, Hd, V, E`` are positions, headings,
        velocities and footprint extents of all agents (vehicles first, then pedestrians)."""
        self._span_cache = {}  # _box_span per vehicle: positions do not change within this call
        ds, Q, HQ, KQ = self._lookahead(vehicles)
        best_gap, best_vlead = self._obstacle_gaps(vehicles, ds, Q, HQ, P, Hd, V, E, is_ped)
        keys = self._priority_keys(vehicles, P)
        self._apply_priorities(best_gap, keys, P, Hd, len(vehicles))
        cw_gaps = self._crosswalk_gaps(vehicles, Q, ds)
        accels = np.zeros(len(vehicles))
        for i, v in enumerate(vehicles):
            gaps = list(best_gap[i][np.isfinite(best_gap[i])])
            vleads = list(best_vlead[i][np.isfinite(best_gap[i])])
            for g, vl in self._fixed_gaps(i, v, vehicles, P, Hd, V, keys, cw_gaps, dt_s):
                gaps.append(g)
                vleads.append(vl)
            accels[i] = _idm(v, KQ[i], ds[i], gaps, vleads)
        return accels

    def _lookahead(self, vehicles):
        """Route samples ahead of each vehicle: distance from its centre ``ds`` (nv, K) (inf past
        the route end), positions ``Q`` (nv, K, 2), headings ``HQ`` and curvatures ``KQ``."""
        nv = len(vehicles)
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
            lat = v.lateral_m + lane_change_offset(v)[0]  # mid-lane-change: look ahead where it is
            if lat:
                q = q + lat * np.stack([-np.sin(h), np.cos(h)], axis=1)
            Q[i], HQ[i] = q, h
            KQ[i] = v.path.curvature_at(v.s_m + d)
            # beyond the route end: no samples
            ds[i] = np.where(v.s_m + d <= v.path.length_m + 1e-6, d, np.inf)
        return ds, Q, HQ, KQ

    def _obstacle_gaps(self, vehicles, ds, Q, HQ, P, Hd, V, E, is_ped):
        """Gap (m, bumper to obstacle) from each vehicle to each agent in its lookahead corridor
        (inf: none) and that agent's speed along the route (the IDM leader speed)."""
        nv = len(vehicles)
        na = P.shape[0]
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
            my_w = np.array([v.extent_m[1] + 2.0 * abs(lane_change_offset(v)[0]) for v in vehicles])[:, None]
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
        return best_gap, best_vlead

    @staticmethod
    def _apply_priorities(best_gap, keys, P, Hd, nv) -> None:
        """In place: crossing conflicts between vehicles follow a strict priority order (inside
        the junction first, by entry time; then by distance to it) so waiting never forms a
        cycle; of two same-direction vehicles seeing each other only the rear one follows."""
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

    def _fixed_gaps(self, i, v, vehicles, P, Hd, V, keys, cw_gaps, dt_s) -> list[tuple[float, float]]:
        """(gap m, leader speed 0) of vehicle ``i``'s standing obstacles: occupied crosswalks,
        a blocked junction box, a pending stop line (released after 1 s of standing when the
        junction is clear) and, for the ego, the end of the world."""
        b = CLASS_SPECS[v.cls].comfort_decel_mps2
        vv = v.speed_mps
        out = []
        for g_cw, waiting_only in cw_gaps.get(i, []):
            if waiting_only and (g_cw < vv * vv / (2.0 * b) + 2.0 or keys[i][0] == 0):
                continue  # cannot stop comfortably for a pedestrian still on the kerb
            out.append((g_cw, 0.0))
        g_box = self._box_entry_gap(i, vehicles, P, Hd, keys)
        if g_box is not None:
            out.append((g_box, 0.0))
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
                out.append((gap, 0.0))
        if v.is_ego:
            out.append((v.path.length_m - v.s_m - v.extent_m[0] / 2.0 - 1.0, 0.0))
        return out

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
        idx = lane_index(v)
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


def _idm(v: Vehicle, curvature_1pm: np.ndarray, ds: np.ndarray, gaps: list[float], vleads: list[float]) -> float:
    """IDM acceleration of ``v`` towards its desired speed, capped by the curvature speed limit
    along the lookahead (``curvature_1pm``, ``ds`` as in ``_lookahead``), against ``gaps`` (m)
    to leaders moving at ``vleads`` (m/s)."""
    sp = CLASS_SPECS[v.cls]
    a_max, b = sp.max_accel_mps2, sp.comfort_decel_mps2
    vv = v.speed_mps
    curv = np.abs(curvature_1pm) + 1e-6
    v_curve = np.sqrt(sp.max_lateral_accel_mps2 / curv)
    fin = np.isfinite(ds)
    v_allow = np.sqrt(v_curve[fin] ** 2 + 2.0 * b * np.maximum(ds[fin] - v.extent_m[0] / 2.0, 0.0))
    v0 = max(0.5, min(v.desired_speed_mps, float(v_allow.min()) if v_allow.size else v.desired_speed_mps))
    a = a_max * (1.0 - (vv / v0) ** 4)
    if gaps:
        g = np.maximum(np.array(gaps), 0.1)
        vl = np.array(vleads)
        s_star = v.min_gap_m + np.maximum(0.0, vv * v.headway_s + vv * (vv - vl) / (2.0 * np.sqrt(a_max * b)))
        a_int = a_max * (1.0 - (vv / v0) ** 4 - (s_star / g) ** 2)
        a = min(a, float(a_int.min()))
    return a
