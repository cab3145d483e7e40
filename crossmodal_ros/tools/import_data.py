"""``crossmodal-import``: real data into the project's formats (see docs/real-data.md).

    crossmodal-import av2 LOG_DIR --out DIR            AV2 sensor log -> DIR/bag + ground_truth.npz + sidecars
    crossmodal-import av2-score DIR --checkpoint C --json J
                                                       predict-bag engine over DIR/bag (model and constant
                                                       velocity), minADE/minFDE 1-4 s + SR per class, moving only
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
SCORED_CLASSES = {"vehicle": ("car", "truck", "bus"), "pedestrian": ("pedestrian",), "cyclist": ("cyclist",)}


def _cmd_av2(args) -> int:
    from crossmodal_ros.data.av2 import import_log

    summary = import_log(args.log_dir, args.out, max_points=args.max_points, with_lidar=not args.no_lidar,
                         with_map=not args.no_map, map_resolution_m=args.map_resolution_m)
    summary.pop("track_uuid_of_id", None)
    print(json.dumps(summary, indent=1))
    return 0


def score_cycles(cycles, gt_path: Path, dt_s: float = 0.4, steps: int = 10,
                 moving_min_m: float = MOVING_MIN_DISPLACEMENT_M) -> dict:
    """Per scored class group ('vehicle', 'pedestrian', 'cyclist'; moving and all) one
    ``tables.summarize`` cell (minADE/minFDE 1-4 s, SR 1/1.5/2 m, count) of best-of-N (by ADE@4s)."""
    from crossmodal_ros.core.types import AGENT_CLASSES
    from crossmodal_ros.data.truth_lookup import TruthLookup
    from crossmodal_ros.metrics.displacement import best_of_n, displacement_errors
    from crossmodal_ros.metrics.tables import summarize

    truth = TruthLookup(gt_path, steps, dt_s)
    gt = np.load(gt_path)
    now = {(int(s), int(a)): (float(x), float(y), int(c)) for s, a, x, y, c in
           zip(gt["stamp_ns"], gt["agent_id"], gt["x_m"], gt["y_m"], gt["class_id"])}
    acc: dict[str, list] = {}
    for c in cycles:
        if c.trajectories is None or c.track_ids is None:
            continue
        for k, tid in enumerate(c.track_ids):
            fut = truth(int(tid), c.stamp_ns)
            cur = now.get((int(c.stamp_ns), int(tid)))
            if fut is None or cur is None:
                continue
            modes = np.asarray(c.trajectories[k])[:, :steps]
            if modes.shape[1] < steps:
                continue
            ade, fde = displacement_errors(modes[None], fut[None], dt_s)
            a, f, _ = best_of_n(ade, fde)
            cls = AGENT_CLASSES[cur[2]]
            moving = float(np.hypot(fut[-1, 0] - cur[0], fut[-1, 1] - cur[1])) >= moving_min_m
            for group, members in SCORED_CLASSES.items():
                if cls in members:
                    acc.setdefault(f"{group}/all", []).append((a[0], f[0]))
                    if moving:
                        acc.setdefault(f"{group}/moving", []).append((a[0], f[0]))
    out = {}
    for key, rows in sorted(acc.items()):
        a = np.array([r[0] for r in rows])
        f = np.array([r[1] for r in rows])
        out[key] = summarize(a, f, "bev")
    return out


def av2_markdown(results: dict) -> str:
    """Rows method x class group: minADE / minFDE at 1-4 s and SR at 1 / 2 m (FDE@4s)."""
    head = ("| method | agents | count | minADE 1/2/3/4 s | minFDE 1/2/3/4 s | SR 1 m | SR 2 m |\n"
            "|---|---|---|---|---|---|---|")
    rows = [head]
    for method, by_n in results.items():
        if method.startswith("_"):
            continue
        for n_key, by_view in by_n.items():
            if not n_key.startswith("N="):
                continue
            for group, c in by_view["bev"].items():
                ade = " / ".join(f"{c['minADE'][h]:.2f}" for h in ("1s", "2s", "3s", "4s"))
                fde = " / ".join(f"{c['minFDE'][h]:.2f}" for h in ("1s", "2s", "3s", "4s"))
                rows.append(f"| {method} {n_key} | {group} | {c['count']} | {ade} | {fde} | "
                            f"{c['SR']['1.0m']:.2f} | {c['SR']['2.0m']:.2f} |")
    return "\n".join(rows)


def _cmd_av2_score(args) -> int:
    from crossmodal_ros.core.node_config import node_config_from_params_file
    from crossmodal_ros.offline.bag_run import run_bag

    rec = Path(args.recording)
    bag = rec / "bag" if (rec / "bag").is_dir() else rec
    gt_path = bag.parent / "ground_truth.npz"
    results: dict = {"_meta": {"recording": str(rec), "moving_min_displacement_m": args.moving_min_m,
                               "note": "best of N by ADE@4s; a (track, stamp) is scored when its true 4 s future "
                                       "is inside the log"}}
    methods = [("constant_velocity", "constant_velocity")]
    if args.checkpoint:
        methods.insert(0, (args.name, args.checkpoint))
    for name, ckpt in methods:
        config = node_config_from_params_file(args.params_file, {"model.checkpoint": ckpt,
                                                                 "model.num_samples": args.samples})
        run = run_bag(bag, config, [], None, None, progress=False)
        n = 1 if name == "constant_velocity" else args.samples
        cells = score_cycles(run.cycles, gt_path)
        results.setdefault(name, {})[f"N={n}"] = {"bev": cells}
        results[name]["branches"] = dict(run.summary.get("backends", {}))
        results[name]["branch_timeline"] = run.summary.get("branch_timeline")
        for key, cell in cells.items():
            LOG.info("%s N=%d %s: minADE@4s %.2f minFDE@4s %.2f SR2m %.2f (%d)", name, n, key,
                     cell["minADE"]["4s"], cell["minFDE"]["4s"], cell["SR"]["2.0m"], cell["count"])
        if args.plot and (name != "constant_velocity" or not args.checkpoint):
            plot_cycle(run.cycles, gt_path, args.plot, f"{rec.name[:8]}: {name} N={n}", args.plot_time_s)
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(results, indent=2, default=str))
    print(av2_markdown(results))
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
