"""LiDAR returns lie on the geometry; the camera projects and labels consistently with it."""

from __future__ import annotations

import numpy as np

from crossmodal_ros.core.geometry import se3_from_xyz_rpy, transform_points
from crossmodal_ros.core.types import CITYSCAPES_TRAIN_IDS
from crossmodal_ros.sim.boxes import BoxSet
from crossmodal_ros.sim.camera_render import CameraRenderer
from crossmodal_ros.sim.recording import Scenario
from crossmodal_ros.data.sensor_rig import SensorRig
from crossmodal_ros.sim.world import build_world


def _box_surface_distance(points, boxes: BoxSet):
    """(N,) distance of each point to the nearest box surface (m)."""
    best = np.full(len(points), np.inf)
    for b in range(boxes.count):
        c, s = np.cos(boxes.yaw_rad[b]), np.sin(boxes.yaw_rad[b])
        rel = points - boxes.centre_m[b]
        local = np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]], axis=1)
        q = np.abs(local) - boxes.half_extent_m[b]
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(np.max(q, axis=1), 0.0)
        best = np.minimum(best, np.abs(outside + inside))
    return best


def test_lidar_returns_lie_on_ground_or_boxes():
    sc = Scenario(seed=5, layout="four_way", num_agents=25, camera=False)
    for _ in range(10):
        sc.advance()
    obs = sc.sense()
    pts, intensity, ring = obs["lidar"]
    assert pts.dtype == np.float32 and ring.dtype == np.uint16 and len(pts) > 10000
    assert ring.max() == sc.rig.lidar_beams - 1 and 0.0 <= intensity.min() and intensity.max() <= 1.0
    world_pts = transform_points(sc.T_odom_from_base() @ sc.rig.T_ego_from_lidar, pts.astype(np.float64))
    on_ground = np.abs(world_pts[:, 2]) < 0.12
    d_box = _box_surface_distance(world_pts, obs["boxes"])
    on_box = d_box < 0.12
    assert np.mean(on_ground | on_box) > 0.999
    assert on_box.sum() > 1000 and on_ground.sum() > 1000
    r = np.linalg.norm(pts, axis=1)
    assert r.max() <= 100.2


def test_known_point_projects_to_expected_pixel():
    rig = SensorRig()
    cam = rig.camera()
    # straight ahead at the camera's height -> principal point
    uv, depth, in_front = cam.project(np.array([[rig.camera_xyz_m[0] + 20.0, 0.0, rig.camera_xyz_m[2]]]))
    assert in_front[0] and np.allclose(uv[0], [rig.cx_px, rig.cy_px]) and np.isclose(depth[0], 20.0)
    # 2 m left and 1 m down at 10 m: u = cx - fx * 2/10, v = cy + fy * 1/10
    uv, _, _ = cam.project(np.array([[rig.camera_xyz_m[0] + 10.0, 2.0, rig.camera_xyz_m[2] - 1.0]]))
    assert np.allclose(uv[0], [rig.cx_px - rig.fx_px * 0.2, rig.cy_px + rig.fy_px * 0.1])


def test_rendered_box_appears_at_projected_pixel_and_ground_depth_matches():
    rig = SensorRig()
    cam = rig.camera()
    world = build_world("straight", np.random.default_rng(0))
    renderer = CameraRenderer(cam)
    T_odom_from_ego = se3_from_xyz_rpy((-100.0, -1.75, 0.0), (0.0, 0.0, 0.0))
    box_centre_ego = np.array([15.0, 0.0, 0.8])
    centre_odom = transform_points(T_odom_from_ego, box_centre_ego[None])[0]
    box = BoxSet(centre_odom[None], np.zeros(1), np.array([[2.2, 0.9, 0.8]]),
                 np.array([CITYSCAPES_TRAIN_IDS["car"]], np.uint8), np.array([[200.0, 20.0, 20.0]]), np.ones(1),
                 np.array([7]))
    rgb, label, depth = renderer.render(T_odom_from_ego @ rig.T_ego_from_camera, box, world.raster,
                                        np.random.default_rng(0))
    # front face centre of the box (x = 15 - 2.2)
    uv, d, _ = cam.project(np.array([[15.0 - 2.2, 0.0, 0.8]]))
    u, v = np.round(uv[0]).astype(int)
    assert label[v, u] == CITYSCAPES_TRAIN_IDS["car"]
    assert abs(depth[v, u] - d[0]) < 0.05
    # ground pixels: depth of the back-projected ground point equals the rendered depth
    px = np.array([[100.0, 180.0], [300.0, 150.0], [500.0, 170.0]])
    ground_pts, valid = cam.backproject_to_ground(px)
    assert valid.all()
    _, gd, _ = cam.project(ground_pts)
    for (uu, vv), dd in zip(px.astype(int), gd):
        assert abs(depth[vv, uu] - dd) < 0.02 * dd


def test_label_image_agrees_with_geometry():
    rig = SensorRig()
    cam = rig.camera()
    world = build_world("straight", np.random.default_rng(0))
    renderer = CameraRenderer(cam)
    # ego in the right-hand lane, looking along the road; no boxes at all
    T_odom_from_ego = se3_from_xyz_rpy((-100.0, -1.75, 0.0), (0.0, 0.0, 0.0))
    _, label, depth = renderer.render(T_odom_from_ego @ rig.T_ego_from_camera, BoxSet.empty(), world.raster,
                                      np.random.default_rng(0))
    assert np.all(label[: int(rig.cy_px) - 2] == CITYSCAPES_TRAIN_IDS["sky"])  # above the horizon
    # pixels whose ground point lies on the road / sidewalk get that label
    for v in range(120, 188, 10):
        for u in range(0, 621, 20):
            p, ok = cam.backproject_to_ground(np.array([[u, v]], float))
            if not ok[0]:
                continue
            p_odom = transform_points(T_odom_from_ego, p)[0]
            expected = world.raster.label_at(p_odom[None, :2])[0]
            assert label[v, u] == expected
    (p_road,), _ = cam.backproject_to_ground(np.array([[rig.cx_px, 180.0]]))
    assert label[180, int(rig.cx_px)] == CITYSCAPES_TRAIN_IDS["road"] and abs(p_road[1]) < 1.0
