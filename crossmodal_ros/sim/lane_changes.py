"""Lane changes and vehicle signals: a change is signalled, gap-checked, then driven as a
half-cosine lateral move onto the adjacent lane; turn indicators (towards lane changes and the
next turning connector) and brake lights become ``BoxSet.lamps`` bits for the RGB camera.

``LaneChanges`` is a mixin of ``sim.agents.Traffic`` (it uses the traffic's world, rng,
vehicles and clock).
"""

from __future__ import annotations

import numpy as np

from crossmodal_ros.sim.boxes import LAMP_BRAKE, LAMP_LEFT, LAMP_RIGHT
from crossmodal_ros.sim.paths import Path
from crossmodal_ros.sim.vehicles import Vehicle, lane_index, route_path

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


class LaneChanges:
    """Lane-change and signal methods of ``Traffic``."""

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
            if o.lc_target == target or (o.lc_duration_s > 0 and o.route[lane_index(o)] == target):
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
        li = lane_index(v)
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
        v.path, v.lane_starts_m = route_path([lane.path])
        v.s_m = s_new
        v.lc_lat0_m = lat - v.lateral_m
        v.lc_elapsed_s = 0.0
        v.lc_duration_s = float(self.rng.uniform(*LANE_CHANGE_DURATION_S))
        v.stop_done = set()
        self._extend_route(v)

    def _intent_lane(self, v: Vehicle) -> int | None:
        """An adjacent lane whose junction successors include ``v``'s intended turn when the
        current lane's do not (a left turn leaves from the left lane), else None."""
        lane = self.world.lanes[v.route[lane_index(v)]]
        if v.intent is None or lane.kind != "lane" or not lane.successors:
            return None
        turns = {self.world.lanes[j].turn for j in lane.successors}
        if v.intent in turns:
            return None
        for a in lane.adjacent:
            if v.intent in {self.world.lanes[j].turn for j in self.world.lanes[a].successors}:
                return int(a)
        return None

    def _update_indicator(self, v: Vehicle) -> None:
        """Indicator: towards a signalled or running lane change, else towards the turn of the
        next turning connector within ``INDICATOR_LEAD_M`` (or the one being driven)."""
        want = 0
        if v.lc_target is not None:
            want = side_of(self.world.lanes[v.lc_target].path, self.vehicle_pose(v)[0])
        elif v.lc_duration_s > 0:
            want = 1 if v.lc_lat0_m < 0 else -1
        else:
            li = lane_index(v)
            for pos in range(li, len(v.route)):
                lane = self.world.lanes[v.route[pos]]
                if v.lane_starts_m[pos] - v.s_m > INDICATOR_LEAD_M:
                    break
                if lane.kind == "connector" and lane.turn in ("left", "right"):
                    want = 1 if lane.turn == "left" else -1
                    break
        if want != v.indicator:
            v.indicator, v.indicator_since_s = want, self.time_s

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


def lane_change_offset(v: Vehicle) -> tuple[float, float]:
    """Lateral offset (m, + left) from the route's lane during a lane change and its rate (m/s):
    a half-cosine from ``lc_lat0_m`` to zero over ``lc_duration_s``."""
    if v.lc_duration_s <= 0:
        return 0.0, 0.0
    u = min(v.lc_elapsed_s / v.lc_duration_s, 1.0)
    off = v.lc_lat0_m * 0.5 * (1.0 + np.cos(np.pi * u))
    rate = -v.lc_lat0_m * 0.5 * np.pi * np.sin(np.pi * u) / v.lc_duration_s
    return float(off), float(rate)


def side_of(path: Path, xy_m: np.ndarray) -> int:
    """+1 when ``path`` lies to the left of a point heading along it, -1 to the right."""
    _, lat = path.project(xy_m)
    return 1 if lat < 0 else -1

