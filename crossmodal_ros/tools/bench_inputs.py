"""Benchmark of the model-input stage: ``python -m crossmodal_ros.tools.bench_inputs``.

Measures (median / p99 ms over ``--repeats`` runs, after warm-up) on a synthetic 32-agent
window with a 120k-point sweep, a 621x188 RGB image and label image:
- BEV raster S of 120k points (LiDAR frame -> window frame -> raster, with camera labels);
- all LiDAR-branch inputs (``build_model_inputs(..., modalities=("bev",))``);
- the RGB-branch inputs (``("frontal",)``);
- both modalities (dataset extraction / training).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import cv2
import numpy as np

from crossmodal_ros.core.bev import lidar_points_in_window, point_labels_from_camera, render_bev_static
from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.flow import flow_method_label
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.inputs import build_model_inputs
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.percentiles import latency_summary_ms
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import AgentHistory, CameraImage, PointCloud, Window


def synthetic_window(config: InputsConfig, num_agents: int = 32, num_points: int = 120_000,
                     seed: int = 0) -> Window:
    """A plausible 32-agent window: agents moving ahead/around the ego, ego driving 10 m/s."""
    rng = np.random.default_rng(seed)
    t_obs, dt = config.observed_steps, config.dt_s
    start = np.column_stack([rng.uniform(-30, 38, num_agents), rng.uniform(-35, 35, num_agents)])
    heading = rng.uniform(-np.pi, np.pi, num_agents)
    speed = rng.uniform(0, 12, num_agents)
    steps = np.arange(t_obs) * dt
    vel = np.column_stack([np.cos(heading), np.sin(heading)]) * speed[:, None]
    past_xy = start[:, None, :] + vel[:, None, :] * steps[None, :, None]
    extent = np.where(rng.random(num_agents)[:, None] < 0.7, [4.5, 1.9, 1.6], [0.6, 0.6, 1.7])
    agents = AgentHistory(
        track_ids=np.arange(num_agents, dtype=np.int64), class_ids=rng.integers(0, 5, num_agents),
        past_xy_m=past_xy, past_yaw_rad=np.repeat(heading[:, None], t_obs, axis=1),
        past_valid=np.ones((num_agents, t_obs), bool), extent_m=extent, z_m=extent[:, 2] / 2,
        neighbor_idx=np.full((num_agents, config.num_neighbors), -1, np.int64))
    ego = np.zeros((t_obs, 3))
    ego[:, 0] = 10.0 * steps
    T_ego_from_lidar = se3_from_xyz_rpy([1.2, 0.0, 1.9], [0, 0, 0])
    r = rng.uniform(2, 70, num_points)
    a = rng.uniform(-np.pi, np.pi, num_points)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(-1.9, 3.0, num_points)]).astype(np.float32)
    clouds = tuple(PointCloud(int(s * NS_PER_S), "lidar", pts, np.zeros(0, np.float32), np.zeros(0, np.uint16)) for s in steps)
    rgb = rng.integers(0, 255, (188, 621, 3), dtype=np.uint8)
    lab = rng.integers(0, 19, (188, 621), dtype=np.uint8)
    images = tuple(CameraImage(int(s * NS_PER_S), "cam", rgb) for s in steps)
    labels = tuple(CameraImage(int(s * NS_PER_S), "cam", lab) for s in steps)
    K = np.array([[360.0, 0.0, 310.5], [0.0, 360.0, 94.0], [0.0, 0.0, 1.0]])
    camera = PinholeCamera(K, 621, 188, camera_extrinsics([1.5, 0.0, 1.6], [0, 0, 0]))
    return Window(stamp_ns=int(steps[-1] * NS_PER_S), step_stamps_ns=(steps * NS_PER_S).astype(np.int64), dt_s=dt,
                  odom_frame_id="odom", T_odom_from_window=np.eye(3), ego_xyyaw_in_window=ego,
                  agents=agents, clouds=clouds, images=images, labels=labels,
                  T_ego_from_lidar=T_ego_from_lidar, camera=camera)


def _measure(fn, repeats: int, warmup: int = 5) -> tuple[float, float, float]:
    """(median wall ms, p99 wall ms, median process-CPU ms). CPU time (all threads of this
    process) is what the stage costs when the machine is shared; wall time is the latency."""
    for _ in range(warmup):
        fn()
    wall = np.empty(repeats)
    cpu = np.empty(repeats)
    for i in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn()
        wall[i] = (time.perf_counter() - t0) * 1e3
        cpu[i] = (time.process_time() - c0) * 1e3
    w = latency_summary_ms(wall)
    return w["p50_ms"], w["p99_ms"], latency_summary_ms(cpu)["p50_ms"]


def run(repeats: int = 200, num_agents: int = 32, num_points: int = 120_000) -> dict:
    load_before = os.getloadavg()[0]
    config = InputsConfig()
    w = synthetic_window(config, num_agents, num_points)
    cloud = w.clouds[0]

    def bev_raster():
        pts = lidar_points_in_window(cloud.points_in_lidar, w.T_ego_from_lidar, w.ego_xyyaw_in_window[0])
        labels = point_labels_from_camera(pts, w.camera, w.labels[0].pixels)
        return render_bev_static(pts, config.bev, labels)

    def bev_raster_nolabels():
        pts = lidar_points_in_window(cloud.points_in_lidar, w.T_ego_from_lidar, w.ego_xyyaw_in_window[0])
        return render_bev_static(pts, config.bev)

    results = {
        "bev_raster_120k_labels": _measure(bev_raster, repeats),
        "bev_raster_120k_no_labels": _measure(bev_raster_nolabels, repeats),
        "lidar_branch_32_agents": _measure(lambda: build_model_inputs(w, config, ("bev",)), repeats),
        "rgb_branch_32_agents": _measure(lambda: build_model_inputs(w, config, ("frontal",)), repeats),
        "both_modalities_32_agents": _measure(lambda: build_model_inputs(w, config, ("bev", "frontal")), repeats),
    }
    stages: dict[str, float] = {}
    for _ in range(50):
        build_model_inputs(w, config, ("bev", "frontal"), timings=stages)
    return {
        "config": {"num_agents": num_agents, "num_points": num_points, "repeats": repeats,
                   "flow_method": flow_method_label(config.flow_method),
                   "cv2_threads": cv2.getNumThreads(), "cpus": os.cpu_count(),
                   "loadavg_1min_before": round(load_before, 2), "loadavg_1min_after": round(os.getloadavg()[0], 2)},
        "median_p99_ms": {k: [round(v[0], 3), round(v[1], 3)] for k, v in results.items()},
        "median_cpu_ms": {k: round(v[2], 3) for k, v in results.items()},
        "mean_stage_ms_both": {k: round(v / 50, 3) for k, v in stages.items()},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--agents", type=int, default=32)
    parser.add_argument("--points", type=int, default=120_000)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    res = run(args.repeats, args.agents, args.points)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"config: {res['config']}")
    print(f"{'stage':32s} {'median ms':>10s} {'p99 ms':>10s} {'cpu ms':>10s}")
    for name, (med, p99) in res["median_p99_ms"].items():
        print(f"{name:32s} {med:10.3f} {p99:10.3f} {res['median_cpu_ms'][name]:10.3f}")
    print("mean per-stage ms (both modalities):", res["mean_stage_ms_both"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
