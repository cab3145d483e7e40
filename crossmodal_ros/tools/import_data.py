"""``crossmodal-import``: real data into the project's formats (see docs/real-data.md).

    crossmodal-import av2 LOG_DIR --out DIR            AV2 sensor log -> DIR/bag + ground_truth.npz + sidecars
    crossmodal-import av2-score DIR --checkpoint C --json J
                                                       predict-bag engine over DIR/bag: the model and the
                                                       baselines on the same cycles, per class, all and moving
                                                       agents, which branch/backend served the rows (+ .md, .npz)
    crossmodal-import eth-ucy --split train --obs 8 --pred 12 --out DS
                                                       ETH/UCY windows -> TrajectoryDataset (crossmodal-train)
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from crossmodal_ros.core.stamps import NS_PER_S

LOG = logging.getLogger("crossmodal-import")
#: An agent is "moving" when its true position 4 s ahead is at least this far from its current one.
MOVING_MIN_DISPLACEMENT_M = 1.0


def _cmd_av2(args) -> int:
    from crossmodal_ros.data.av2 import import_log

    summary = import_log(args.log_dir, args.out, max_points=args.max_points, with_lidar=not args.no_lidar,
                         with_map=not args.no_map, map_resolution_m=args.map_resolution_m)
    summary.pop("track_uuid_of_id", None)
    print(json.dumps(summary, indent=1))
    return 0


def moving_filter(truth, moving_min_m: float = MOVING_MIN_DISPLACEMENT_M):
    """Row filter of ``metrics.run_scoring``: the agent's true position 4 s ahead is at least
    ``moving_min_m`` from its true position now."""

    def keep(track_id: int, stamp_ns: int, future: np.ndarray, class_id: int) -> bool:
        now = truth.position_now(track_id, stamp_ns)
        return now is not None and float(np.hypot(*(future[-1] - now))) >= moving_min_m

    return keep


def model_served(summary_backends: dict, baseline_names) -> int:
    """Cycles a run's model served (backends other than the kinematic fallbacks)."""
    return int(sum(n for b, n in summary_backends.items() if b not in baseline_names))


def _cmd_av2_score(args) -> int:
    from crossmodal_ros.core.node_config import node_config_from_params_file
    from crossmodal_ros.core.predictor import BASELINE_PREDICTORS, CONSTANT_VELOCITY
    from crossmodal_ros.data.truth_lookup import TruthLookup
    from crossmodal_ros.metrics.evaluation import EvaluationRecords
    from crossmodal_ros.metrics.run_scoring import score_runs
    from crossmodal_ros.metrics.tables import results_to_markdown, write_evaluation
    from crossmodal_ros.offline.bag_run import DEFAULT_BASELINES, run_bag

    rec = Path(args.recording)
    bag = rec / "bag" if (rec / "bag").is_dir() else rec
    gt_path = bag.parent / "ground_truth.npz"
    steps, dt_s = 10, 0.4
    truth = TruthLookup(gt_path, steps, dt_s)
    name = args.name if args.checkpoint else CONSTANT_VELOCITY
    config = node_config_from_params_file(args.params_file, {"model.checkpoint": args.checkpoint or CONSTANT_VELOCITY,
                                                             "model.num_samples": args.samples})
    # one engine run: the model (or constant velocity) and every baseline on the very same windows
    run = run_bag(bag, config, [], None, None, progress=False, baselines=DEFAULT_BASELINES)
    runs = {name: run.cycles, **run.baseline_cycles}
    served = model_served(run.summary.get("backends", {}), BASELINE_PREDICTORS)
    warning = None
    if args.checkpoint and served == 0:
        warning = (f"the model never ran: every cycle was served by {sorted(run.summary.get('backends', {}))} "
                   f"(branches {sorted({c.branch for c in run.cycles})}); the '{name}' rows are that fallback, "
                   "not the model (a log without LiDAR sweeps runs motion_only)")
        LOG.warning("WARNING: %s", warning)
    paths: dict | None = {} if args.paths else None
    results_all, rec_all = score_runs(runs, truth, rec.name, dt_s, steps, view="bev", paths=paths)
    results_moving, rec_moving = score_runs(runs, truth, rec.name, dt_s, steps, view="bev_moving",
                                            row_filter=moving_filter(truth, args.moving_min_m))
    results: dict = {"_meta": {"recording": str(rec), "moving_min_displacement_m": args.moving_min_m,
                               "model_cycles": served, "backends": run.summary.get("backends", {}),
                               "branch_timeline": run.summary.get("branch_timeline"), "warning": warning,
                               "note": "every method on the same (stamp, track) rows: view 'bev' = all agents with "
                                       "a complete 4 s future, 'bev_moving' = those moving at least "
                                       f"{args.moving_min_m} m in 4 s; 'served' = branch: backend of the scored "
                                       "cycles; docs/evaluation.md"}}
    for part in (results_all, results_moving):
        for method, blocks in part.items():
            for block, by_view in blocks.items():
                results.setdefault(method, {}).setdefault(block, {}).update(by_view)
    records = EvaluationRecords(tables={**rec_all.tables, **rec_moving.tables})
    write_evaluation(results, records.to_npz_arrays(), args.json)
    if paths:
        np.savez_compressed(args.paths, **paths["bev"])
    md = results_to_markdown({k: v for k, v in results.items() if not k.startswith("_")})
    if warning:
        md = f"**WARNING: {warning}**\n\n" + md
    Path(args.json).with_suffix(".md").write_text(md + "\n")
    print(md)
    if args.plot:
        plot_cycle(run.cycles, gt_path, args.plot, f"{rec.name[:8]}: {name}", args.plot_time_s)
    return 0


