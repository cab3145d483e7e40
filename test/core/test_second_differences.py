"""``core.second_differences`` on hand-made tracks with exact values."""

import numpy as np

from crossmodal_ros.core.second_differences import observed_triples, second_differences


def test_a_straight_constant_speed_track_has_zero_second_differences_and_a_kink_shows():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 1.0], [4.0, 2.0]])
    np.testing.assert_array_equal(second_differences(p), [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])


def test_a_missed_step_removes_the_three_triples_it_belongs_to():
    valid = np.array([[True, True, False, True, True, True]])
    np.testing.assert_array_equal(observed_triples(valid), [[False, False, False, True]])
