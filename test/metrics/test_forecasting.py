"""AV2 K-mode metrics and smoothness on hand-made cases with exact values."""

import numpy as np

from crossmodal_ros.metrics.forecasting import forecasting_errors
from crossmodal_ros.metrics.smoothness import smoothness

DT = 0.4
T = 10


def straight(speed, lateral=0.0):
    t = DT * (np.arange(T) + 1)
    return np.column_stack([speed * t, np.full(T, lateral)])


def test_best_mode_is_chosen_by_endpoint_and_brier_adds_its_missing_probability():
    gt = straight(5.0)[None]  # ends at (20, 0)
    modes = np.stack([straight(5.0, lateral=3.0), straight(5.0, lateral=1.0)])[None]  # 3 m and 1 m off
    probs = np.array([[0.75, 0.25]])
    e = forecasting_errors(modes, probs, gt, DT)
    np.testing.assert_allclose(e["minFDE"][0], [1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(e["minADE"][0], [1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose(e["brier_minFDE"][0], 1.0 + (1.0 - 0.25) ** 2)
    np.testing.assert_array_equal(e["miss"][0], [0, 0, 0, 0])
    assert (e["best"][0] == 1).all()


def test_miss_when_the_best_endpoint_is_more_than_2_m_off():
    gt = straight(5.0)[None]
    e = forecasting_errors(straight(5.0, lateral=2.5)[None, None], np.ones((1, 1)), gt, DT)
    np.testing.assert_array_equal(e["miss"][0], [1, 1, 1, 1])
    np.testing.assert_allclose(e["brier_minFDE"][0], 2.5)  # K = 1, probability 1: brier adds nothing


def test_best_mode_may_differ_per_horizon():
    gt = straight(5.0)[None]
    early = straight(5.0)
    early[5:, 1] = 4.0  # right until 2 s, then 4 m off
    late = straight(5.0, lateral=1.0)
    e = forecasting_errors(np.stack([early, late])[None], np.array([[0.5, 0.5]]), gt, DT)
    assert e["best"][0].tolist() == [0, 0, 1, 1]


def test_smoothness_of_a_straight_constant_speed_line_is_zero():
    sm = smoothness(straight(5.0))
    np.testing.assert_allclose([sm["second_difference_m_per_step2"], sm["heading_change_rad_per_step"]], 0.0,
                               atol=1e-12)


def test_smoothness_of_a_zigzag():
    zig = np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2]], float)  # right, up, right, up
    sm = smoothness(zig)
    # second differences: (0,1)-(1,0) etc. -> |(-1, 1)| = sqrt(2) at every step
    np.testing.assert_allclose(sm["second_difference_m_per_step2"], np.sqrt(2.0))
    np.testing.assert_allclose(sm["heading_change_rad_per_step"], np.pi / 2)


def test_smoothness_skips_standing_steps_for_heading():
    still = np.array([[0, 0], [0, 0], [0, 0], [1, 0], [2, 0]], float)
    sm = smoothness(still)
    np.testing.assert_allclose(sm["second_difference_m_per_step2"], (0.0 + 1.0 + 0.0) / 3)
    np.testing.assert_allclose(sm["heading_change_rad_per_step"], 0.0)
    assert np.isnan(smoothness(np.zeros((5, 2)))["heading_change_rad_per_step"])
