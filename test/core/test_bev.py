"""BEV raster S: exact cell placement, channels, frames, labels and the 120k-point path."""

import numpy as np

from crossmodal_ros.core.bev import (
    bev_cell_index, bev_channel_names, bev_px_from_xy, bev_xy_from_px, lidar_points_in_window,
    point_labels_from_camera, render_bev_static,
)
from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.model_inputs import BevConfig
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS, STATIC_LABELS

CFG = BevConfig()


def test_point_lands_in_expected_cell():
    # x_max = 40, y_max = 40, 0.5 m cells: (10.2, -3.1) -> row floor(29.8/0.5)=59, col floor(43.1/0.5)=86
    pts = np.array([[10.2, -3.1, 1.0]], np.float32)
    s = render_bev_static(pts, CFG)
    assert s.shape == (len(bev_channel_names(CFG)), 160, 160)
    occ = np.argwhere(s[0] > 0)
    assert occ.tolist() == [[59, 86]]
    assert np.isclose(s[1, 59, 86], 64 / 255)
    assert s[2].sum() == 0  # 1 m above ground is not ground
    # Corners of the raster
    row, col, inside = bev_cell_index(np.array([[39.99, 39.99], [-39.99, -39.99], [40.01, 0.0], [0, -40.0]]), CFG)
    assert row.tolist()[:2] == [0, 159] and col.tolist()[:2] == [0, 159]
    assert inside.tolist() == [True, True, False, False]


def test_pixel_coordinates_round_trip_and_centre():
    xy = np.array([[10.25, -3.25], [0.0, 0.0]])
    uv = bev_px_from_xy(xy, CFG)
    assert np.allclose(uv[0], [86.0, 59.0])  # centre of cell (59, 86)
    assert np.allclose(bev_xy_from_px(uv, CFG), xy)


def test_ground_height_nan_and_overhang():
    pts = np.array([[0.1, 0.1, 0.05], [0.1, 0.1, 2.0], [5.0, 5.0, 9.0], [np.nan, 0, 0]], np.float32)
    s = render_bev_static(pts, CFG)
    r, c, _ = bev_cell_index(pts[:1], CFG)
    assert s[0].sum() == 1 and s[2, r[0], c[0]] == 1
    assert abs(s[1, r[0], c[0]] - 0.5) <= 1 / 255
    assert np.isfinite(s).all()


def test_lidar_to_window_uses_step_pose():
    T_ego_from_lidar = se3_from_xyz_rpy([1.0, 0.0, 1.8], [0, 0, 0])
    pts = np.array([[2.0, 0.0, -1.8]], np.float32)  # 3 m ahead of the ego, on the ground
    # Ego at step t is 5 m ahead and turned +90 deg in the window frame
    out = lidar_points_in_window(pts, T_ego_from_lidar, np.array([5.0, 0.0, np.pi / 2]))
    assert np.allclose(out, [[5.0, 3.0, 0.0]], atol=1e-5)


def test_semantic_channels_from_camera_labels():
    cam = PinholeCamera(K=np.array([[100.0, 0, 50], [0, 100.0, 25], [0, 0, 1]]), width=100, height=50,
                        T_ego_from_camera=camera_extrinsics([0.0, 0.0, 1.5], [0, 0, 0]))
    labels = np.full((50, 100), 255, np.uint8)
    labels[25:, :50] = CITYSCAPES_TRAIN_IDS["sidewalk"]
    labels[25:, 50:] = CITYSCAPES_TRAIN_IDS["car"]  # not static
    pts = np.array([[10.0, 2.0, 0.0], [10.0, -2.0, 0.0], [-10.0, 0.0, 0.0]], np.float32)
    lab = point_labels_from_camera(pts, cam, labels)
    assert lab.tolist() == [CITYSCAPES_TRAIN_IDS["sidewalk"], CITYSCAPES_TRAIN_IDS["car"], 255]
    s = render_bev_static(pts, CFG, lab)
    sidewalk = 3 + STATIC_LABELS.index("sidewalk")
    r, c, _ = bev_cell_index(pts, CFG)
    assert s[sidewalk, r[0], c[0]] == 1 and s[3:].sum() == 1
    # Without a label source the semantic channels exist and are zeros
    assert render_bev_static(pts, CFG)[3:].sum() == 0
    assert render_bev_static(pts, BevConfig(semantic_channels=False)).shape[0] == 3


def test_many_points_match_reference():
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-50, 50, 120_000), rng.uniform(-50, 50, 120_000),
                           rng.uniform(-1, 5, 120_000)]).astype(np.float32)
    s = render_bev_static(pts, CFG)
    r, c, inside = bev_cell_index(pts, CFG)
    keep = inside & (pts[:, 2] < CFG.max_height_m)
    ref = np.zeros((160, 160), np.float32)
    for rr, cc, z in zip(r[keep][:2000], c[keep][:2000], pts[keep, 2][:2000]):
        ref[rr, cc] = max(ref[rr, cc], np.clip(z / 4.0, 0, 1))
    sel = ref > 0
    assert np.all(s[1][sel] >= np.round(ref[sel] * 255) / 255 - 1e-6)
    assert s[0].sum() == len(np.unique(r[keep] * 160 + c[keep]))
    assert (s[1] * 255 == np.round(s[1] * 255)).all()  # uint8-exact


def test_point_labels_nan_inf_behind_and_pixel_convention():
    cam = PinholeCamera(K=np.array([[100.0, 0, 50], [0, 100.0, 25], [0, 0, 1]]), width=100, height=50,
                        T_ego_from_camera=camera_extrinsics([0.0, 0.0, 1.5], [0, 0, 0]))
    lab = np.zeros((50, 100), np.uint8)
    lab[:, 60] = 7
    pts = np.array([[np.nan, 0, 0], [10, 0, np.nan], [np.inf, 0, 0], [-10, 0, 0], [1e30, 1e30, 0],
                    [10.0, -1.04, 0.0],   # u = 50 + 100 * 1.04 / 10 = 60.4 -> pixel 60
                    [10.0, -0.96, 0.0]],  # u = 59.6 -> pixel 60 (OpenCV centres: nearest)
                   np.float32)
    out = point_labels_from_camera(pts, cam, lab)
    assert out.tolist() == [255, 255, 255, 255, 255, 7, 7]
