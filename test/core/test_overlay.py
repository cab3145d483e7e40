"""The camera overlay (core/overlay.py) on a synthetic frame whose expected pixels are known.

Camera: 200 x 100 px, f = 100 px, principal point (100, 50), 1.5 m above the ego origin looking
forward. A ground point x m straight ahead projects to u = 100, v = 50 + 150 / x."""

import cv2
import numpy as np

from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.overlay import (
    T_ego_from_output,
    encode_jpeg,
    probability_rgb,
    render_overlay,
)
from crossmodal_ros.core.types import Predictions

CAMERA = PinholeCamera(K=np.array([[100.0, 0, 100.0], [0, 100.0, 50.0], [0, 0, 1]]), width=200, height=100,
                       T_ego_from_camera=camera_extrinsics((0.0, 0.0, 1.5), (0.0, 0.0, 0.0)))
BLACK = np.zeros((100, 200, 3), np.uint8)


def predictions(paths, probs, branch="lidar", start=(10.0, 0.0), frontal_px=None):
    paths = np.asarray(paths, np.float32)[None]
    p = np.asarray(probs, np.float32)[None]
    return Predictions(stamp_ns=1, frame_id="odom", track_ids=np.array([1]), class_ids=np.array([0]),
                       trajectories=paths, scores=p, probabilities=p, branch=branch, backend="x",
                       current_xy=np.array([start], np.float32), frontal_px=frontal_px)


def straight_ahead(x0, x1, steps=10):
    return np.stack([np.linspace(x0, x1, steps), np.zeros(steps)], axis=1)


def test_a_path_straight_ahead_is_drawn_on_the_centre_column_in_its_probability_colour():
    pred = predictions([straight_ahead(11.0, 30.0)], [1.0])
    img = render_overlay(BLACK, pred, CAMERA, np.eye(3), line_width_px=1)
    colour = probability_rgb(1.0)
    assert tuple(img[65, 100]) == colour  # 10 m ahead (the current position)
    assert tuple(img[55, 100]) == colour  # 30 m ahead
    assert tuple(img[70, 100]) == (0, 0, 0) and tuple(img[52, 100]) == (0, 0, 0)  # nearer than 10 m, beyond 30 m
    assert tuple(img[60, 130]) == (0, 0, 0)
    assert np.count_nonzero(img.any(axis=2)) == 11  # rows 55..65 of column 100


def test_points_behind_the_camera_are_skipped():
    pred = predictions([straight_ahead(-6.0, -30.0)], [1.0], start=(-5.0, 0.0))
    img = render_overlay(BLACK, pred, CAMERA, np.eye(3))
    assert not img.any()


def test_a_path_crossing_behind_is_cut_at_the_camera():
    pred = predictions([straight_ahead(5.0, -20.0)], [1.0], start=(20.0, 0.0))
    img = render_overlay(BLACK, pred, CAMERA, np.eye(3), line_width_px=1)
    assert tuple(img[60, 100]) == probability_rgb(1.0)  # 15 m ahead is drawn
    assert tuple(img[99, 100]) == probability_rgb(1.0)  # on to 2.2 m ahead (below the image edge)
    # a point behind the camera projects above the horizon (v < 0): not joined, nothing drawn up there
    assert not img[:57].any()


def test_colour_by_probability_and_the_ego_pose():
    # ego at x = 100 in the output frame, facing +x: the same path 100 m further along
    pred = predictions([straight_ahead(111.0, 130.0), straight_ahead(111.0, 130.0) + [0.0, 5.0]], [0.7, 0.3],
                       start=(110.0, 0.0))
    img = render_overlay(BLACK, pred, CAMERA, T_ego_from_output(np.array([100.0, 0.0, 0.0])), line_width_px=1)
    assert tuple(img[60, 100]) == probability_rgb(0.7)
    assert probability_rgb(0.7) != probability_rgb(0.3)
    assert (img.reshape(-1, 3) == probability_rgb(0.3)).all(axis=1).any()  # the left mode is drawn too


def test_rgb_branch_draws_the_frontal_pixels_as_made_scaled_to_the_image():
    px = np.zeros((1, 1, 10, 2), np.float32)
    px[0, 0, :, 0] = 20.7  # frontal resolution 414 x 125 -> the image is 200 x 100: u = 10
    px[0, 0, :, 1] = np.linspace(25.0, 100.0, 10)  # v = 20 .. 80
    pred = predictions([straight_ahead(11.0, 30.0)], [1.0], branch="rgb", frontal_px=px)
    img = render_overlay(BLACK, pred, CAMERA, np.eye(3), line_width_px=1)
    assert tuple(img[50, 10]) == probability_rgb(1.0) and not img[:, 100].any()


def test_compressed_overlay_decodes_to_the_image():
    img = render_overlay(BLACK, predictions([straight_ahead(11.0, 30.0)], [1.0]), CAMERA, np.eye(3))
    back = cv2.imdecode(np.frombuffer(encode_jpeg(img, 95), np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert back.shape == img.shape and np.abs(back.astype(int) - img).mean() < 3.0


def test_strokes_go_least_probable_first_and_a_mode_is_cut_where_it_passes_behind():
    from crossmodal_ros.core.overlay import overlay_strokes

    ahead = straight_ahead(11.0, 30.0)
    crossing = np.stack([np.array([8.0, 6.0, -1.0, -2.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]), np.zeros(10)], axis=1)
    pred = predictions([ahead, crossing, ahead], [0.5, 0.3, 0.0])
    strokes = overlay_strokes(pred, CAMERA, np.eye(3), line_width_px=4)
    # the 0.3 mode first, in two pieces (current point + 8, 6 m; then 4..9 m), then the 0.5 mode; p = 0 not drawn
    assert [s.rgb for s in strokes] == [probability_rgb(0.3)] * 2 + [probability_rgb(0.5)]
    assert [len(s.points_px) for s in strokes] == [3, 6, 11]
    assert [s.thickness_px for s in strokes] == [round(4 * (0.5 + 0.5 * np.sqrt(0.3)))] * 2 + \
        [round(4 * (0.5 + 0.5 * np.sqrt(0.5)))]
