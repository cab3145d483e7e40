"""Frontal inputs: projection/back-projection round trip, label one-hot, image S, box images."""

import numpy as np

from crossmodal_ros.core.box_raster import box_corners_3d, project_box_rects, render_frontal_boxes
from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.frontal import (
    frontal_camera, frontal_px_from_xy, frontal_xy_from_px, image_static, labels_one_hot,
    render_frontal_static,
)
from crossmodal_ros.core.model_inputs import FrontalConfig
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS, STATIC_LABELS, CameraImage

CFG = FrontalConfig()


def make_camera():
    K = np.array([[360.0, 0.0, 310.5], [0.0, 360.0, 94.0], [0.0, 0.0, 1.0]])
    return PinholeCamera(K=K, width=621, height=188,
                         T_ego_from_camera=camera_extrinsics([1.5, 0.0, 1.6], [0.0, 0.02, 0.0]))


def test_projection_backprojection_round_trip():
    cam = frontal_camera(make_camera(), CFG)
    assert (cam.width, cam.height) == (414, 125)
    xy = np.array([[[10.0, 1.0], [20.0, -3.0], [35.0, 5.0]]])
    uv, visible = frontal_px_from_xy(xy, 0.0, cam)
    assert visible.all() and uv.shape == (1, 3, 2)
    back, valid = frontal_xy_from_px(uv, cam)
    assert valid.all()
    assert np.allclose(back, xy, atol=1e-3)
    # Behind the camera: not visible, uv zeroed
    uv2, vis2 = frontal_px_from_xy(np.array([[-5.0, 0.0]]), 0.0, cam)
    assert not vis2[0] and (uv2 == 0).all()
    # Above the horizon: no ground intersection
    _, v = frontal_xy_from_px(np.array([[200.0, 0.0]]), cam)
    assert not v[0]


def test_label_one_hot_nearest_resize():
    lab = np.full((188, 621), 255, np.uint8)
    lab[100:, :] = CITYSCAPES_TRAIN_IDS["road"]
    lab[:50, :] = CITYSCAPES_TRAIN_IDS["sky"]
    oh = labels_one_hot(lab, CFG)
    assert oh.shape == (len(STATIC_LABELS), 125, 414)
    road = STATIC_LABELS.index("road")
    assert oh[road, -1].all() and not oh[:, 0].any()  # sky is not static
    assert set(np.unique(oh)) <= {0.0, 1.0}
    assert oh.sum(axis=0).max() == 1


def test_static_source_image_and_missing():
    rgb = np.full((188, 621, 3), 51, np.uint8)
    s = image_static(rgb, CFG)
    assert s.shape == (3, 125, 414) and np.allclose(s, 0.2)
    img = CameraImage(stamp_ns=0, frame_id="cam", pixels=rgb)
    assert render_frontal_static((None,) * 5, (img,) + (None,) * 4, FrontalConfig(static_source="image")).shape == (3, 125, 414)
    z = render_frontal_static((None,) * 5, (img,) * 5, CFG)
    assert z.shape == (len(STATIC_LABELS), 125, 414) and not z.any()


def test_projected_box_rect_and_render():
    cam = frontal_camera(make_camera(), CFG)
    corners = box_corners_3d(np.array([[15.0, 0.0]]), np.array([0.0]), np.array([0.0]), np.array([[4.0, 2.0, 1.5]]))
    rects, depth, ok = project_box_rects(corners, cam)
    assert ok[0] and rects[0, 0] < cam.K[0, 2] < rects[0, 2]
    # bottom centre pixel lies on the rectangle's bottom edge region
    uv, _ = frontal_px_from_xy(np.array([[13.0, 0.0]]), 0.0, cam)  # rear face bottom centre
    assert rects[0, 1] < uv[0, 1] <= rects[0, 3] + 1e-3
    xy = np.array([[[15.0, 0.0]] * 5, [[-5.0, 0.0]] * 5])
    imgs = render_frontal_boxes(xy, np.zeros((2, 5)), np.ones((2, 5), bool), np.array([[4, 2, 1.5]] * 2),
                                np.zeros(2), np.array([0, 3]), cam)
    assert imgs.shape == (5, 125, 414) and imgs.dtype == np.uint8
    assert set(np.unique(imgs[0])) == {0, 255}  # the agent behind the camera is not drawn


def test_frontal_target_in_range_is_the_image_grown_by_the_margin():
    from crossmodal_ros.core.frontal import frontal_target_in_range

    # 200 x 100 image grown by half its size on every side: u in [-100, 300], v in [-50, 150]
    px = np.array([[[-100.0, 0.0], [-100.5, 0.0], [300.0, 150.0], [300.5, 10.0], [10.0, -50.5], [10.0, 150.0]]])
    assert frontal_target_in_range(px, 200, 100).tolist() == [[True, False, True, False, False, True]]
    edge = np.array([[0.0, 0.0], [200.0, 100.0], [-0.5, 5.0]])
    assert frontal_target_in_range(edge, 200, 100, margin=0.0).tolist() == [True, True, False]
