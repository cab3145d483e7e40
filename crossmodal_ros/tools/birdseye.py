"""Bird's-eye pictures of several models on one recording, side by side: ``python -m crossmodal_ros.tools.birdseye BAG --checkpoint A.pt B.pt --out cmp.png``.

    python -m crossmodal_ros.tools.birdseye BAG --checkpoint A.pt B.pt [--label a b] [--at-s 8]
        [--params-file P] [--param model.latent_scale=1.0 ...] --out cmp.png

Each checkpoint runs over the recording offline with the node's engine (``offline.bag_run.run_bag``,
the node's parameters from ``--params-file`` and ``--param`` overrides, no muting) and is drawn at
the same cycle: the one nearest ``--at-s`` seconds after the recording's start that every model
served. A panel shows the LiDAR sweep, 2 s of past tracks, the published modes (alpha and width by
probability, as the node's markers) and the true futures (``ground_truth.npz`` beside the bag).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import yaml

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.node_config import node_config_from_params_file
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.data.truth_lookup import TruthLookup
from crossmodal_ros.inference.predictor_loading import PredictorLoadError
from crossmodal_ros.offline.bag_run import find_ground_truth, run_bag
from crossmodal_ros.offline.birdseye_panels import birdseye_panel, read_inputs
from crossmodal_ros.viz.birdseye import plot_birdseye

logger = logging.getLogger("crossmodal_ros.tools.birdseye")


def parse_params(items: list[str]) -> dict:
    """``["model.latent_scale=1.0", ...]`` -> ``{"model.latent_scale": 1.0}`` (values read as YAML)."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--param {item!r}: expected KEY=VALUE")
        out[key] = yaml.safe_load(value)
    return out


def common_stamp(runs: list[list], start_ns: int, at_s: float) -> int:
    """The stamp nearest ``start_ns + at_s`` among the cycles with agents that every run has."""
    stamps = None
    for cycles in runs:
        have = {c.stamp_ns for c in cycles if c.track_ids is not None and len(c.track_ids) and c.trajectories is not None}
        stamps = have if stamps is None else stamps & have
    if not stamps:
        raise ValueError("no cycle with agents is common to every model's run")
    target = start_ns + at_s * NS_PER_S
    return min(stamps, key=lambda s: abs(s - target))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crossmodal-birdseye", description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path, help="recording (rosbag2 folder; ground_truth.npz beside it)")
    p.add_argument("--checkpoint", nargs="+", required=True, help="checkpoint files (or a baseline name), one panel each")
    p.add_argument("--label", nargs="*", default=[], help="panel titles (default: the checkpoints' names)")
    p.add_argument("--at-s", type=float, default=8.0, help="seconds after the recording's start")
    p.add_argument("--params-file", type=Path, help="the node's ros__parameters YAML")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="node parameter override")
    p.add_argument("--extent-m", type=float, default=35.0, help="half width of each panel around the ego (m)")
    p.add_argument("--out", type=Path, required=True, help="output PNG")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-birdseye] %(message)s")
    try:
        overrides = parse_params(args.param)
        truth_path = find_ground_truth(args.bag)
        runs, configs = [], []
        for ckpt in args.checkpoint:
            config = node_config_from_params_file(args.params_file, {**overrides, "model.checkpoint": ckpt})
            logger.info("running %s over %s", ckpt, args.bag)
            runs.append(run_bag(args.bag, config, [], progress=False, baselines=()).cycles)
            configs.append(config)
        start_ns, _, _, tracks, ego = read_inputs(args.bag)
        stamp = common_stamp(runs, start_ns, args.at_s)
    except (ConfigError, PredictorLoadError, ValueError, FileNotFoundError) as err:
        logger.error("%s", err)
        return 2
    truth = TruthLookup(truth_path) if truth_path else None
    panels = []
    for i, (cycles, config) in enumerate(zip(runs, configs)):
        cycle = next(c for c in cycles if c.stamp_ns == stamp)
        label = args.label[i] if i < len(args.label) else Path(args.checkpoint[i]).stem
        ext = config.extrinsics
        T_ego_from_lidar = se3_from_xyz_rpy(ext.lidar_xyz_m, ext.lidar_rpy_rad)
        title = f"{label}: t = {(stamp - start_ns) / NS_PER_S:.1f} s, {cycle.branch} ({cycle.backend})"
        panels.append(birdseye_panel(title, cycle, tracks, ego, truth, args.bag, T_ego_from_lidar))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot_birdseye(args.out, panels, extent_m=args.extent_m)
    logger.info("wrote %s (%d panels, cycle at %.1f s)", args.out, len(panels), (stamp - start_ns) / NS_PER_S)
    return 0


if __name__ == "__main__":
    sys.exit(main())
