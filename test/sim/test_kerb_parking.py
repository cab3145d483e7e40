"""``Scenario(kerb_parking=True)`` / ``build_world(parking_lane_m=...)``: the parked cars stand in
a parking lane between the outer traffic lane and the kerb."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crossmodal_ros.sim.recording import PARKED_AGENT_ID_BASE, Scenario, generate_recording
from crossmodal_ros.sim.world import (CAR, LANE_WIDTH_M, PARKED_SHARE_TRACKED, PARKING_LANE_WIDTH_M, ROAD, SIDEWALK,
                                      build_world)


def _straight(parking_lane_m: float, seed: int = 3):
    return build_world("straight", np.random.default_rng(seed), PARKED_SHARE_TRACKED, parking_lane_m)


@pytest.fixture(scope="module")
def kerb_world():
    return _straight(PARKING_LANE_WIDTH_M)


def test_parked_cars_stand_in_the_middle_of_the_parking_lane(kerb_world):
    """The straight road runs along x through y = 0: a parking lane's centre is at
    |y| = n * 3.5 + 2.2 / 2."""
    boxes = kerb_world.static_boxes
    cars = boxes.label == CAR
    assert cars.sum() >= 4
    lane_edge_m = kerb_world.lanes_per_direction * LANE_WIDTH_M
    np.testing.assert_allclose(np.abs(boxes.centre_m[cars, 1]), lane_edge_m + PARKING_LANE_WIDTH_M / 2, atol=1e-9)


def test_parked_cars_face_the_traffic_of_their_side(kerb_world):
    """Right-hand traffic: on the y < 0 side the lanes run towards +x (yaw 0)."""
    boxes = kerb_world.static_boxes
    cars = boxes.label == CAR
    y, yaw = boxes.centre_m[cars, 1], boxes.yaw_rad[cars]
    np.testing.assert_allclose(np.cos(yaw[y < 0]), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.cos(yaw[y > 0]), -1.0, atol=1e-9)


def test_the_kerb_moves_out_by_the_parking_lane(kerb_world):
    lane_edge_m = kerb_world.lanes_per_direction * LANE_WIDTH_M
    x = np.linspace(-40.0, 40.0, 9)

    def labels(y):
        return kerb_world.raster.label_at(np.stack([x, np.full_like(x, y)], -1))

    for side in (-1.0, 1.0):
        assert (labels(side * (lane_edge_m + 1.0)) == ROAD).all()  # the parking lane is carriageway
        assert (labels(side * (lane_edge_m + PARKING_LANE_WIDTH_M + 1.0)) == SIDEWALK).all()


def test_parked_cars_keep_clear_of_the_zebras(kerb_world):
    boxes = kerb_world.static_boxes
    cars = boxes.label == CAR
    assert kerb_world.crosswalks
    for cw in kerb_world.crosswalks:
        along_m = np.abs(boxes.centre_m[cars, 0] - cw.centre_m[0])
        assert along_m.min() > 4.5


def test_the_traffic_lanes_do_not_move():
    """The parking lane is added outside the traffic lanes (on a road without a junction the lanes
    are the same; at a junction the box grows with the kerb)."""
    plain, kerb = _straight(0.0), _straight(PARKING_LANE_WIDTH_M)
    assert len(plain.lanes) == len(kerb.lanes)
    for a, b in zip(plain.lanes, kerb.lanes):
        np.testing.assert_array_equal(a.path.xy_m, b.path.xy_m)


def test_kerb_parking_at_a_junction_keeps_the_cars_on_the_carriageway():
    world = build_world("four_way", np.random.default_rng(8), PARKED_SHARE_TRACKED, PARKING_LANE_WIDTH_M)
    boxes = world.static_boxes
    cars = boxes.label == CAR
    assert cars.sum() >= 4
    assert (world.raster.label_at(boxes.centre_m[cars, :2]) == ROAD).all()
    # and outside the junction box, where the traffic turns
    assert (np.max(np.abs(boxes.centre_m[cars, :2]), axis=1) > world.junction_half_m).all()


def test_kerb_parked_cars_are_tracked_agents():
    sc = Scenario(4000005, camera=False, parked_agents=True, kerb_parking=True)
    cars = sc.world.static_boxes.label == CAR
    assert len(sc.parked["agent_id"]) == cars.sum() > 0
    fs = sc.observe()
    assert (fs.states["agent_id"] >= PARKED_AGENT_ID_BASE).any()


def test_scenario_json_records_the_parking_lane(tmp_path):
    on = generate_recording(tmp_path / "on", seed=4, duration_s=0.2, camera=False, parked_agents=True,
                            kerb_parking=True)
    off = generate_recording(tmp_path / "off", seed=4, duration_s=0.2, camera=False)
    assert json.loads(on.scenario_path.read_text())["parking_lane_m"] == PARKING_LANE_WIDTH_M
    assert "parking_lane_m" not in json.loads(off.scenario_path.read_text())
