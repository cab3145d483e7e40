"""Camera geometry on real data: KITTI tracking 3D boxes projected with calib P2 through the
project's camera model (``camera_extrinsics``, ``PinholeCamera``, ``box_corners_3d``,
``project_box_rects`` — the frontal-view box path) must reproduce the labelled 2D boxes.

Data: ``$CROSSMODAL_DATA_DIR/kitti_tracking`` (default ``<repo>/../shared/data``); skipped when absent.
"""

import os
from pathlib import Path

import numpy as np
import pytest

from crossmodal_ros.core.box_raster import box_corners_3d, project_box_rects
from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.geometry import R_OPTICAL_FROM_BODY

DATA = Path(os.environ.get("CROSSMODAL_DATA_DIR", Path(__file__).resolve().parents[2].parent / "shared" / "data"))
KITTI = DATA / "kitti_tracking"
CLASSES = {"Car", "Van", "Truck", "Pedestrian", "Person_sitting", "Cyclist", "Tram"}
IMAGE_W, IMAGE_H = 1242, 375

pytestmark = [pytest.mark.realdata,
              pytest.mark.skipif(not (KITTI / "label_02").is_dir(), reason=f"KITTI tracking data not found in {KITTI}")]


def kitti_camera(calib_file: Path) -> PinholeCamera:
    """Left colour camera (P2) as a PinholeCamera whose 'ego' frame is REP 103 at rectified cam 0."""
    rows = {}
    for line in calib_file.read_text().splitlines():
        key, _, vals = line.partition(":")
        if vals.strip():
            rows[key.strip()] = np.array([float(v) for v in vals.split()])
    P2 = rows["P2"].reshape(3, 4)
    K = P2[:, :3]
    t_cam = np.linalg.solve(K, P2[:, 3])  # p_cam2 = p_cam0 + t_cam
    body_xyz = -R_OPTICAL_FROM_BODY.T @ t_cam
    return PinholeCamera(K=K, width=IMAGE_W, height=IMAGE_H, T_ego_from_camera=camera_extrinsics(body_xyz, (0, 0, 0)))


def iou(a, b):
    iw = np.clip(np.minimum(a[:, 2], b[:, 2]) - np.maximum(a[:, 0], b[:, 0]), 0, None)
    ih = np.clip(np.minimum(a[:, 3], b[:, 3]) - np.maximum(a[:, 1], b[:, 1]), 0, None)
    inter = iw * ih
    def area(r):
        return (r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1])

    return inter / (area(a) + area(b) - inter)


def test_projected_3d_boxes_match_2d_labels(record_property):
    ious = []
    for label_file in sorted((KITTI / "label_02").glob("*.txt")):
        calib = KITTI / "calib" / label_file.name
        if not calib.is_file():
            continue
        cam = kitti_camera(calib)
        rows = [line.split() for line in label_file.read_text().splitlines() if line.strip()]
        rows = [r for r in rows if r[2] in CLASSES and int(r[3]) == 0]  # not truncated
        if not rows:
            continue
        v = np.array([[float(x) for x in r[6:17]] for r in rows])
        bbox, (h, w, length), loc, ry = v[:, 0:4], v[:, 4:7].T, v[:, 7:10], v[:, 10]
        keep = loc[:, 2] > 2.0
        # KITTI rect camera (x right, y down, z forward) -> REP 103 ego at cam 0
        xy_ego = np.column_stack([loc[:, 2], -loc[:, 0]])
        z_bottom = -loc[:, 1]
        yaw = np.arctan2(-np.cos(ry), -np.sin(ry))
        corners = box_corners_3d(xy_ego, z_bottom, yaw, np.column_stack([length, w, h]))
        rects, _, ok = project_box_rects(corners, cam)
        rects = np.clip(rects, 0, [IMAGE_W - 1, IMAGE_H - 1, IMAGE_W - 1, IMAGE_H - 1])
        sel = keep & ok
        ious.append(iou(rects[sel], bbox[sel]))
    ious = np.concatenate(ious)
    mean_iou = float(ious.mean())
    record_property("kitti_mean_iou", mean_iou)
    print(f"KITTI tracking: {len(ious)} boxes, mean IoU {mean_iou:.3f}, median {np.median(ious):.3f}, "
          f"share IoU>0.7 {(ious > 0.7).mean():.3f}")
    assert len(ious) > 1000
    assert mean_iou > 0.8
