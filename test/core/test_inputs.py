"""build_model_inputs: shapes/dtypes of the contract, ego-motion elimination end to end,
modalities, missing sensors and targets."""

import numpy as np
import pytest

from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.geometry import se2_matrix, se3_from_xyz_rpy, transform_points_2d, invert_se2
from crossmodal_ros.core.inputs import build_model_inputs, fill_targets, frontal_future_px
from crossmodal_ros.core.model_inputs import InputsConfig, tracked_mask, view_mask
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.types import (
    AgentHistory, CameraImage, CameraIntrinsics, EgoPose, PointCloud, TrackedObjects, Window,
)
from crossmodal_ros.core.windows import InputPipeline

CFG = InputsConfig()
K_CAM = np.array([[360.0, 0.0, 310.5], [0.0, 360.0, 94.0], [0.0, 0.0, 1.0]])
T_EGO_FROM_CAMERA = camera_extrinsics([1.5, 0.0, 1.6], [0.0, 0.0, 0.0])
T_EGO_FROM_LIDAR = se3_from_xyz_rpy([1.0, 0.0, 1.8], [0.0, 0.0, 0.0])


def hand_window(k=3, with_sensors=True, camera=True):
    t_obs = CFG.observed_steps
    rng = np.random.default_rng(1)
    xy = (np.linspace(12, 15, t_obs)[None] + 3 * np.arange(k)[:, None]).reshape(k, t_obs)
    past_xy = np.stack([xy, np.full_like(xy, 1.0)], axis=-1)
    agents = AgentHistory(
        track_ids=np.arange(k, dtype=np.int64) + 10, class_ids=np.zeros(k, np.int64),
        past_xy_m=past_xy, past_yaw_rad=np.zeros((k, t_obs)), past_valid=np.ones((k, t_obs), bool),
        extent_m=np.tile([4.0, 2.0, 1.5], (k, 1)), z_m=np.full(k, 0.75),
        neighbor_idx=np.full((k, CFG.num_neighbors), -1, np.int64))
    cloud = PointCloud(0, "lidar", rng.uniform(-30, 30, (1000, 3)).astype(np.float32), np.zeros(0, np.float32), np.zeros(0, np.uint16))
    img = CameraImage(0, "cam", np.full((188, 621, 3), 100, np.uint8))
    lab = CameraImage(0, "cam", np.zeros((188, 621), np.uint8))
    sensors = with_sensors
    return Window(
        stamp_ns=4 * 400_000_000, step_stamps_ns=np.arange(t_obs) * 400_000_000, dt_s=0.4,
        odom_frame_id="odom", T_odom_from_window=np.eye(3), ego_xyyaw_in_window=np.zeros((t_obs, 3)),
        agents=agents, clouds=(cloud if sensors else None,) * t_obs, images=(img if sensors else None,) * t_obs,
        labels=(lab if sensors else None,) * t_obs, T_ego_from_lidar=T_EGO_FROM_LIDAR,
        camera=PinholeCamera(K_CAM, 621, 188, T_EGO_FROM_CAMERA) if camera else None)


@pytest.mark.parametrize("k", [0, 3])
def test_contract_shapes(k):
    w = hand_window(k)
    mi = build_model_inputs(w, CFG)
    t = CFG.observed_steps
    assert mi.bev_static.shape == (11, 160, 160) and mi.bev_static.dtype == np.float32
    assert mi.bev_flow.shape == (t - 1, 2, 160, 160) and mi.bev_flow.dtype == np.float32
    assert mi.bev_past_m.shape == (k, t, 2)
    assert mi.frontal_static.shape == (8, 125, 414)
    assert mi.frontal_flow.shape == (t - 1, 2, 125, 414)
    assert mi.frontal_past_px.shape == (k, t, 2) and mi.frontal_valid.shape == (k,)
    assert mi.past_valid.shape == (k, t) and mi.neighbor_idx.shape == (k, CFG.num_neighbors)
    assert mi.bev_future_m is None
    if k:
        assert mi.frontal_valid.all() and mi.bev_static[3].any()  # road label channel hit
        assert mi.bev_flow.any() and mi.frontal_flow.any()


def test_modalities_and_missing_sensors():
    w = hand_window(2, with_sensors=False, camera=False)
    mi = build_model_inputs(w, CFG, modalities=("frontal",))
    assert mi.bev_static is None and mi.bev_flow is None
    assert not mi.frontal_static.any() and not mi.frontal_valid.any()
    timings = {}
    mi = build_model_inputs(w, CFG, modalities=("bev",), timings=timings)
    assert mi.frontal_static is None and not mi.bev_static.any()
    assert {"bev_static", "bev_flow"} <= set(timings)
    with pytest.raises(ValueError):
        build_model_inputs(w, CFG, modalities=("radar",))


def test_targets():
    w = hand_window(2)
    mi = build_model_inputs(w, CFG)
    fut = np.zeros((2, CFG.predicted_steps, 2))
    fut[:, :, 0] = np.linspace(9, 20, CFG.predicted_steps)
    fut[1, -1, 0] = -10.0  # behind the camera
    out = fill_targets(mi, w, fut, np.ones((2, CFG.predicted_steps), bool), CFG)
    assert out.bev_future_m.shape == (2, 10, 2) and out.frontal_future_px.shape == (2, 10, 2)
    _, in_front = frontal_future_px(w, fut, CFG)
    assert in_front[0].all() and not in_front[1, -1]
    # Pixel target equals projecting the past the same way: last past step vs a future at the same spot
    fut2 = np.repeat(w.agents.past_xy_m[:, -1:], CFG.predicted_steps, axis=1)
    uv, _ = frontal_future_px(w, fut2, CFG)
    assert np.allclose(uv[:, 0], mi.frontal_past_px[:, -1], atol=1e-3)