def plot_cycle(cycles, gt_path: Path, out_png: str, title: str, at_s: float = 6.0, radius_m: float = 45.0) -> None:
    """Top-down odom view of one cycle: every track's true path (grey, past solid black), the
    predicted modes (blue) of agents near the ego, the ego (red triangle)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gt = np.load(gt_path)
    cyc = [c for c in cycles if c.trajectories is not None and c.track_ids is not None]
    t0 = cyc[0].stamp_ns
    c = min(cyc, key=lambda c: abs((c.stamp_ns - t0) / NS_PER_S - at_s))
    e = int(np.argmin(np.abs(gt["ego_stamp_ns"] - c.stamp_ns)))
    ex, ey = gt["ego_x_m"][e], gt["ego_y_m"][e]
    fig, ax = plt.subplots(figsize=(6.5, 6.5), dpi=80)
    for aid in np.unique(gt["agent_id"]):
        m = gt["agent_id"] == aid
        st, x, y = gt["stamp_ns"][m], gt["x_m"][m], gt["y_m"][m]
        o = np.argsort(st)
        st, x, y = st[o], x[o], y[o]
        ax.plot(x, y, color="0.8", lw=0.8)
        past = (st <= c.stamp_ns) & (st >= c.stamp_ns - 2 * NS_PER_S)
        fut = (st >= c.stamp_ns) & (st <= c.stamp_ns + 4 * NS_PER_S)
        ax.plot(x[past], y[past], "k-", lw=1.5)
        ax.plot(x[fut], y[fut], color="tab:green", lw=1.5)
    for k, tid in enumerate(c.track_ids):
        modes = np.asarray(c.trajectories[k])
        if np.hypot(modes[0, 0, 0] - ex, modes[0, 0, 1] - ey) > radius_m:
            continue
        for mode in modes:
            ax.plot(mode[:, 0], mode[:, 1], color="tab:blue", alpha=0.5, lw=1.0, zorder=3)
    ax.plot([ex], [ey], "r^", ms=9)
    ax.set_xlim(ex - radius_m, ex + radius_m)
    ax.set_ylim(ey - radius_m, ey + radius_m)
    ax.set_aspect("equal")
    ax.set_title(f"{title} at t = {(c.stamp_ns - t0) / NS_PER_S:.1f} s\nblack: past 2 s, green: true 4 s, "
                 "blue: predicted modes, red: ego", fontsize=9)
    ax.set_xlabel("odom x (m)")
    ax.set_ylabel("odom y (m)")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)


def _cmd_eth_ucy(args) -> int:
    from crossmodal_ros.data import eth_ucy

    if args.split_dir:
        files = [f for d in args.split_dir for f in eth_ucy.folder_files(d)]
    else:
        root = Path(args.data_root) if args.data_root else eth_ucy.default_data_root()
        scenes = [args.scene] if args.scene else list(eth_ucy.SCENES)
        by_name: dict[str, Path] = {}
        for s in scenes:  # the union of the folds' files, each file once (they are identical copies)
            for f in eth_ucy.split_files(root, s, args.split):
                by_name.setdefault(f.name, f)
        files = sorted(by_name.values())
    windows = eth_ucy.load_windows(files, args.obs, args.pred, args.stride, args.max_agents)
    cfg = eth_ucy.inputs_config(args.obs, args.pred, args.max_agents, args.num_neighbors)
    desc = eth_ucy.write_dataset(windows, args.out, cfg, augment_rotations=args.augment_rotations, seed=args.seed)
    print(json.dumps({"files": [str(f) for f in files], **desc["totals"]}, indent=1))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-import", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("av2", help="AV2 sensor log -> rosbag2 recording")
    a.add_argument("log_dir", type=Path)
    a.add_argument("--out", type=Path, required=True, help="output recording folder (DIR/bag must not exist)")
    a.add_argument("--max-points", type=int, default=30000, help="LiDAR points kept per sweep (0 = all)")
    a.add_argument("--no-lidar", action="store_true")
    a.add_argument("--no-map", action="store_true")
    a.add_argument("--map-resolution-m", type=float, default=0.5)
    a.set_defaults(func=_cmd_av2)
    s = sub.add_parser("av2-score", help="score the node's predictions on an imported recording")
    s.add_argument("recording", help="folder written by 'crossmodal-import av2' (or its bag)")
    s.add_argument("--checkpoint", default="", help="model checkpoint; empty = constant velocity only")
    s.add_argument("--name", default="model")
    s.add_argument("--samples", type=int, default=20)
    s.add_argument("--params-file", type=Path, default=None)
    s.add_argument("--moving-min-m", type=float, default=MOVING_MIN_DISPLACEMENT_M)
    s.add_argument("--json", required=True)
    s.add_argument("--plot", default=None, help="PNG of one cycle's predictions over the true tracks")
    s.add_argument("--plot-time-s", type=float, default=6.0)
    s.add_argument("--paths", default=None,
                   help="also write an .npz of every scored row's true future and each method's most probable "
                        "mode (odom, metres; stamp_ns, track_id, class_id, truth, <method>)")
    s.set_defaults(func=_cmd_av2_score)
    e = sub.add_parser("eth-ucy", help="ETH/UCY files -> TrajectoryDataset")
    e.add_argument("--data-root", default=None, help="default $CROSSMODAL_DATA_DIR/eth_ucy")
    e.add_argument("--scene", default=None, help="one leave-one-out fold (default: union of all folds' files)")
    e.add_argument("--split", default="train")
    e.add_argument("--split-dir", action="append", default=[], help="folder(s) of *.txt instead of --scene/--split")
    e.add_argument("--obs", type=int, default=8)
    e.add_argument("--pred", type=int, default=12)
    e.add_argument("--stride", type=int, default=1, help="frames between window starts")
    e.add_argument("--max-agents", type=int, default=64)
    e.add_argument("--num-neighbors", type=int, default=8)
    e.add_argument("--augment-rotations", type=int, default=0, help="extra randomly rotated copies per window")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--out", type=Path, required=True)
    e.set_defaults(func=_cmd_eth_ucy)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[crossmodal-import] %(message)s")
    try:
        return args.func(args)
    except (FileNotFoundError, FileExistsError, ValueError) as err:
        LOG.error("%s", err)
        return 2


if __name__ == "__main__":
    sys.exit(main())
