"""Along- and cross-track parts on the axes of a constant-velocity path (exact hand-made cases)."""

from __future__ import annotations

import numpy as np

from crossmodal_ros.metrics.cross_track import along_cross_m, heading_change_deg, track_axes

# one row: last observed position (1, 2), velocity 2 m per step along +y
CV = np.array([[[1.0, 4.0], [1.0, 6.0], [1.0, 8.0]]])


def test_axes_follow_the_constant_velocity_path():
    origin, along, left = track_axes(CV)
    np.testing.assert_allclose(origin, [[1.0, 2.0]])
    np.testing.assert_allclose(along, [[0.0, 1.0]])
    np.testing.assert_allclose(left, [[-1.0, 0.0]])


def test_a_path_three_metres_to_the_right():
    path = CV + np.array([3.0, 0.0])  # +x is to the right of a track heading +y
    along, cross = along_cross_m(path, CV)
    np.testing.assert_allclose(along, [[2.0, 4.0, 6.0]])
    np.testing.assert_allclose(cross, [[-3.0, -3.0, -3.0]])


def test_heading_change_of_a_right_turn():
    path = np.array([[[1.0, 4.0], [1.0, 6.0], [3.0, 6.0]]])  # last step along +x: a 90° right turn
    np.testing.assert_allclose(heading_change_deg(path, CV), [90.0])
    np.testing.assert_allclose(heading_change_deg(CV, CV), [0.0])


def test_a_standing_agent_has_no_axes():
    still = np.zeros((1, 3, 2))
    along, cross = along_cross_m(still, still)
    assert np.isnan(along).all() and np.isnan(cross).all()