def test_static_object_static_while_ego_drives_and_turns():
    """A parked car and a LiDAR-visible wall stay put in every input while the ego turns."""
    pipe = InputPipeline(CFG, T_EGO_FROM_LIDAR, T_EGO_FROM_CAMERA)
    pipe.add_camera_info(CameraIntrinsics(621, 188, K_CAM))
    parked_xy_odom = np.array([25.0, 8.0])
    wall_odom = np.column_stack([np.full(200, 30.0), np.linspace(-10, 20, 200), np.full(200, 1.0)])
    speed, yaw_rate = 8.0, 0.25
    for i in range(25):  # 10 Hz, 2.4 s
        stamp = i * NS // 10
        t = i / 10
        yaw = yaw_rate * t
        ego_xy = np.array([speed / yaw_rate * np.sin(yaw), speed / yaw_rate * (1 - np.cos(yaw))])
        pipe.add_odometry(EgoPose(stamp, "odom", "base_link", ego_xy, 0.0, yaw, speed, yaw_rate))
        T_ego_from_odom = invert_se2(se2_matrix(ego_xy[0], ego_xy[1], yaw))
        wall_ego = np.column_stack([transform_points_2d(T_ego_from_odom, wall_odom[:, :2]), wall_odom[:, 2]])
        wall_lidar = wall_ego - T_EGO_FROM_LIDAR[:3, 3]
        pipe.add_cloud(PointCloud(stamp, "lidar", wall_lidar.astype(np.float32), np.zeros(0, np.float32), np.zeros(0, np.uint16)))
        pipe.add_tracks(TrackedObjects(
            stamp_ns=stamp, frame_id="odom", track_ids=np.array([7]), class_ids=np.array([0]),
            xy_m=parked_xy_odom[None], z_m=np.array([0.75]), yaw_rad=np.array([0.3]),
            extent_m=np.array([[4.0, 2.0, 1.5]]), velocity_mps=np.zeros((1, 2))))
    w = pipe.window(24 * NS // 10)
    assert w is not None and abs(w.ego_xyyaw_in_window[-1, 2]) > 0.3  # the ego really turned
    mi = build_model_inputs(w, CFG)
    assert np.allclose(mi.bev_past_m[0], mi.bev_past_m[0, 0], atol=1e-6)
    assert np.allclose(mi.frontal_past_px[0], mi.frontal_past_px[0, 0], atol=1e-3)
    assert mi.frontal_valid[0]
    assert np.abs(mi.bev_flow).max() < 1e-3 and np.abs(mi.frontal_flow).max() < 1e-3
    # The wall is drawn where it is in the window frame (ego pose at step 0)
    T_window_from_odom = invert_se2(w.T_odom_from_window)
    wall_win = transform_points_2d(T_window_from_odom, wall_odom[:, :2])
    from crossmodal_ros.core.bev import bev_cell_index
    r, c, inside = bev_cell_index(wall_win, CFG.bev)
    assert mi.bev_static[0][r[inside], c[inside]].all()
    assert mi.bev_static[0].sum() == len(np.unique(r[inside] * 160 + c[inside]))


def test_view_mask_keeps_tracked_agents_and_for_camera_views_the_ones_the_camera_sees():
    batch = {"past_valid": np.array([[[True, False], [False, False], [False, True], [True, True]]]),
             "agent_mask": np.array([[True, True, True, False]]),
             "frontal_valid": np.array([[False, True, True, True]])}
    assert tracked_mask(batch).tolist() == [[True, False, True, False]]
    assert view_mask(batch, "bev").tolist() == [[True, False, True, False]]
    assert view_mask(batch, "frontal").tolist() == view_mask(batch, "frontal_m").tolist() == [[False, False, True, False]]
    del batch["agent_mask"]
    assert view_mask(batch, "bev").tolist() == [[True, False, True, True]]


def test_the_helper_thread_draws_the_bev_flow_beside_the_static_raster_with_the_same_inputs(monkeypatch):
    import threading

    from crossmodal_ros.core import inputs as inputs_module
    from crossmodal_ros.core.helper_thread import set_helper_thread

    flow_threads = []
    flow_sequence = inputs_module.flow_sequence

    def recording_flow(*args, **kwargs):
        flow_threads.append(threading.current_thread().name)
        return flow_sequence(*args, **kwargs)

    monkeypatch.setattr(inputs_module, "flow_sequence", recording_flow)
    w = hand_window(3)
    in_order = build_model_inputs(w, CFG, modalities=("bev",))
    set_helper_thread(True)
    try:
        timings = {}
        beside = build_model_inputs(w, CFG, modalities=("bev",), timings=timings)
    finally:
        set_helper_thread(False)
    assert flow_threads[0] == threading.current_thread().name and flow_threads[1].startswith("crossmodal_helper")
    assert np.array_equal(in_order.bev_static, beside.bev_static) and np.array_equal(in_order.bev_flow, beside.bev_flow)
    assert timings["bev_static"] > 0 and timings["bev_flow"] > 0
