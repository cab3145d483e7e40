"""Fit the kinematic handoff's per-class settings (``core.handoff``) on validation splits.

    python -m crossmodal_ros.tools.fit_handoff --checkpoint models/M.pt \\
        --data datasets/corpus_v2/val datasets/corpus_v3/val --out runs/handoff_M [--write models/M_h.pt]

The model runs once per split without a handoff (``predict_modes``: its top mode);
``kalman_cv_adaptive`` runs with the checkpoint's prior noise. A handed-off agent's top mode is the
``kalman_cv_adaptive`` path (what the model then publishes, ``SharedCrossModalModel.apply_handoff``).
Per class every pair (short tracks handed off or not) x (noise threshold in :data:`GRID_M`) is
scored by the class's mean top-mode FDE over 1, 2, 3 and 4 s; the fit takes the pair with the
lowest mean of the splits' scores (ties: no short-track handoff, then the smaller threshold), and
keeps it only if its gain is outside the noise: the 95 % bootstrap interval of the paired
difference (all splits' agents of the class, resampling recordings by name, so one scene at two
noise levels is one unit) must lie below zero. Otherwise the class gets no handoff.
Then, on top of that, per class the ``toward_filter`` fraction in :data:`TOWARD_GRID` (how far the
top mode of the agents not handed off moves to the filter's path), by the same objective and the
same interval rule (``docs/results/session21/toward_filter_rule.md``).
With two splits it also cross-fits (fit on one, score on the other), so that a reader sees whether
the settings carry over. Writes ``OUT.json`` / ``OUT.md`` (tables) and ``OUT.png`` (score against
threshold per class and split); ``--write`` saves the checkpoint with the fitted entry.
Never give it a test split.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
from pathlib import Path

import numpy as np

from crossmodal_ros.core.handoff import (
    CHECKPOINT_KEY,
    Handoff,
    adaptive_paths,
    handed_off,
    handoff_entry,
    moved_top_modes,
    track_noise,
)
from crossmodal_ros.core.kalman_noise import class_rows
from crossmodal_ros.core.types import AGENT_CLASSES

LOG = logging.getLogger("crossmodal_ros.tools.fit_handoff")

#: Candidate thresholds (m), the grid of ``docs/results/session14/selection_rule.md``.
GRID_M: tuple[float, ...] = (0.0, 0.02, 0.03, 0.04, 0.05, 0.075, 0.1, 0.125, 0.15, math.inf)
FITTED_CLASSES: tuple[str, ...] = ("car", "truck", "bus", "pedestrian", "cyclist")
#: Candidate ``toward_filter`` fractions.
TOWARD_GRID: tuple[float, ...] = tuple(round(0.05 * i, 2) for i in range(21))


def collect(model, data_dir: str, batch_size: int = 8, max_batches: int = 0, seed: int = 0,
            num_samples: int = 20, num_modes: int = 6, latent_scale: float = 1.0, mode_samples: int = 0) -> dict:
    """Run ``model`` (handoff off) over ``data_dir``: per evaluated agent ``class_id``,
    ``meas_std_m`` (the adaptive filter's estimate), ``short`` (too few triples for one), FDE (A, 4) at
    1-4 s of the top mode (``top``) and of ``kalman_cv_adaptive`` (``handed``), and the paths (A, T, 2)
    metres: ``top_path``, ``filter_path``, ``truth``; ``dt_s`` (a float)."""
    import torch
    from torch.utils.data import DataLoader
    from tqdm import tqdm

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.inference.checkpoint import check_preprocessing
    from crossmodal_ros.metrics.displacement import displacement_errors
    from crossmodal_ros.metrics.evaluation import eval_mask
    from crossmodal_ros.tools.evaluate import IndexedDataset

    data = TrajectoryDataset(data_dir)
    check_preprocessing(model.inputs_cfg, data.inputs_config)
    dt_s, steps = data.inputs_config.dt_s, data.inputs_config.predicted_steps
    meas_std, accel_psd = model.branches["bev"].kalman_noise
    saved, model.handoff = model.handoff, None
    generator = torch.Generator().manual_seed(seed)
    out: dict[str, list] = {"class_id": [], "recording": [], "meas_std_m": [], "short": [], "top": [], "handed": [],
                            "top_path": [], "filter_path": [], "truth": []}
    loader = DataLoader(IndexedDataset(data), batch_size=batch_size, shuffle=False, collate_fn=collate_samples)
    total = min(len(loader), max_batches) if max_batches else len(loader)
    try:
        for j, batch in enumerate(tqdm(loader, total=total, desc=Path(data_dir).name, unit="batch")):
            if max_batches and j >= max_batches:
                break
            batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
            mask = eval_mask(batch, "bev", data.inputs_config).numpy()
            if not mask.any():
                continue
            _, modes, _ = model.predict_modes(batch, "bev", num_samples, num_modes, generator, latent_scale,
                                              mode_samples)
            past = batch["bev_past_m"][mask].double().numpy()
            valid = batch["past_valid"][mask].numpy()
            cls = batch["class_ids"][mask].numpy()
            gt = batch["bev_future_m"][mask].double().numpy()
            top = modes[mask][:, 0].astype(np.float64)
            estimate, short = track_noise(past, valid, cls, dt_s, meas_std, accel_psd)
            kcv = adaptive_paths(past, valid, cls, dt_s, steps, estimate, accel_psd)
            index = batch["sample_index"].numpy()[np.nonzero(mask)[0]]
            out["recording"].append(np.array([str(data.samples[int(i)]["bag"]) for i in index]))
            out["class_id"].append(cls)
            out["meas_std_m"].append(estimate)
            out["short"].append(short)
            out["top"].append(displacement_errors(top[:, None], gt, dt_s)[1][:, 0])
            out["handed"].append(displacement_errors(kcv[:, None], gt, dt_s)[1][:, 0])
            out["top_path"].append(top.astype(np.float32))
            out["filter_path"].append(kcv.astype(np.float32))
            out["truth"].append(gt.astype(np.float32))
    finally:
        model.handoff = saved
    return {**{k: np.concatenate(v) for k, v in out.items()}, "dt_s": float(dt_s)}


def taken(rows: dict, class_id: int, short_tracks: bool, threshold_m: float) -> np.ndarray:
    """(A,) bool: the agents of ``class_id`` that ``(short_tracks, threshold_m)`` hands off (the
    node's rule, ``core.handoff.handed_off``; every collected row has a valid step)."""
    name = AGENT_CLASSES[class_id]
    one = Handoff.from_classes({name: threshold_m}, {name: short_tracks})
    return handed_off(rows["meas_std_m"], rows["short"], rows["class_id"], np.ones(len(rows["class_id"]), bool), one)


def objective(rows: dict, class_id: int, short_tracks: bool, threshold_m: float) -> float:
    """Mean over the class's agents of the top-mode FDE averaged over the horizons, with that
    handoff (nan without agents of the class)."""
    sel = rows["class_id"] == class_id
    if not sel.any():
        return math.nan
    take = taken(rows, class_id, short_tracks, threshold_m)
    return float(np.where(take[:, None], rows["handed"], rows["top"])[sel].mean())


def gain_interval(splits: dict[str, dict], class_id: int, short_tracks: bool, threshold_m: float,
                  resamples: int = 9999) -> dict:
    """The paired difference (handed off minus the model, FDE averaged over the horizons) over the
    class's agents of every split, with its bootstrap interval over recordings (by name)."""
    from crossmodal_ros.tools.compare import paired_difference

    diffs, recs = [], []
    for rows in splits.values():
        sel = rows["class_id"] == class_id
        take = taken(rows, class_id, short_tracks, threshold_m)
        diffs.append(np.where(take, rows["handed"].mean(1) - rows["top"].mean(1), 0.0)[sel])
        recs.append(rows["recording"][sel])
    d, r = np.concatenate(diffs), np.concatenate(recs)
    return paired_difference(d, np.zeros_like(d), r, resamples)


def fit(splits: dict[str, dict], grid: tuple[float, ...] = GRID_M, require_interval: bool = True
        ) -> tuple[Handoff, dict]:
    """Per class the (short tracks, threshold) pair minimising the mean over ``splits`` of
    :func:`objective`, kept when :func:`gain_interval` lies below zero (``require_interval``).
    Returns ``(handoff, table {class: {"short": bool, "gain": interval dict, "kept": bool,
    split: [score per grid], ...}})``; the table holds the row of the chosen ``short`` setting."""
    below, short, table = {}, {}, {}
    for name in FITTED_CLASSES:
        c = AGENT_CLASSES.index(name)
        best = (math.inf, False, 0.0, {})
        for with_short in (False, True):
            per_split = {s: [objective(rows, c, with_short, t) for t in grid] for s, rows in splits.items()}
            scores = np.array(list(per_split.values()))
            if np.isnan(scores).all():
                continue
            mean = np.nanmean(scores, axis=0)
            i = int(np.argmin(mean))
            if mean[i] < best[0] - 1e-12:
                best = (float(mean[i]), with_short, float(grid[i]), per_split)
        _, short[name], below[name], per_split = best
        gain = None
        if below[name] > 0 or short[name]:
            gain = gain_interval(splits, c, short[name], below[name])
            if require_interval and not (gain["ci_high"] is not None and gain["ci_high"] < 0):
                below[name], short[name] = 0.0, False
        table[name] = {"short": bool(best[1]), "best_m": float(best[2]), "gain": gain,
                       "kept": bool(below[name] > 0 or short[name]), **per_split}
    return Handoff.from_classes(below, short), table


def moved_fde(rows: dict, handoff: Handoff, class_id: int, toward: float) -> np.ndarray:
    """(n, 4) FDE at 1-4 s of the class's agents with ``handoff``'s thresholds and their top mode
    moved ``toward`` of the way to the filter's path (a handed-off agent's is that path already)."""
    from crossmodal_ros.metrics.displacement import displacement_errors

    sel = rows["class_id"] == class_id
    take = handed_off(rows["meas_std_m"][sel], rows["short"][sel], rows["class_id"][sel], np.ones(int(sel.sum()), bool),
                      handoff)
    top = rows["top_path"][sel].astype(np.float64)
    filt = rows["filter_path"][sel].astype(np.float64)
    served = np.where(take[:, None, None], filt, moved_top_modes(top, filt, np.full(len(top), toward)))
    return displacement_errors(served[:, None], rows["truth"][sel].astype(np.float64), rows["dt_s"])[1][:, 0]


def fit_toward_filter(splits: dict[str, dict], handoff: Handoff, grid: tuple[float, ...] = TOWARD_GRID,
                      require_interval: bool = True) -> tuple[Handoff, dict]:
    """On top of ``handoff``'s thresholds, per class the fraction in ``grid`` minimising the mean over
    ``splits`` of the class's mean top-mode FDE over 1-4 s (ties: the smaller), kept when the paired
    difference against fraction 0 has its bootstrap interval over recordings below zero
    (``require_interval``). Returns the handoff with those fractions and ``{class: {"best": w,
    "gain": interval dict or None, "kept": bool, split: [score per grid]}}``."""
    from crossmodal_ros.tools.compare import paired_difference

    below, short, toward = handoff.as_classes()
    table = {}
    for name in FITTED_CLASSES:
        c = AGENT_CLASSES.index(name)
        present = {s: rows for s, rows in splits.items() if (rows["class_id"] == c).any()}
        if not present:
            continue
        per_split = {s: [float(moved_fde(rows, handoff, c, w).mean()) for w in grid] for s, rows in present.items()}
        mean = np.mean(np.array(list(per_split.values())), axis=0)
        best = float(grid[int(np.argmin(mean))])
        gain = None
        if best > 0:
            d = np.concatenate([moved_fde(r, handoff, c, best).mean(1) - moved_fde(r, handoff, c, 0.0).mean(1)
                                for r in present.values()])
            recs = np.concatenate([r["recording"][r["class_id"] == c] for r in present.values()])
            gain = paired_difference(d, np.zeros_like(d), recs)
        kept = best > 0 and (not require_interval or (gain["ci_high"] is not None and gain["ci_high"] < 0))
        toward[name] = best if kept else 0.0
        table[name] = {"best": best, "gain": gain, "kept": bool(kept), **per_split}
    return Handoff.from_classes(below, short, toward), table


def score(rows: dict, handoff: Handoff) -> dict[str, dict]:
    """Per class (and "all") the mean top-mode FDE (4 horizons) without and with ``handoff``."""
    take = handed_off(rows["meas_std_m"], rows["short"], rows["class_id"], np.ones(len(rows["class_id"]), bool),
                      handoff)
    served = np.where(take[:, None], rows["handed"], rows["top"])
    if "top_path" in rows:
        for c in np.unique(rows["class_id"]):
            toward = float(handoff.toward_filter[class_rows(c)])
            if toward > 0:
                served[rows["class_id"] == c] = moved_fde(rows, handoff, int(c), toward)
    out = {}
    for name in ("all",) + FITTED_CLASSES:
        sel = np.ones_like(take) if name == "all" else rows["class_id"] == AGENT_CLASSES.index(name)
        if sel.any():
            out[name] = {"agents": int(sel.sum()), "handed_off": int((take & sel).sum()),
                         "without": [round(float(v), 4) for v in rows["top"][sel].mean(0)],
                         "with": [round(float(v), 4) for v in served[sel].mean(0)]}
    return out


def _gain_text(g: dict | None) -> str:
    """A gain interval dict as ``-0.006 [-0.010, -0.002]`` ("-" without one)."""
    if g is None:
        return "-"
    if g["ci_low"] is None:
        return f"{g['difference']:+.3f}"
    return f"{g['difference']:+.3f} [{g['ci_low']:+.3f}, {g['ci_high']:+.3f}]"


def markdown(report: dict) -> str:
    lines = [f"# Kinematic handoff fit for `{report['checkpoint']}`", "",
             "Objective: a class's mean top-mode FDE averaged over 1-4 s (m); fit = the setting with the lowest "
             "mean over the splits, kept only if its gain's interval lies below zero. "
             "`python -m crossmodal_ros.tools.fit_handoff`.", "",
             "| class | " + " | ".join(f"{t:g}" for t in report["grid_m"]) + " | fitted |",
             "|---|" + "---|" * (len(report["grid_m"]) + 1)]
    skip = {"short", "best_m", "gain", "kept"}
    for name, per_split in report["objective"].items():
        for split, values in per_split.items():
            if split in skip:
                continue
            label = f"{name}{' + short tracks' if per_split['short'] else ''} ({split})"
            lines.append(f"| {label} | " + " | ".join(f"{v:.3f}" for v in values)
                         + f" | {report['thresholds_m'][name]:g} |")
    for title, key in (("Fitted on all splits", "score"), ("Cross-fit (thresholds from the other split)", "cross")):
        if key not in report:
            continue
        lines += ["", f"## {title}", "", "| split | class | agents | handed off | FDE 1/2/3/4 s without | with |",
                  "|---|---|---|---|---|---|"]
        for split, per_class in report[key].items():
            for name, r in per_class.items():
                lines.append(f"| {split} | {name} | {r['agents']} | {r['handed_off']} | "
                             + " / ".join(f"{v:.3f}" for v in r["without"]) + " | "
                             + " / ".join(f"{v:.3f}" for v in r["with"]) + " |")
    lines += ["", "Best setting per class and its gain over the model on all splits (mean FDE over 1-4 s, m; 95 % "
              "bootstrap over recordings); kept only when the interval lies below zero:", "",
              "| class | best setting | gain [95 %] | kept |", "|---|---|---|---|"]
    for name, e in report["objective"].items():
        what = f"below {e['best_m']:g} m{', short tracks' if e['short'] else ''}"
        lines.append(f"| {name} | {what if e['gain'] is not None else 'none'} | {_gain_text(e['gain'])} | "
                     f"{'yes' if e['kept'] else 'no'} |")
    if "toward_objective" in report:
        lines += ["", "Top mode moved toward the filter's path (agents not handed off), the same objective per "
                  "fraction; kept only when the gain over fraction 0 has its interval below zero:", "",
                  "| class (split) | " + " | ".join(f"{w:g}" for w in report["toward_grid"]) + " |",
                  "|---|" + "---|" * len(report["toward_grid"])]
        for name, e in report["toward_objective"].items():
            for split, values in e.items():
                if split not in ("best", "gain", "kept"):
                    lines.append(f"| {name} ({split}) | " + " | ".join(f"{v:.3f}" for v in values) + " |")
        lines += ["", "| class | best fraction | gain [95 %] | kept |", "|---|---|---|---|"]
        for name, e in report["toward_objective"].items():
            lines.append(f"| {name} | {e['best']:g} | {_gain_text(e['gain'])} | {'yes' if e['kept'] else 'no'} |")
    lines += ["", f"Fitted: {report['settings']}."]
    if "cross_settings" in report:
        lines += ["", "Cross-fit settings: " + " | ".join(f"from {s}: {t}" for s, t in report["cross_settings"].items())]
    return "\n".join(lines) + "\n"


def plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(report["objective"])
    toward = report.get("toward_objective", {})
    fig, grid = plt.subplots(2 if toward else 1, len(names), figsize=(3.2 * len(names), 6.0 if toward else 3.0),
                             squeeze=False)
    axes = grid[0]
    for ax, name in zip(grid[1] if toward else (), names):
        e = toward.get(name, {})
        for split, values in e.items():
            if split not in ("best", "gain", "kept"):
                ax.plot(report["toward_grid"], values, marker=".", label=split)
        if e:
            ax.axvline(e["best"], color="k", ls=":", lw=1)
        ax.set_title(f"{name}: toward the filter" + ("" if e.get("kept") else " (not kept)"), fontsize=9)
        ax.set_xlabel("fraction of the way to the filter's path")
    if toward:
        grid[1][0].set_ylabel("top-mode FDE, mean of 1-4 s (m)")
    x = np.arange(len(report["grid_m"]))
    for ax, name in zip(axes, names):
        for split, values in report["objective"][name].items():
            if split not in ("short", "best_m", "gain", "kept"):
                ax.plot(x, values, marker="o", label=split)
        ax.axvline(report["grid_m"].index(report["objective"][name]["best_m"]), color="k", ls=":", lw=1)
        ax.set_xticks(x, [f"{t:g}" for t in report["grid_m"]], rotation=90, fontsize=7)
        e = report["objective"][name]
        ax.set_title(name + (" + short tracks" if e["short"] else "") + ("" if e["kept"] else " (not kept)"), fontsize=9)
        ax.set_xlabel("threshold (m)")
    axes[0].set_ylabel("top-mode FDE, mean of 1-4 s (m)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="fit_handoff", description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--data", nargs="+", required=True, help="validation dataset directories (never a test split)")
    p.add_argument("--out", required=True, help="output prefix (.json, .md, .png)")
    p.add_argument("--write", default=None, help="save the checkpoint with the fitted handoff here")
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--max-batches", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--log-level", default="INFO")
    args = p.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    import torch

    from crossmodal_ros.inference.checkpoint import (
        inference_settings_of,
        load_checkpoint,
        model_from_checkpoint,
        save_checkpoint,
    )

    torch.set_num_threads(args.threads)
    ckpt = load_checkpoint(args.checkpoint)
    model = model_from_checkpoint(ckpt)
    if not model.supports_handoff():
        raise SystemExit(f"{args.checkpoint}: the handoff needs a mode scorer and a Kalman prior; this model lacks one")
    settings = inference_settings_of(ckpt)
    splits = {}
    for d in args.data:
        label = "/".join(Path(d).parts[-2:])
        splits[label] = collect(model, d, args.batch_size, args.max_batches, latent_scale=settings["latent_scale"],
                                mode_samples=int(settings["mode_samples"]))
    handoff, table = fit(splits)
    handoff, toward_table = fit_toward_filter(splits, handoff)
    below, short, toward = handoff.as_classes()
    report = {"checkpoint": str(args.checkpoint), "data": list(splits), "grid_m": list(GRID_M),
              "thresholds_m": below, "short_tracks": short, "settings": handoff.describe(), "objective": table,
              "toward_grid": list(TOWARD_GRID), "toward_filter": toward, "toward_objective": toward_table,
              "score": {s: score(rows, handoff) for s, rows in splits.items()}}
    if len(splits) == 2:
        (a, ra), (b, rb) = splits.items()
        h_a = fit_toward_filter({a: ra}, fit({a: ra})[0])[0]
        h_b = fit_toward_filter({b: rb}, fit({b: rb})[0])[0]
        report["cross_settings"] = {a: h_a.describe(), b: h_b.describe()}
        report["cross"] = {b: score(rb, h_a), a: score(ra, h_b)}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(report, indent=1))
    out.with_suffix(".md").write_text(markdown(report))
    plot(report, out.with_suffix(".png"))
    LOG.info("handoff %s; wrote %s(.json, .md, .png)", report["settings"], out)
    if args.write:
        ckpt[CHECKPOINT_KEY] = handoff_entry(handoff, f"{', '.join(args.data)}: mean top-mode FDE over 1-4 s, a class's "
                                                        "threshold and fraction toward the filter kept when "
                                                        "its gain's 95 % interval over recordings is below zero")
        save_checkpoint(args.write, ckpt)
        LOG.info("wrote %s", args.write)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
