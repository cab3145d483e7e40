"""metrics.history_jitter: the observed track's second difference, and its bins."""

import numpy as np

from crossmodal_ros.metrics.history_jitter import bin_names, history_jitter_m, jitter_bin_labels


def test_a_steady_track_has_no_jitter_and_a_zigzag_its_exact_second_difference():
    steady = np.stack([np.arange(5) * 0.5, np.zeros(5)], -1)  # 0.5 m per step along x
    zigzag = steady + np.array([[0, 0], [0, 0.1], [0, 0], [0, 0.1], [0, 0]])  # |p+ - 2p + p-| = 0.2 each step
    j = history_jitter_m(np.stack([steady, zigzag]), np.ones((2, 5), bool))
    np.testing.assert_allclose(j, [0.0, 0.2], atol=1e-12)


def test_second_differences_across_a_missing_step_are_left_out():
    past = np.zeros((2, 5, 2))
    past[:, 0] = 9.0  # a wild first position, observed in the second track only
    past[:, 4, 1] = 0.3  # the last step off by 0.3 m: the one second difference (2, 3, 4) is 0.3
    valid = np.array([[False, True, True, True, True], [True, True, False, True, True]])
    j = history_jitter_m(past, valid)
    np.testing.assert_allclose(j[0], (0.0 + 0.3) / 2)  # triples (1, 2, 3) and (2, 3, 4)
    assert np.isnan(j[1])  # every triple spans the gap


def test_bins_are_half_open_and_nan_has_none():
    labels = jitter_bin_labels(np.array([0.0, 0.049, 0.05, 0.3, 0.35, 2.0, np.nan]))
    names = bin_names()
    assert list(labels) == [names[0], names[0], names[1], names[3], names[4], names[4], ""]
    assert names[0] == "[0, 0.05)" and names[-1] == ">= 0.35"
