"""The kinematic handoff's choice of agents and its paths, on hand-made tracks."""

import math

import numpy as np
import pytest

from crossmodal_ros.core.handoff import Handoff, handed_off, handoff_entry, handoff_from_checkpoint, kinematic_handoff
from crossmodal_ros.core.kalman_cv import ADAPTIVE_MEAS_FLOOR_M, kalman_cv_forecast
from crossmodal_ros.core.kalman_noise import load_kalman_noise
from crossmodal_ros.core.types import AGENT_CLASSES

DT, STEPS = 0.4, 10
CAR, PED = AGENT_CLASSES.index("car"), AGENT_CLASSES.index("pedestrian")


def noise_arrays():
    noise = load_kalman_noise().kalman_cv
    table = [getattr(noise, name) for name in AGENT_CLASSES]
    return np.array([n.meas_std_m for n in table]), np.array([n.accel_psd_m2ps3 for n in table])


def thresholds(short=(), **by_class) -> Handoff:
    return Handoff.from_classes(by_class, {name: True for name in short})


def test_agents_below_their_class_threshold_are_handed_off():
    estimate = np.array([0.03, 0.03, 0.2, 0.03])
    cls = np.array([CAR, PED, PED, CAR])
    any_valid = np.array([True, True, True, False])
    got = handed_off(estimate, np.zeros(4, bool), cls, any_valid, thresholds(car=0.05, pedestrian=0.02))
    np.testing.assert_array_equal(got, [True, False, False, False])  # the last has no valid step


def test_short_tracks_are_handed_off_only_where_their_class_says_so():
    estimate = np.array([0.2, 0.2, 0.2])
    short = np.array([True, True, False])
    cls = np.array([PED, CAR, PED])
    got = handed_off(estimate, short, cls, np.ones(3, bool), thresholds(short=("pedestrian",), pedestrian=0.03))
    np.testing.assert_array_equal(got, [True, False, False])


def test_an_infinite_threshold_takes_every_agent_of_the_class():
    got = handed_off(np.array([np.inf, 5.0]), np.zeros(2, bool), np.array([PED, CAR]), np.array([True, True]),
                     thresholds(pedestrian=math.inf))
    np.testing.assert_array_equal(got, [True, False])


def test_a_clean_track_gets_the_adaptive_filter_and_a_noisy_one_is_kept():
    t = np.arange(5, dtype=np.float64)
    clean = np.stack([1.5 * t, 0.0 * t], axis=-1)
    noisy = np.stack([1.5 * t + 0.4 * (-1) ** t, 0.4 * (-1) ** t], axis=-1)
    past = np.stack([clean, noisy])
    valid = np.ones((2, 5), bool)
    cls = np.array([CAR, CAR])
    meas, accel = noise_arrays()
    take, future = kinematic_handoff(past, valid, cls, DT, STEPS, meas, accel, thresholds(car=0.05))
    np.testing.assert_array_equal(take, [1.0, 0.0])
    want = kalman_cv_forecast(past[:1], valid[:1], cls[:1], DT, STEPS, load_kalman_noise().kalman_cv,
                              adaptive_floor_m=ADAPTIVE_MEAS_FLOOR_M)[:, 0]
    np.testing.assert_allclose(future, want, atol=1e-5)
    np.testing.assert_allclose(future[0, -1], [1.5 * (4 + STEPS), 0.0], atol=1e-3)  # a clean line: exact CV


def test_zero_thresholds_hand_off_nothing():
    past = np.zeros((3, 5, 2))
    take, future = kinematic_handoff(past, np.ones((3, 5), bool), np.zeros(3, int), DT, STEPS, *noise_arrays(),
                                     thresholds())
    assert not take.any() and future.shape == (0, STEPS, 2)


def test_a_track_too_short_for_an_estimate_is_handed_off_with_the_class_noise():
    """One observed triple: no noise estimate, so the filter keeps the class's fitted noise (the
    plain ``kalman_cv`` path) and only ``short_tracks`` hands it off."""
    past = np.zeros((1, 5, 2))
    past[0, 2:, 0] = [0.0, 1.0, 2.1]
    valid = np.array([[False, False, True, True, True]])
    meas, accel = noise_arrays()
    take, _ = kinematic_handoff(past, valid, np.array([PED]), DT, STEPS, meas, accel,
                                thresholds(pedestrian=meas[PED]))
    assert not take.any()  # its "estimate" is the class's own value, not below it
    take, future = kinematic_handoff(past, valid, np.array([PED]), DT, STEPS, meas, accel,
                                     thresholds(short=("pedestrian",)))
    want = kalman_cv_forecast(past, valid, np.array([PED]), DT, STEPS, load_kalman_noise().kalman_cv)[:, 0]
    assert take.all()
    np.testing.assert_allclose(future, want, atol=1e-5)


def test_checkpoint_entry_round_trips_and_unnamed_classes_get_no_handoff():
    ckpt = {"handoff": handoff_entry(thresholds(short=("pedestrian",), pedestrian=math.inf, car=0.05), "v2 val")}
    got = handoff_from_checkpoint(ckpt)
    assert got.below_m[PED] == math.inf and got.below_m[CAR] == 0.05 and got.below_m[AGENT_CLASSES.index("bus")] == 0
    np.testing.assert_array_equal(got.short_tracks, [n == "pedestrian" for n in AGENT_CLASSES])
    assert handoff_from_checkpoint({}) is None


def test_an_unknown_class_is_refused():
    with pytest.raises(ValueError, match="unknown classes"):
        Handoff.from_classes({"tram": 0.1})


def test_toward_filter_weights_the_agents_not_handed_off_and_filters_only_the_moved():
    """A clean car handed off (weight 1), a noisy car moved by its class's fraction, a pedestrian of a
    class without one (0), and a car with no valid step (0); paths only for the first two, in order."""
    t = np.arange(5, dtype=np.float64)
    clean = np.stack([1.5 * t, 0.0 * t], axis=-1)
    noisy = np.stack([1.5 * t + 0.4 * (-1) ** t, 0.4 * (-1) ** t], axis=-1)
    past = np.stack([clean, noisy, clean, clean])
    valid = np.ones((4, 5), bool)
    valid[3] = False
    cls = np.array([CAR, CAR, PED, CAR])
    meas, accel = noise_arrays()
    weight, future = kinematic_handoff(past, valid, cls, DT, STEPS, meas, accel,
                                       Handoff.from_classes({"car": 0.05}, {}, {"car": 0.3}))
    np.testing.assert_array_equal(weight, [1.0, 0.3, 0.0, 0.0])
    assert future.shape == (2, STEPS, 2)
    np.testing.assert_allclose(future[0, -1], [1.5 * (4 + STEPS), 0.0], atol=1e-3)


def test_a_fraction_outside_zero_one_is_refused_and_described_in_words():
    with pytest.raises(ValueError, match="toward_filter"):
        Handoff.from_classes({}, {}, {"cyclist": 1.5})
    got = Handoff.from_classes({"pedestrian": 0.04}, {"pedestrian": True}, {"cyclist": 0.5, "pedestrian": 0.3})
    assert got.describe() == ("pedestrian: below 0.04 m, short tracks, top mode 0.3 of the way to the filter; "
                              "cyclist: top mode 0.5 of the way to the filter")
    assert got.active and not Handoff.from_classes({}).active


def test_an_entry_without_fractions_moves_no_top_mode():
    got = handoff_from_checkpoint({"handoff": {"meas_std_below_m": {"pedestrian": 0.04}, "short_tracks": {}}})
    np.testing.assert_array_equal(got.toward_filter, np.zeros(len(AGENT_CLASSES)))
