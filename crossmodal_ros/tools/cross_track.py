"""Sideways error of the predicted paths of agents that go straight (from ``av2-score --paths``).

    python -m crossmodal_ros.tools.cross_track runs/av2_A_paths.npz [runs/av2_B_paths.npz ...] \\
        --out runs/cross_track [--class car] [--min-speed-mps 3] [--max-turn-deg 10]

Each file holds every scored row's true future and each method's most probable mode
(``crossmodal-import av2-score --paths``). Rows kept: the class, moving (the true position at the
horizon >= 1 m away), at least ``--min-speed-mps`` by constant velocity, and **going straight**
(the true heading at the horizon within ``--max-turn-deg`` of constant velocity's). For each
method: the mean |cross-track error| at the horizon (``metrics.cross_track``, axes of the
constant-velocity path), the share of paths that end more than ``--far-m`` sideways, and the mean
along-track error. Writes ``OUT.md``, ``OUT.json`` and ``OUT.png`` (histograms of the sideways
offset of the learned top modes and of the truth, per file).
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.metrics.cross_track import along_cross_m, heading_change_deg, track_axes

LOG = logging.getLogger("crossmodal_ros.tools.cross_track")

#: Keys of a paths file that are not a method's paths.
NOT_METHODS = ("stamp_ns", "track_id", "class_id", "truth")
#: The reference whose heading defines the axes.
REFERENCE = "constant_velocity"
KINEMATIC = (REFERENCE, "lane_following")


def straight_rows(paths: dict, class_name: str, dt_s: float, min_speed_mps: float, max_turn_deg: float) -> np.ndarray:
    """(A,) bool: rows of ``class_name`` that move >= 1 m, at >= ``min_speed_mps`` by constant
    velocity (``dt_s`` per step), whose true path ends within ``max_turn_deg`` of its heading."""
    cv, truth = paths[REFERENCE], paths["truth"]
    speed = np.linalg.norm(cv[:, 1] - cv[:, 0], axis=1) / dt_s
    origin, _, _ = track_axes(cv)
    moving = np.linalg.norm(truth[:, -1] - origin, axis=1) >= 1.0
    keep = (paths["class_id"] == AGENT_CLASSES.index(class_name)) & moving & (speed >= min_speed_mps)
    return keep & (heading_change_deg(truth, cv) < max_turn_deg)


def summarise(paths: dict, keep: np.ndarray, far_m: float) -> dict[str, dict]:
    """Per method (and ``truth``): rows, mean |cross-track error| and |along-track error| at the
    last step (m), the share of paths ending more than ``far_m`` sideways, and the offsets."""
    cv = paths[REFERENCE][keep]
    t_along, t_cross = along_cross_m(paths["truth"][keep], cv)
    out = {}
    for name in [k for k in paths if k not in NOT_METHODS] + ["truth"]:
        along, cross = along_cross_m(paths[name][keep], cv)
        out[name] = {"rows": int(keep.sum()),
                     "cross_err_m": float(np.mean(np.abs(cross[:, -1] - t_cross[:, -1]))),
                     "along_err_m": float(np.mean(np.abs(along[:, -1] - t_along[:, -1]))),
                     "far_share": float(np.mean(np.abs(cross[:, -1]) > far_m)),
                     "offsets_m": cross[:, -1]}
    return out


def markdown(report: dict) -> str:
    a = report["args"]
    lines = [f"# Sideways error of {a['class']}s going straight (`python -m crossmodal_ros.tools.cross_track`)", "",
             f"Rows: {a['class']}s moving >= 1 m, >= {a['min_speed_mps']:g} m/s by constant velocity, true heading "
             f"change < {a['max_turn_deg']:g}° at the horizon. Axes: the constant-velocity path's.", "",
             f"| file | method | rows | mean cross-track error (m) | mean along-track error (m) | ends > {a['far_m']:g} m sideways |",
             "|---|---|---|---|---|---|"]
    for f, per in report["files"].items():
        for name, r in per.items():
            lines.append(f"| {f} | {name} | {r['rows']} | {r['cross_err_m']:.2f} | {r['along_err_m']:.2f} | "
                         f"{100 * r['far_share']:.1f} % |")
    return "\n".join(lines) + "\n"


def plot(files: dict, path: Path, far_m: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(2, len(files))
    rows = -(-len(files) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 3.4 * rows), squeeze=False)
    bins = np.linspace(-8, 8, 65)
    for ax in axes.flat[len(files):]:
        ax.set_visible(False)
    for ax, (f, per) in zip(axes.flat, files.items()):
        for name, r in per.items():
            if name in KINEMATIC or name.startswith("kalman") or "/" in name:
                continue  # the learned top modes against the truth; the kinematic paths stay in the table
            ax.hist(np.clip(r["offsets_m"], bins[0], bins[-1]), bins=bins, histtype="step", lw=1.4,
                    label=f"{name} ({100 * r['far_share']:.0f} % > {far_m:g} m)")
        ax.set_yscale("log")
        ax.set_xlabel("sideways offset at the horizon (m, + left)")
        ax.set_title(f, fontsize=9)
        ax.legend(fontsize=7)
    for row in axes:
        row[0].set_ylabel("rows")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="cross_track", description=__doc__.splitlines()[0])
    p.add_argument("paths", nargs="+", help="av2-score --paths files (.npz)")
    p.add_argument("--out", required=True, help="output prefix (.md, .json, .png)")
    p.add_argument("--class", dest="cls", default="car", choices=AGENT_CLASSES)
    p.add_argument("--min-speed-mps", type=float, default=3.0)
    p.add_argument("--max-turn-deg", type=float, default=10.0)
    p.add_argument("--far-m", type=float, default=3.0)
    p.add_argument("--dt-s", type=float, default=0.4, help="time between path steps")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    files = {}
    for f in args.paths:
        with np.load(f) as z:
            paths = {k: z[k] for k in z.files}
        if REFERENCE not in paths or "truth" not in paths:
            raise SystemExit(f"{f}: not an av2-score --paths file (needs 'truth' and '{REFERENCE}')")
        keep = straight_rows(paths, args.cls, args.dt_s, args.min_speed_mps, args.max_turn_deg)
        files[Path(f).stem] = summarise(paths, keep, args.far_m)
    report = {"args": {"class": args.cls, "min_speed_mps": args.min_speed_mps, "max_turn_deg": args.max_turn_deg,
                       "far_m": args.far_m}, "files": files}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".md").write_text(markdown(report))
    plain = {"args": report["args"], "files": {f: {m: {k: v for k, v in r.items() if k != "offsets_m"} for m, r in per.items()}
                                                for f, per in files.items()}}
    out.with_suffix(".json").write_text(json.dumps(plain, indent=1))
    plot(files, out.with_suffix(".png"), args.far_m)
    LOG.info("wrote %s(.md, .json, .png)", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
