"""``Scenario(parked_agents=True)``: the parked cars are tracked agents that never move."""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.sim.recording import PARKED_AGENT_ID_BASE, GroundTruthLog, Scenario
from crossmodal_ros.sim.world import CAR


def _run(sc: Scenario, frames: int) -> list:
    out = []
    for _ in range(frames):
        out.append(sc.observe())
        sc.advance()
    return out


def test_default_scenario_has_no_parked_agents():
    sc = Scenario(4000005, camera=False)
    assert sc.parked is None
    assert (sc.world.static_boxes.source_id == -1).all()
    fs = sc.observe()
    assert (fs.states["agent_id"] < PARKED_AGENT_ID_BASE).all()


def test_parked_states_are_the_parked_car_boxes():
    sc = Scenario(4000005, camera=False, parked_agents=True)
    boxes, parked = sc.world.static_boxes, sc.parked
    cars = boxes.label == CAR
    assert cars.sum() == len(parked["agent_id"]) > 0
    np.testing.assert_array_equal(boxes.source_id[cars], parked["agent_id"])
    assert (boxes.source_id[~cars] == -1).all()
    np.testing.assert_array_equal(parked["agent_id"], PARKED_AGENT_ID_BASE + np.arange(cars.sum()))
    assert (parked["class_id"] == CLASS_ID["car"]).all()
    np.testing.assert_allclose(parked["x_m"], boxes.centre_m[cars, 0])
    np.testing.assert_allclose(parked["length_m"], 2 * boxes.half_extent_m[cars, 0])
    assert (parked["vx_mps"] == 0).all() and (parked["vy_mps"] == 0).all()


def test_parked_cars_are_tracked_and_never_move():
    sc = Scenario(4000005, camera=False, parked_agents=True)
    frames = _run(sc, 30)
    log = GroundTruthLog()
    for fs in frames:
        log.add(fs)
    gt = log.arrays()
    parked_rows = gt["agent_id"] >= PARKED_AGENT_ID_BASE
    assert parked_rows.any()
    for aid in np.unique(gt["agent_id"][parked_rows])[:5]:
        rows = gt["agent_id"] == aid
        assert np.ptp(gt["x_m"][rows]) == 0 and np.ptp(gt["y_m"][rows]) == 0
    tracked = gt["assoc_agent_id"] >= PARKED_AGENT_ID_BASE
    assert tracked.any(), "no parked car was ever tracked (a parked car must not occlude itself)"


def test_parked_agents_leave_the_traffic_alone():
    """The traffic has its own random stream and the lanes do not depend on the verges."""
    plain = _run(Scenario(4000005, camera=False), 20)[-1]
    with_parked = _run(Scenario(4000005, camera=False, parked_agents=True), 20)[-1]
    moving = with_parked.states["agent_id"] < PARKED_AGENT_ID_BASE
    for key, values in plain.states.items():
        np.testing.assert_array_equal(with_parked.states[key][moving], values)
