"""``crossmodal-demo``: the node in its own process, a synthetic recording replayed over DDS with
the LiDAR muted for a stretch in the middle, a probe recording what the node publishes, then a
printed summary, a summary JSON, a bird's-eye PNG (modes drawn by probability), one camera-overlay
PNG per branch (the node's ``~/overlay``) and a branch/latency timeline PNG.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
import yaml
from rclpy.node import Node

from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.markers import MIN_ALPHA
from crossmodal_ros.core.muting import MuteWindow
from crossmodal_ros.core.readers import stamp_to_ns
from crossmodal_ros.core.run_summary import CycleRecord, summarize_run
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.data.truth_lookup import TruthLookup
from crossmodal_ros.metrics.run_scoring import score_runs
from crossmodal_ros.core.node_config import node_config_from_params_file
from crossmodal_ros.offline.bag_run import run_bag
from crossmodal_ros.offline.birdseye_panels import LIDAR_TOPIC, birdseye_panel, read_inputs
from crossmodal_ros.ros.node_process import spin_in_background, start_predictor, stop_predictor
from crossmodal_ros.ros.probe import PredictorProbe
from crossmodal_ros.ros.replay import replay
from crossmodal_ros.sim.cached_recording import CACHED_DURATION_S, DEMO_SEED, cached_recording
from crossmodal_ros.viz.birdseye import plot_birdseye
from crossmodal_ros.viz.timeline import plot_timeline

logger = logging.getLogger("crossmodal-demo")
REPO = Path(__file__).resolve().parents[2]
MARKERS_TOPIC = "/crossmodal_predictor/markers"
OVERLAY_TOPIC = "/crossmodal_predictor/overlay"  # ~/overlay of the node (outputs.overlay)
BRANCH_TOPIC = "/crossmodal_predictor/active_branch"


class OverlayCollector(Node):
    """Keeps every overlay image the node publishes, tagged with the branch announced last."""

    def __init__(self):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import Image
        from std_msgs.msg import String

        super().__init__("crossmodal_demo_overlay")
        self.branch = "?"
        self.images: list[tuple[int, str, np.ndarray]] = []  # (stamp_ns, branch, RGB pixels)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(String, BRANCH_TOPIC, self._on_branch, latched)
        self.create_subscription(Image, OVERLAY_TOPIC, self._on_image, qos_profile_sensor_data)

    def _on_branch(self, msg) -> None:
        self.branch = str(msg.data)

    def _on_image(self, msg) -> None:
        if msg.encoding != "rgb8":
            return
        pixels = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)[:, : msg.width * 3]
        self.images.append((stamp_to_ns(msg.header.stamp), self.branch, pixels.reshape(msg.height, msg.width, 3).copy()))


def write_overlay_pngs(out_dir: Path, images: list, picks: dict[str, int]) -> dict[str, Path]:
    """``overlay_<branch>.png`` per branch: the image of that branch nearest the picked stamp."""
    import cv2

    written = {}
    for branch, stamp in picks.items():
        cands = [(abs(t - stamp), t, px) for t, b, px in images if b == branch]
        if cands:
            _, _, px = min(cands, key=lambda c: c[0])
            path = out_dir / f"overlay_{branch}.png"
            cv2.imwrite(str(path), np.ascontiguousarray(px[:, :, ::-1]))
            written[branch] = path
    return written


def node_params(extrinsics: dict, checkpoint: str | None) -> list[str]:
    """The demo's ``-p`` overrides: diagnostics every cycle, all modes drawn, the recording's rig."""
    params = ["cycle.diagnostics_period_s:=0.0", "markers.max_modes:=20", "outputs.overlay:=true",
              "overlay.rate_hz:=2.0", "overlay.compressed:=false"]
    lidar, cam = extrinsics.get("lidar", {}), extrinsics.get("camera_front", {})
    for name, value in (("extrinsics.lidar_xyz_m", lidar.get("xyz_m")), ("extrinsics.lidar_rpy_rad", lidar.get("rpy_rad")),
                        ("extrinsics.camera_xyz_m", cam.get("body_xyz_m")), ("extrinsics.camera_rpy_rad", cam.get("body_rpy_rad"))):
        if value is not None:
            params.append(f"{name}:=[{', '.join(f'{float(v):.6f}' for v in value)}]")
    if checkpoint:
        params.append(f"model.checkpoint:={checkpoint}")
    return params


def cycles_from_outputs(probe: PredictorProbe) -> list[CycleRecord]:
    """Cycle records from the received markers (branch from the namespace) and diagnostics."""
    latency, backend, branch_at = {}, {}, {}
    for arr in probe.recording.decoded(DIAGNOSTICS_TOPIC):
        for s in arr.status:
            if s.name.endswith(": branch"):
                values = {kv.key: kv.value for kv in s.values}
                t = stamp_to_ns(arr.header.stamp)
                latency[t] = float(values.get("cycle_latency_ms", "nan"))
                backend[t] = values.get("backend", "?")
                branch_at[t] = values.get("branch", "?")
    cycles = []
    for arr in probe.recording.decoded(MARKERS_TOPIC):
        if not arr.markers:
            continue
        t = stamp_to_ns(arr.markers[0].header.stamp)
        modes: dict[int, dict[int, np.ndarray]] = {}
        branch = branch_at.get(t)
        for m in arr.markers[1:]:
            b, _, mode = m.ns.partition("/mode_")
            if not mode.isdigit():  # text labels (ns <branch>/label)
                continue
            branch = branch or b
            # alpha = 0.15 + 0.85 sqrt(p) (core.markers.probability_alpha): the probability back
            p = ((float(m.color.a) - MIN_ALPHA) / (1.0 - MIN_ALPHA)) ** 2
            modes.setdefault(int(m.id), {})[int(mode)] = (np.array([[q.x, q.y] for q in m.points[1:]]), p)
        ids = np.array(sorted(modes), dtype=np.int64)
        traj = probs = None
        if len(ids):  # agents with fewer modes (probability-0 modes are not drawn) repeat their last one at p = 0
            k = max(len(modes[i]) for i in ids)
            rows = [[modes[i][r] for r in sorted(modes[i])] for i in ids]
            traj = np.stack([np.stack([r[min(j, len(r) - 1)][0] for j in range(k)]) for r in rows])
            probs = np.array([[r[j][1] if j < len(r) else 0.0 for j in range(k)] for r in rows])
            probs = probs / np.maximum(probs.sum(axis=1, keepdims=True), 1e-9)
        cycles.append(CycleRecord(t, branch or "?", backend.get(t, "?"), latency.get(t), ids, traj,
                                  probabilities=probs))
    return cycles


def model_name_from_log(node_log: Path) -> str:
    """The model the node announced at start-up ("predicting with <name>; ...")."""
    for line in node_log.read_text(errors="replace").splitlines():
        if "predicting with " in line:
            return line.split("predicting with ", 1)[1].split(";", 1)[0]
    return "?"


def print_summary(summary: dict, paths: dict) -> None:
    lat = summary["latency_ms"]
    lines = [
        "", "crossmodal_ros demo summary", "=" * 27,
        f"model:            {summary.get('model', '?')}  (backends: {summary['backends']})",
        f"cycles:           {summary['cycles']}  (silent: {summary['silent_cycles']})",
        "branch timeline:  " + ", ".join(f"{t:.1f}s {b}" for t, b in summary["branch_timeline"]),
        f"failover delay:   {summary['failover_delay_s']} s (last LiDAR message -> first non-lidar cycle)",
        f"cycle latency:    p50 {lat['p50_ms']} ms, p99 {lat['p99_ms']} ms, max {lat['max_ms']} ms",
    ]
    for method, blocks in summary["metrics"].items():  # every method on the same rows (metrics.run_scoring)
        for branch, m in sorted(blocks.get("K=6", {}).items()):
            top = blocks.get("N=1", {}).get(branch, {}).get("minFDE", {}).get("4s")
            top_text = f"most probable FDE@4s {top:.2f} m, " if top is not None else ""
            lines.append(f"{method:>20} on {branch:>11} cycles: {top_text}minADE_6@4s {m['minADE']['4s']:.2f} m, "
                         f"minFDE_6@4s {m['minFDE']['4s']:.2f} m, MR {m['MR']['4s']:.2f} over {m['count']} predictions "
                         f"(served by {blocks.get('served', {}).get(branch)})")
    lines += [f"{k}: {v}" for k, v in paths.items()]
    print("\n".join(lines))


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-demo", description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=DEMO_SEED,
                   help="scene seed (default outside the train/val/test suite seeds, so the model has not seen it)")
    p.add_argument("--duration-s", type=float, default=CACHED_DURATION_S)
    p.add_argument("--mute-start-s", type=float, default=12.0, help="LiDAR muted from here (s from start)")
    p.add_argument("--mute-end-s", type=float, default=20.0, help="... to here")
    p.add_argument("--out", type=Path, default=REPO / "out" / "demo")
    p.add_argument("--cache", type=Path, default=REPO / ".cache")
    p.add_argument("--domain-id", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "61") or 61))
    p.add_argument("--bag", type=Path, help="replay this recording instead of the synthetic one "
                   "(ground_truth.npz and extrinsics.yaml are looked for beside it)")
    p.add_argument("--checkpoint", help="model.checkpoint for the node (default: the shipped model)")
    p.add_argument("--params-file", type=Path, default=REPO / "config" / "crossmodal_predictor.yaml")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-demo] %(message)s")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    profile = REPO / "config" / "fastdds_large_messages.xml"
    if profile.is_file():
        os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))
    args.out.mkdir(parents=True, exist_ok=True)
    if args.bag is not None:
        rec_dir, bag = args.bag.parent, args.bag
    else:
        rec_dir, bag = cached_recording(args.cache, args.seed, args.duration_s)
    extrinsics_path = next(rec_dir.rglob("extrinsics.yaml"), None)
    extrinsics = yaml.safe_load(extrinsics_path.read_text()) if extrinsics_path else {}
    truth_path = next(rec_dir.rglob("ground_truth.npz"), None)
    mute = MuteWindow(LIDAR_TOPIC, args.mute_start_s, args.mute_end_s)

    node_log = args.out / "node.log"
    logger.info("starting the node (log: %s)", node_log)
    with open(node_log, "w") as log:
        node_proc = start_predictor(args.domain_id, node_params(extrinsics, args.checkpoint), stdout=log,
                                    params_file=args.params_file)
    rclpy.init(domain_id=args.domain_id)
    probe = PredictorProbe()
    executor = spin_in_background(probe)
    overlays = OverlayCollector()
    executor.add_node(overlays)
    try:
        if not probe.wait_for_predictor(60.0):
            logger.error("the node did not come up within 60 s; see %s", node_log)
            return 1
        replay_node = Node("crossmodal_demo_replay")
        logger.info("replaying %s with %s muted from %.0f s to %.0f s", bag, LIDAR_TOPIC, mute.start_s, mute.end_s)
        replay(bag, mutes=[f"{LIDAR_TOPIC}@{mute.start_s}-{mute.end_s}"], wait_s=15.0, node=replay_node)
        time.sleep(1.5)  # let the last cycles arrive
        if node_proc.poll() is not None:
            logger.error("the node exited with code %s during the replay; see %s", node_proc.returncode, node_log)
    finally:
        stop_predictor(node_proc)
        executor.shutdown()
        rclpy.try_shutdown()

    start_ns, tracks_stamps, lidar_stamps, tracks, ego = read_inputs(bag, mute)
    truth = TruthLookup(truth_path) if truth_path else None
    cycles = cycles_from_outputs(probe)
    model = model_name_from_log(node_log)
    metrics = None
    if truth is not None:  # the baselines offline, scored on the very same (stamp, track) rows as the node
        cv_config = node_config_from_params_file(args.params_file, {"model.checkpoint": "constant_velocity"})
        offline = run_bag(bag, cv_config, [mute], progress=False)
        node_key = model if model not in offline.baseline_cycles and model != "constant_velocity" else f"{model}_node"
        metrics, _ = score_runs({node_key: cycles, "constant_velocity": offline.cycles, **offline.baseline_cycles},
                                truth, bag.name)
    summary = summarize_run(cycles, tracks_stamps, lidar_stamps, [mute], LIDAR_TOPIC, start_ns, metrics)
    summary["model"] = model
    summary["recording"] = str(bag)
    summary_path = args.out / "summary.json"
    summary_path.write_text(json.dumps(summary, indent=2))
    outputs_bag = args.out / "predictions_bag"
    if outputs_bag.exists():
        import shutil

        shutil.rmtree(outputs_bag)
    probe.write_bag(outputs_bag)

    t_s = np.array([(c.stamp_ns - start_ns) / NS_PER_S for c in cycles])
    timeline_png = plot_timeline(args.out / "timeline.png", t_s, [c.branch for c in cycles],
                                 np.array([c.latency_ms if c.latency_ms is not None else np.nan for c in cycles]),
                                 [(mute.start_s, mute.end_s)], "active branch and cycle latency (LiDAR muted in orange)")
    T_ego_from_lidar = se3_from_xyz_rpy(extrinsics.get("lidar", {}).get("xyz_m", (1.0, 0.0, 1.8)),
                                        extrinsics.get("lidar", {}).get("rpy_rad", (0.0, 0.0, 0.0)))
    panels = []
    picks: dict[str, int] = {}
    for branch, t_pick in (("lidar", mute.start_s - 2.0), ("rgb", (mute.start_s + mute.end_s) / 2)):
        candidates = [c for c in cycles if c.branch == branch and c.track_ids is not None and len(c.track_ids)]
        if candidates:
            c = min(candidates, key=lambda c: abs((c.stamp_ns - start_ns) / NS_PER_S - t_pick))
            picks[branch] = c.stamp_ns
            panels.append(birdseye_panel(f"{branch} branch at t = {(c.stamp_ns - start_ns) / NS_PER_S:.1f} s ({c.backend})",
                                         c, tracks, ego, truth, bag, T_ego_from_lidar))
    paths = {"summary JSON": summary_path, "timeline PNG": timeline_png, "outputs bag": outputs_bag, "node log": node_log}
    if panels:
        paths["bird's-eye PNG"] = plot_birdseye(args.out / "birdseye.png", panels)
    for branch, path in write_overlay_pngs(args.out, overlays.images, picks).items():
        paths[f"overlay PNG ({branch})"] = path
    print_summary(summary, paths)
    ok = summary["cycles"] > 0 and summary["silent_cycles"] == 0 and summary["failover_delay_s"] is not None
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
