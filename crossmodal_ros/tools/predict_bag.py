"""``crossmodal-predict-bag BAG --out OUT``: the node's pipeline over a bag, offline, without DDS.

Deterministic (``offline.bag_run``): predictions (markers + branch + diagnostics) go to a new bag
that Foxglove/RViz can open, and a summary JSON (see ``core.run_summary``) is written beside it.
With ground truth, the summary's ``metrics`` score the model and the baselines (constant velocity,
Kalman CV and CTRV, lane following where a ``lane_graph.json`` is beside the bag) on the same
cycles and agents (``metrics.run_scoring``); they are printed as Markdown tables too, and ``--json J``
writes them with their per-agent errors (``J.npz``) for ``crossmodal-compare`` (views ``lidar``,
``rgb``, ``rgb_own``, ``motion_only``). A recording
whose topics have other names is read with ``--remap FROM:=TO`` (``core.remapping``: as the
node's ``--ros-args -r``); ``--mute`` names the node's topics.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.core.muting import parse_mute
from crossmodal_ros.core.node_config import node_config_from_params_file
from crossmodal_ros.core.remapping import REMAP_HELP, parse_input_remaps
from crossmodal_ros.inference.predictor_loading import PredictorLoadError
from crossmodal_ros.metrics.tables import results_to_markdown, write_evaluation
from crossmodal_ros.offline.bag_run import DEFAULT_BASELINES, find_ground_truth, run_bag

logger = logging.getLogger("crossmodal-predict-bag")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-predict-bag", description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path, help="input rosbag2 folder")
    p.add_argument("--out", type=Path, required=True, help="output bag folder for markers/branch/diagnostics (must not exist)")
    p.add_argument("--mute", action="append", default=[], metavar="TOPIC[@START-END]",
                   help="as crossmodal-replay (the node's topic, after --remap)")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO", help=REMAP_HELP)
    p.add_argument("--summary-json", type=Path, help="write the run summary here (default OUT/../<out>_summary.json)")
    p.add_argument("--json", type=Path,
                   help="with ground truth: write the metrics here and the per-agent errors beside it (.npz), "
                        "one view per branch as crossmodal-compare reads them")
    p.add_argument("--params-file", type=Path, help="the node's ros__parameters YAML")
    p.add_argument("--checkpoint", help="model.checkpoint override ('constant_velocity' for none)")
    p.add_argument("--ground-truth", type=Path, help="ground_truth.npz (default: found beside the bag)")
    p.add_argument("--baselines", nargs="*", default=list(DEFAULT_BASELINES),
                   help="baselines scored on the same cycles (default: all; none: --baselines)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-predict-bag] %(message)s")
    try:
        mutes = [parse_mute(m) for m in args.mute]
        remaps = parse_input_remaps(args.remap)
        overrides = {"model.checkpoint": args.checkpoint} if args.checkpoint else {}
        config = node_config_from_params_file(args.params_file, overrides)
        if args.out.exists():
            raise ConfigError(f"--out {args.out} already exists")
        if not args.bag.exists():
            raise ConfigError(f"bag {args.bag} does not exist")
        truth = args.ground_truth or find_ground_truth(args.bag)
        if args.json is not None and truth is None:
            raise ConfigError("--json needs ground truth (ground_truth.npz beside the bag or --ground-truth)")
        run = run_bag(args.bag, config, mutes, args.out, truth, baselines=tuple(args.baselines), remaps=remaps)
    except (ConfigError, PredictorLoadError, ValueError) as err:
        logger.error("%s", err)
        return 2
    summary_path = args.summary_json or args.out.with_name(args.out.name + "_summary.json")
    summary_path.write_text(json.dumps(run.summary, indent=2))
    logger.info("wrote %s and %s", args.out, summary_path)
    if args.json is not None:
        write_evaluation(run.summary["metrics"], run.records.to_npz_arrays(), args.json)
        logger.info("wrote %s and its per-agent errors %s", args.json, args.json.with_suffix(".npz"))
    print(json.dumps({k: v for k, v in run.summary.items() if k != "metrics"}, indent=2))
    if run.summary.get("metrics"):
        print(results_to_markdown(run.summary["metrics"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
