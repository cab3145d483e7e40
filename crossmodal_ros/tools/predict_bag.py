"""``crossmodal-predict-bag BAG --out OUT``: the node's pipeline over a bag, offline, without DDS.

Deterministic: messages are fed to the same ``PredictionEngine`` the node runs, in bag order;
predictions (markers + branch + diagnostics) go to a new bag that Foxglove/RViz can open, and
a summary JSON (see ``core.run_summary``) is written beside it.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from dataclasses import dataclass
from pathlib import Path

from rosbags.highlevel import AnyReader
from tqdm import tqdm

from crossmodal_ros.core.config_loading import ConfigError, config_from_dict
from crossmodal_ros.core.diagnostics import cycle_statuses
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.markers import line_strips
from crossmodal_ros.core.muting import MuteWindow, is_muted, parse_mute
from crossmodal_ros.core.node_config import NodeConfig, unflatten, validate
from crossmodal_ros.core.predictor_loading import PredictorLoadError, load_predictor
from crossmodal_ros.core.readers import header_stamp_ns
from crossmodal_ros.core.run_summary import CycleRecord, summarize_run
from crossmodal_ros.data.prediction_bag import PredictionBagWriter
from crossmodal_ros.data.truth_lookup import TruthLookup

logger = logging.getLogger("crossmodal-predict-bag")
NS = 1_000_000_000


@dataclass
class BagRun:
    summary: dict
    cycles: list[CycleRecord]


def node_config_from_params_file(path: Path | None, overrides: dict | None = None) -> NodeConfig:
    """NodeConfig from a ros__parameters YAML (the node's params file), plus dotted overrides."""
    import yaml

    flat: dict = {}
    if path is not None:
        data = yaml.safe_load(Path(path).read_text()) or {}
        for section in data.values():
            params = dict((section or {}).get("ros__parameters", {}))
            params.pop("use_sim_time", None)
            flat.update(_flatten_dict(params))
    flat.update(overrides or {})
    return validate(config_from_dict(NodeConfig, unflatten({k: tuple(v) if isinstance(v, list) else v
                                                            for k, v in flat.items()}), where="parameters"))


def _flatten_dict(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten_dict(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def find_ground_truth(bag: Path) -> Path | None:
    """``ground_truth.npz`` beside the bag folder or inside it (synthetic recordings)."""
    for candidate in (bag / "ground_truth.npz", bag.parent / "ground_truth.npz"):
        if candidate.is_file():
            return candidate
    return None


def run_bag(bag: Path, config: NodeConfig, mutes: list[MuteWindow], out_bag: Path | None = None,
            truth_path: Path | None = None, progress: bool = True) -> BagRun:
    """Run the engine over ``bag`` (muting as given) and return the summary and cycle records."""
    predictor, model_name, inputs = load_predictor(config.model)
    engine = PredictionEngine(config, predictor, inputs)
    t = config.topics
    handlers = {t.lidar_points: engine.on_cloud, t.camera_image: engine.on_image, t.camera_info: engine.on_camera_info,
                t.odometry: engine.on_odometry}
    if t.camera_semantic:
        handlers[t.camera_semantic] = engine.on_semantic
    cycles: list[CycleRecord] = []
    tracks_stamps, lidar_stamps = [], []
    writer = PredictionBagWriter(out_bag) if out_bag is not None else None
    with AnyReader([bag]) as reader:
        start_ns = reader.start_time
        conns = [c for c in reader.connections if c.topic in handlers or c.topic == t.tracked_objects]
        total = sum(c.msgcount for c in conns)
        for conn, t_ns, raw in tqdm(reader.messages(connections=conns), total=total, disable=not progress,
                                    desc=f"predict {bag.name}", unit="msg"):
            if is_muted(mutes, conn.topic, (t_ns - start_ns) / NS):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic != t.tracked_objects:
                handlers[conn.topic](msg)
                if conn.topic == t.lidar_points:
                    lidar_stamps.append(header_stamp_ns(msg) or t_ns)
                continue
            result = engine.on_tracks(msg)
            if result is None:
                continue
            tracks_stamps.append(result.stamp_ns)
            pred = result.predictions
            if pred is None:
                continue
            cycles.append(CycleRecord(result.stamp_ns, result.decision.branch, result.backend, result.latency_ms,
                                      pred.track_ids, pred.trajectories))
            if writer is not None:
                strips = line_strips(pred, config.markers.max_modes, config.markers.height_m)
                writer.write_cycle(pred.stamp_ns, pred.frame_id, strips, config.markers, result.decision.branch,
                                   cycle_statuses(result, engine.problems, engine.cycles, engine.overruns, model_name))
    if writer is not None:
        writer.close()
    truth = TruthLookup(truth_path, inputs.predicted_steps, inputs.dt_s) if truth_path is not None else None
    summary = summarize_run(cycles, tracks_stamps, lidar_stamps, mutes, t.lidar_points, start_ns, truth)
    summary["model"] = model_name
    summary["problems"] = {p.code: p.count for p in engine.problems.values()}
    return BagRun(summary, cycles)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-predict-bag", description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path, help="input rosbag2 folder")
    p.add_argument("--out", type=Path, required=True, help="output bag folder for markers/branch/diagnostics (must not exist)")
    p.add_argument("--mute", action="append", default=[], metavar="TOPIC[@START-END]", help="as crossmodal-replay")
    p.add_argument("--summary-json", type=Path, help="write the run summary here (default OUT/../<out>_summary.json)")
    p.add_argument("--params-file", type=Path, help="the node's ros__parameters YAML")
    p.add_argument("--checkpoint", help="model.checkpoint override ('constant_velocity' for none)")
    p.add_argument("--ground-truth", type=Path, help="ground_truth.npz (default: found beside the bag)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-predict-bag] %(message)s")
    try:
        mutes = [parse_mute(m) for m in args.mute]
        overrides = {"model.checkpoint": args.checkpoint} if args.checkpoint else {}
        config = node_config_from_params_file(args.params_file, overrides)
        if args.out.exists():
            raise ConfigError(f"--out {args.out} already exists")
        if not args.bag.exists():
            raise ConfigError(f"bag {args.bag} does not exist")
        truth = args.ground_truth or find_ground_truth(args.bag)
        run = run_bag(args.bag, config, mutes, args.out, truth)
    except (ConfigError, PredictorLoadError, ValueError) as err:
        logger.error("%s", err)
        return 2
    summary_path = args.summary_json or args.out.with_name(args.out.name + "_summary.json")
    summary_path.write_text(json.dumps(run.summary, indent=2))
    logger.info("wrote %s and %s", args.out, summary_path)
    print(json.dumps(run.summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
