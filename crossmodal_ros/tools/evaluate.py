"""Evaluate checkpoints and the baselines on a dataset: ``crossmodal-eval [--checkpoint C ...] --data D --json OUT``.

Every method is scored on exactly the same agents (docs/evaluation.md):
the model(s) (paper metrics for N = 1/10/20: ADE/FDE at 1-4 s, best of N by ADE at 4 s, N = 1
uses z = 0; success rate at 1.0/1.5/2.0 m, frontal 10/15/20 px; AV2 metrics on the K = 6 modes
``core.modes.select_modes`` makes of the largest N's samples) and the baselines
``constant_velocity``, ``kalman_cv``, ``kalman_ctrv`` (noise: ``config/kalman_noise.yaml``,
top-down view only) and ``lane_following`` (synthetic recordings with a ``lane_graph.json``;
top-down only), per class and "all", with smoothness beside the true futures'.

Writes ``OUT`` (JSON, ``results[method][N=<n> | K=6][view]``, metrics/tables.py), the Markdown
beside it, the per-agent errors ``OUT`` with ``.npz`` (recording, stamp, track id, class, errors
per horizon per method, for ``crossmodal-compare``) and PNGs: success-rate curves per view and
class, FDE per horizon per class.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from crossmodal_ros.core.geometry import invert_se2, se2_matrix
from crossmodal_ros.core.kalman_cv import kalman_cv_state
from crossmodal_ros.core.kalman_noise import load_kalman_noise
from crossmodal_ros.core.lane_following import LANE_FOLLOWING, lane_following_paths
from crossmodal_ros.core.lane_graph import LaneGraph
from crossmodal_ros.core.node_config import ModelSelectionConfig
from crossmodal_ros.core.predictor import BASELINE_PREDICTORS, baseline_forecasts
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.metrics.evaluation import (
    REPORTED_CLASSES,
    EvaluationRecords,
    evaluate,
    kinematic_method,
    results_from_errors,
    success_curves,
)
from crossmodal_ros.metrics.plots import plot_fde_per_horizon, plot_success_rate_curves
from crossmodal_ros.metrics.tables import (
    results_to_markdown,
    write_evaluation,
    write_markdown,
)
from crossmodal_ros.training.augment import drop_semantic_channels

LOG = logging.getLogger("crossmodal_ros.tools.evaluate")
SR_CURVE_MAX = {"bev": 5.0, "frontal": 50.0}
ALL_BASELINES = (*BASELINE_PREDICTORS, LANE_FOLLOWING)


class IndexedDataset:
    """A dataset whose samples carry their index (``sample_index``), so rows know their recording."""

    def __init__(self, data):
        self.data = data

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, i: int) -> dict:
        return {**self.data[i], "sample_index": np.int64(i)}


def recording_dirs(data, extra: list[Path]) -> dict[str, Path]:
    """Recording name (the dataset index's ``bag``) -> folder holding its sidecars
    (``ground_truth.npz``, ``lane_graph.json``): ``<data>/recordings/<name>`` (generated corpora),
    the bag's folder or its parent (datasets built from bags), or ``<extra>/<name>``."""
    out: dict[str, Path] = {}
    bags = {}
    for entry in data.description.get("bags", []):
        path = Path(str(entry.get("bag", "")))
        name = path.name if path.name not in ("bag", "recording") else path.parent.name + "_" + path.name
        bags[name] = path
    for name in {s["bag"] for s in data.samples}:
        candidates = [data.root / "recordings" / name] + [e / name for e in extra]
        if name in bags:
            candidates += [bags[name], bags[name].parent]
        for c in candidates:
            if (c / "ground_truth.npz").is_file() or (c / "lane_graph.json").is_file():
                out[name] = c
                break
    return out


class LaneFollowingOnDataset:
    """``lane_following`` as an evaluation ``Method`` on dataset batches: each sample's lane graph
    moved into its window frame (the ego pose at the first observed step, from the recording's
    ground-truth ego path; the simulator's odometry is exact)."""

    def __init__(self, data, dirs: dict[str, Path], max_paths: int, noise):
        from crossmodal_ros.data.ground_truth import GroundTruth

        self.data, self.max_paths, self.noise = data, max_paths, noise
        cfg = data.inputs_config
        self.dt_s, self.span_ns = cfg.dt_s, round((cfg.observed_steps - 1) * cfg.dt_s * NS_PER_S)
        self.graphs = {n: LaneGraph.load(d / "lane_graph.json") for n, d in dirs.items()}
        self.truth = {n: GroundTruth.load(d / "ground_truth.npz") for n, d in dirs.items()}

    def window_graph(self, sample_index: int, stamp_ns: int) -> LaneGraph:
        name = self.data.samples[sample_index]["bag"]
        pose = self.truth[name].ego_pose_at(int(stamp_ns) - self.span_ns)
        if pose is None:
            raise ValueError(f"{name}: no ego pose at the first observed step of the window at {stamp_ns}")
        return self.graphs[name].transformed(invert_se2(se2_matrix(*pose)), "window")

    def __call__(self, batch: dict, mask, view: str) -> np.ndarray:
        out = []
        steps = batch["bev_future_m"].shape[-2]
        for b in range(mask.shape[0]):
            m = mask[b].numpy()
            if not m.any():
                continue
            graph = self.window_graph(int(batch["sample_index"][b]), int(batch["stamp_ns"][b]))
            past, valid, cls = (batch[k][b].numpy()[m] for k in ("bev_past_m", "past_valid", "class_ids"))
            kin = kalman_cv_state(past, valid, cls, self.dt_s, self.noise)
            paths, _ = lane_following_paths(past, valid, cls, self.dt_s, steps, graph, self.max_paths, kinematics=kin)
            out.append(paths)
        p = max(x.shape[1] for x in out)
        full = [np.concatenate([x, np.full((x.shape[0], p - x.shape[1]) + x.shape[2:], np.nan)], axis=1) for x in out]
        return np.concatenate(full)


def build_baselines(names: list[str], data, dt_s: float, noise_path: str | None, recordings: list[Path],
                    max_paths: int) -> dict:
    noise = load_kalman_noise(noise_path) if noise_path else load_kalman_noise()
    forecasts = baseline_forecasts(noise)
    out = {n: kinematic_method(forecasts[n], dt_s) for n in names if n in forecasts}
    if LANE_FOLLOWING in names:
        dirs = recording_dirs(data, recordings)
        names_needed = {s["bag"] for s in data.samples}
        with_graph = {n: d for n, d in dirs.items() if (d / "lane_graph.json").is_file() and (d / "ground_truth.npz").is_file()}
        if names_needed <= set(with_graph):
            out[LANE_FOLLOWING] = LaneFollowingOnDataset(data, with_graph, max_paths, noise.kalman_cv)
        else:
            missing = sorted(names_needed - set(with_graph))
            LOG.warning("no lane_following: %d recording(s) lack lane_graph.json + ground_truth.npz (e.g. %s); "
                        "pass --recordings DIR", len(missing), missing[:3])
    return out


def write_outputs(records: EvaluationRecords, results: dict, json_path: Path, md_path: Path | None,
                  png_dir: Path | None, meta: dict) -> None:
    out = {"_meta": meta, **results}
    json_path = write_evaluation(out, records.to_npz_arrays(), json_path)
    write_markdown(results, md_path or json_path.with_suffix(".md"))
    png_dir = png_dir or json_path.parent
    for view in sorted(records.tables):
        unit = "m" if view != "frontal" else "px"
        for cls in ("all",) + REPORTED_CLASSES:
            curves = success_curves(records, view, SR_CURVE_MAX.get(view, 5.0), cls)
            if any(np.isfinite(r).any() for _, r in curves.values()):
                plot_success_rate_curves(curves, png_dir / f"{json_path.stem}_sr_{view}_{cls}.png", unit=unit,
                                         title=f"{view} view, {cls}")
        plot_fde_per_horizon(results, view, png_dir / f"{json_path.stem}_fde_{view}.png", unit=unit)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="crossmodal-eval", description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", nargs="*", default=[], help="checkpoints (.pt); none = baselines only")
    parser.add_argument("--name", nargs="*", default=None, help="method names (default: each checkpoint's variant)")
    parser.add_argument("--data", required=True, help="dataset directory (crossmodal-dataset)")
    parser.add_argument("--json", required=True, help="output JSON (per-agent errors: same path, .npz)")
    parser.add_argument("--markdown", default=None, help="output Markdown (default: JSON path with .md)")
    parser.add_argument("--png-dir", default=None, help="PNGs (default: beside the JSON)")
    parser.add_argument("--samples", type=int, nargs="+", default=[1, 10, 20])
    parser.add_argument("--views", nargs="*", default=None, help="bev and/or frontal (default: the model's; bev without one)")
    parser.add_argument("--baselines", nargs="*", default=list(ALL_BASELINES), choices=list(ALL_BASELINES))
    parser.add_argument("--kalman-noise", default=None, help="Kalman noise YAML (default: config/kalman_noise.yaml)")
    parser.add_argument("--recordings", type=Path, nargs="*", default=[],
                        help="folders holding <recording>/lane_graph.json + ground_truth.npz (lane following)")
    parser.add_argument("--lane-paths", type=int, default=20, help="most lane-following paths per agent")
    parser.add_argument("--add-to", default=None,
                        help="an earlier evaluation JSON of the same --data: its methods (from its .npz) are kept "
                             "beside the new ones, so a checkpoint or a baseline can be added without rerunning the rest")
    parser.add_argument("--no-semantic", action="store_true",
                        help="zero the BEV semantic-label channels, as the node builds them without a semantic topic")
    parser.add_argument("--mode-temperature", type=float, default=ModelSelectionConfig.mode_temperature,
                        help="temperature on the mode probabilities (K block), as the node's model.mode_temperature "
                             "(default 0 = each checkpoint's fitted value, as the node publishes them)")
    parser.add_argument("--latent-scale", type=float, default=ModelSelectionConfig.latent_scale,
                        help="scale of the latent draws (N > 1 samples and the modes), as the node's "
                             "model.latent_scale (default 0 = each checkpoint's fitted value)")
    parser.add_argument("--mode-samples", type=int, default=ModelSelectionConfig.mode_samples,
                        help="latent draws the K modes are clustered from, as the node's model.mode_samples (default "
                             "0 = each checkpoint's choice; the largest --samples for one without)")
    parser.add_argument("--no-handoff", action="store_true",
                        help="drop each checkpoint's kinematic handoff (as the node's model.kinematic_handoff:=false)")
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--max-batches", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads (1: on a shared machine OpenMP spin-waiting makes more far slower)")
    parser.add_argument("--log-level", default="INFO")
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    import torch
    from torch.utils.data import DataLoader

    torch.set_num_threads(args.threads)
    from tqdm import tqdm

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.inference.checkpoint import (
        check_preprocessing,
        inputs_config_of,
        load_checkpoint,
        model_from_checkpoint,
        resolve_inference,
    )

    data = TrajectoryDataset(args.data)
    dt_s = data.inputs_config.dt_s
    baselines = build_baselines(args.baselines, data, dt_s, args.kalman_noise, args.recordings, args.lane_paths)
    bev_only = tuple(n for n in baselines if n != "constant_velocity")
    names = args.name or []
    indexed = IndexedDataset(data)

    def batches(desc: str):
        loader = DataLoader(indexed, batch_size=args.batch_size, shuffle=False, collate_fn=collate_samples)
        total = min(len(loader), args.max_batches) if args.max_batches else len(loader)
        for j, b in enumerate(tqdm(loader, total=total, desc=desc, unit="batch")):
            if args.max_batches and j >= args.max_batches:
                return
            yield drop_semantic_channels(b, 1.0) if args.no_semantic else b

    def recording_of(i: int) -> str:
        return data.samples[i]["bag"]

    records = EvaluationRecords()
    methods_meta, settings_meta = {}, {}
    if not args.checkpoint:
        views = tuple(args.views or ("bev",))
        records = evaluate(None, batches("baselines"), views, tuple(args.samples), dt_s, "none", seed=args.seed,
                           baselines=baselines, recording_of=recording_of, bev_only_baselines=bev_only)
    for i, path in enumerate(args.checkpoint):
        ckpt = load_checkpoint(path)
        check_preprocessing(inputs_config_of(ckpt), data.inputs_config)
        model = model_from_checkpoint(ckpt)
        if args.no_handoff:
            model.handoff = None
        method = names[i] if i < len(names) else ckpt["variant"]
        views = tuple(v for v in (args.views or model.modalities) if v in model.modalities)
        settings, source = resolve_inference(ckpt, args.latent_scale, args.mode_temperature, args.mode_samples)
        LOG.info("evaluating %s (%s) on %s, views %s, N %s, baselines %s, latent_scale %g (%s), mode_temperature %g "
                 "(%s), mode_samples %d (%s)", method, path, args.data, views, args.samples,
                 list(baselines) if i == 0 else "(already scored)", settings["latent_scale"], source["latent_scale"],
                 settings["mode_temperature"], source["mode_temperature"], settings["mode_samples"],
                 source["mode_samples"])
        rec = evaluate(model, batches(method), views, tuple(args.samples), dt_s, method, seed=args.seed,
                       baselines=baselines if i == 0 else {}, recording_of=recording_of, bev_only_baselines=bev_only,
                       latent_scale=settings["latent_scale"], mode_temperature=settings["mode_temperature"],
                       mode_samples=int(settings["mode_samples"]))
        settings_meta[method] = {**settings, "kinematic_handoff": model.handoff.describe() if model.handoff else "none"}
        if i == 0:
            records = rec
        else:
            records.merge(rec)
        methods_meta[method] = str(path)
    if args.add_to:
        import json

        with np.load(Path(args.add_to).with_suffix(".npz"), allow_pickle=False) as stored:
            earlier = EvaluationRecords.from_npz_arrays({k: stored[k] for k in stored.files})
        prev_meta = json.loads(Path(args.add_to).read_text()).get("_meta", {})
        records = earlier.merge(records)  # the earlier methods are kept, the new ones added (same agents)
        methods_meta = {**prev_meta.get("checkpoints", {}), **methods_meta}
        settings_meta = {**prev_meta.get("inference_settings", {}), **settings_meta}
        baselines = {**{b: None for b in prev_meta.get("baselines", [])}, **baselines}
    results = results_from_errors(records)
    meta = {"data": str(args.data), "checkpoints": methods_meta, "baselines": list(baselines),
            "samples": args.samples, "seed": args.seed, "inference_settings": settings_meta,
            "note": "every method on the same agents; K=6: AV2 metrics on the published modes (kinematic baselines: "
                    "one mode, probability 1); docs/evaluation.md"}
    json_path = Path(args.json)
    write_outputs(records, results, json_path, Path(args.markdown) if args.markdown else None,
                  Path(args.png_dir) if args.png_dir else None, meta)
    print(results_to_markdown(results))
    LOG.info("wrote %s (+ .md, .npz) and PNGs", json_path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
