"""Calibration of the published mode probabilities: ``python -m crossmodal_ros.tools.calibration
--data TEST --fit-data VAL --checkpoint C --out docs/results/calibration``.

The model's K published modes per agent (top-down view), as the node makes them: with a
mode-probability head, z = 0 and scored cluster centres with the head's softmax
(``predict_modes``); without one, the N samples clustered with cluster-mass probabilities
(``core.modes.select_modes``). A temperature on those probabilities is fitted on
``--fit-data`` (validation; never the evaluation split) and both the plain mass (T = 1) and the
fitted temperature are reported on ``--data``: top-1 = best rate, brier-minFDE_K against the same
modes with uniform probabilities (recording-level bootstrap interval), reliability table and
diagram. Writes ``OUT.json``, ``OUT.md`` and ``OUT.png`` (metrics/calibration.py).

``--store OUT.pt`` writes a copy of the checkpoint carrying the latent scale and the NLL-fitted
temperature as its ``inference`` settings, which the node and ``crossmodal-eval`` use unless
``model.latent_scale`` / ``model.mode_temperature`` are set (``checkpoint.resolve_inference``).
The NLL fit (a proper score for "which mode is best") is stored rather than the brier-minFDE fit,
which sharpens the probabilities past their observed frequencies (see the reliability table).
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from crossmodal_ros.core.modes import select_modes
from crossmodal_ros.metrics.calibration import (
    ModeSet,
    calibration_report,
    fit_temperature,
    plot_reliability,
)

LOG = logging.getLogger("crossmodal_ros.tools.calibration")


def collect(model, data_dir: str, num_samples: int, num_modes: int, batch_size: int, max_batches: int,
            seed: int, every: int = 1, latent_scale: float = 1.0, mode_samples: int = 0) -> tuple[ModeSet, float]:
    """The model's modes, their probabilities and the true futures of every evaluated agent of a
    dataset (of every ``every``-th window: a spread-out subset, all recordings kept); latent draws
    times ``latent_scale`` (the node's ``model.latent_scale``), modes from ``mode_samples`` draws
    (the node's ``model.mode_samples``; 0 = ``num_samples``)."""
    import torch
    from torch.utils.data import DataLoader
    from tqdm import tqdm

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.inference.checkpoint import check_preprocessing
    from crossmodal_ros.metrics.evaluation import eval_mask
    from crossmodal_ros.tools.evaluate import IndexedDataset

    data = TrajectoryDataset(data_dir)
    check_preprocessing(model.inputs_cfg, data.inputs_config)
    from torch.utils.data import Subset

    indexed = IndexedDataset(data)
    if every > 1:
        indexed = Subset(indexed, list(range(0, len(indexed), every)))
    loader = DataLoader(indexed, batch_size=batch_size, shuffle=False, collate_fn=collate_samples)
    generator = torch.Generator().manual_seed(seed)
    parts: dict[str, list] = {"modes": [], "mass": [], "gt": [], "recording": [], "class_ids": []}
    total = min(len(loader), max_batches) if max_batches else len(loader)
    with torch.no_grad():
        for j, batch in enumerate(tqdm(loader, total=total, desc=f"modes {Path(data_dir).name}", unit="batch")):
            if max_batches and j >= max_batches:
                break
            batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
            if "bev_future_m" not in batch:
                continue
            mask = eval_mask(batch, "bev", model.inputs_cfg)
            if not bool(mask.any()):
                continue
            if getattr(model, "has_mode_scorer", lambda _: False)("bev"):  # the node publishes the head's modes
                _, modes, probs = model.predict_modes(batch, "bev", num_samples, num_modes, generator, latent_scale,
                                                      mode_samples)
                sel = mask.numpy()
                parts["modes"].append(modes[sel].astype(np.float64))
                parts["mass"].append(probs[sel].astype(np.float64))
            else:  # clustered samples, probability = cluster mass
                pos, _ = model.predict(batch, "bev", num_samples, generator=generator, latent_scale=latent_scale)
                m = select_modes(pos[mask].numpy(), num_modes)
                parts["modes"].append(m.trajectories.astype(np.float64))
                parts["mass"].append(m.mass.astype(np.float64))
            rows = torch.nonzero(mask)[:, 0].numpy()
            parts["gt"].append(batch["bev_future_m"][mask].numpy().astype(np.float64))
            parts["recording"].append(np.array([data.samples[int(i)]["bag"] for i in batch["sample_index"].numpy()[rows]],
                                               dtype=object))
            parts["class_ids"].append(batch["class_ids"][mask].numpy())
    if not parts["modes"]:
        raise SystemExit(f"no evaluable agents in {data_dir}")
    return ModeSet(**{k: np.concatenate(v) for k, v in parts.items()}), data.inputs_config.dt_s


def cached_collect(cache_dir: Path | None, checkpoint: str, model, data_dir: str, num_samples: int, num_modes: int,
                   batch_size: int, max_batches: int, seed: int, every: int = 1, latent_scale: float = 1.0,
                   mode_samples: int = 0) -> tuple[ModeSet, float]:
    """``collect`` through an .npz cache keyed by the checkpoint's bytes, the dataset and the settings
    (collecting a split's modes is the slow part; a refit or a second report reuses them)."""
    import hashlib

    if cache_dir is None:
        return collect(model, data_dir, num_samples, num_modes, batch_size, max_batches, seed, every, latent_scale,
                       mode_samples)
    h = hashlib.sha256(Path(checkpoint).read_bytes())
    h.update(f"{Path(data_dir).resolve()}|{num_samples}|{num_modes}|{max_batches}|{seed}|{every}".encode())
    if latent_scale != 1.0:  # keeps the keys of caches written before the option existed
        h.update(f"|latent_scale={latent_scale!r}".encode())
    if mode_samples and mode_samples != num_samples:
        h.update(f"|mode_samples={mode_samples}".encode())
    path = Path(cache_dir) / f"modes_{Path(data_dir).name}_{h.hexdigest()[:16]}.npz"
    if path.is_file():
        z = np.load(path, allow_pickle=True)
        LOG.info("reusing the collected modes in %s", path)
        return ModeSet(z["modes"], z["mass"], z["gt"], z["recording"], z["class_ids"]), float(z["dt_s"])
    ms, dt_s = collect(model, data_dir, num_samples, num_modes, batch_size, max_batches, seed, every, latent_scale,
                       mode_samples)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, modes=ms.modes, mass=ms.mass, gt=ms.gt, recording=ms.recording, class_ids=ms.class_ids, dt_s=dt_s)
    return ms, dt_s


def to_markdown(result: dict) -> str:
    lines = [f"## Mode calibration on `{result['data']}`", "",
             f"Model `{result['checkpoint']}`, every {result['every']}. window, "
             f"N = {result['num_samples']} samples -> K = {result['num_modes']} modes "
             f"({result['probabilities_from']}); temperatures fitted on `{result['fit_data'] or '-'}`: "
             f"T = {result['fitted_temperature_nll']} (mean -log p_best) and {result['fitted_temperature']} "
             f"(mean (1 - p_best)^2)"
             + (" (in-sample: fitted on the reported split)." if result.get("temperature_in_sample") else "."), "",
             "| probabilities | agents | top-1 = best | chance | brier-minFDE | uniform | improvement [95 % CI] | "
             "max gap (bins >= 5 %) | ECE |", "|---|---|---|---|---|---|---|---|---|"]
    for name, r in result["reports"].items():
        lo, hi = r["brier_improvement_ci95"]
        lines.append(f"| {name} | {r['agents']} | {r['top1_is_best']:.3f} | {r['top1_chance']:.3f} | "
                     f"{r['brier_minFDE']:.3f} | {r['brier_minFDE_uniform']:.3f} | "
                     f"{100 * r['brier_improvement']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] | "
                     f"{r['max_gap_bins_over_5pct']:.3f} | {r['ece']:.3f} |")
    lines += ["", "Reliability (T = 1): bin, share of the modes, mean predicted, observed best-mode frequency", "",
              "| bin | share | predicted | observed |", "|---|---|---|---|"]
    rel = result["reports"][next(iter(result["reports"]))]["reliability"]
    for r in rel:
        if r["count"]:
            lines.append(f"| {r['bin'][0]:.1f}-{r['bin'][1]:.1f} | {100 * r['share']:.1f} % | {r['predicted']:.3f} | "
                         f"{r['observed']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crossmodal-calibration", description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, help="dataset to report on (the test split)")
    p.add_argument("--fit-data", default=None, help="dataset the temperature is fitted on (validation)")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out", type=Path, required=True, help="output prefix: OUT.json, OUT.md, OUT.png")
    p.add_argument("--num-samples", type=int, default=20)
    p.add_argument("--num-modes", type=int, default=6)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--max-batches", type=int, default=0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--every", type=int, default=1, help="use every EVERY-th window (a spread-out subset)")
    p.add_argument("--latent-scale", type=float, default=0.0,
                   help="scale of the latent draws (model.latent_scale; default 0 = the checkpoint's)")
    p.add_argument("--mode-samples", type=int, default=0,
                   help="latent draws the modes are clustered from (model.mode_samples; default 0 = the checkpoint's, "
                        "--num-samples for one without); --store keeps it")
    p.add_argument("--store", type=Path, default=None, metavar="OUT.pt",
                   help="write a copy of the checkpoint that carries the --latent-scale and the temperature fitted "
                        "on --fit-data by NLL as its inference settings (what the node uses by default)")
    p.add_argument("--cache", type=Path, default=None, help="folder for the collected modes (.npz), reused when "
                   "the checkpoint, dataset and settings match")
    args = p.parse_args(argv)
    if args.store is not None and (args.fit_data is None
                                   or Path(args.fit_data).resolve() == Path(args.data).resolve()):
        p.error("--store needs --fit-data other than --data (settings are fitted on validation, reported on test)")
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    from crossmodal_ros.inference.checkpoint import (
        load_checkpoint,
        model_from_checkpoint,
        resolve_inference,
        save_checkpoint,
        without_resume_state,
    )

    ckpt = load_checkpoint(args.checkpoint)
    model = model_from_checkpoint(ckpt)
    resolved = resolve_inference(ckpt, args.latent_scale, 0.0, args.mode_samples)[0]
    args.latent_scale, args.mode_samples = resolved["latent_scale"], int(resolved["mode_samples"])
    mode_draws = args.mode_samples or args.num_samples  # 0: the modes come from the samples
    temperature, scores, t_nll, nll_scores = 1.0, {}, 1.0, {}
    if args.fit_data:
        fit, dt_s = cached_collect(args.cache, args.checkpoint, model, args.fit_data, args.num_samples,
                                   args.num_modes, args.batch_size, args.max_batches, args.seed, args.every,
                                   args.latent_scale, args.mode_samples)
        temperature, scores = fit_temperature(fit, dt_s)
        t_nll, nll_scores = fit_temperature(fit, dt_s, objective="nll")
        LOG.info("fitted temperature %.4g (brier-minFDE), %.4g (NLL) on %s (%d agents)", temperature, t_nll,
                 args.fit_data, len(fit.gt))
    same = args.fit_data is not None and Path(args.fit_data).resolve() == Path(args.data).resolve()
    if same:  # fitted and reported on one split: in-sample for T (say so; the test split is the honest one)
        LOG.warning("--fit-data is --data: the fitted temperature is reported in-sample")
        ms = fit
    else:
        ms, dt_s = cached_collect(args.cache, args.checkpoint, model, args.data, args.num_samples, args.num_modes,
                                  args.batch_size, args.max_batches, args.seed + 1, args.every, args.latent_scale,
                                  args.mode_samples)
    base = "head softmax (T = 1)" if getattr(model, "has_mode_scorer", lambda _: False)("bev") else "cluster mass (T = 1)"
    reports = {base: calibration_report(ms, dt_s, 1.0)}
    if args.fit_data:
        reports[f"T = {t_nll:g} (fitted: NLL)"] = calibration_report(ms, dt_s, t_nll)
        reports[f"T = {temperature:g} (fitted: brier-minFDE)"] = calibration_report(ms, dt_s, temperature)
    head = getattr(model, "has_mode_scorer", lambda _: False)("bev")
    result = {"data": args.data, "fit_data": args.fit_data, "checkpoint": args.checkpoint, "every": args.every,
              "probabilities_from": "the mode-probability head" if head else "cluster mass",
              "num_samples": args.num_samples, "num_modes": args.num_modes, "latent_scale": args.latent_scale,
              "mode_samples": mode_draws,
              "fitted_temperature": temperature,
              "fitted_temperature_nll": t_nll, "temperature_in_sample": bool(same),
              "temperature_scores_on_fit_data": scores, "temperature_nll_on_fit_data": nll_scores, "reports": reports}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=2))
    md = to_markdown(result)
    Path(f"{args.out}.md").write_text(md)
    plot_reliability(f"{args.out}.png", reports, f"mode calibration on {Path(args.data).name} "
                     f"(N={args.num_samples}, K={args.num_modes})")
    print(md)
    if args.store is not None:
        ckpt["inference"] = {"latent_scale": float(args.latent_scale), "mode_temperature": float(t_nll),
                             "mode_samples": int(args.mode_samples),
                             "fitted_on": f"{args.fit_data}: temperature by NLL of the best of {args.num_modes} modes "
                                          f"(every {args.every}. window, N = {args.num_samples}, modes from "
                                          f"{mode_draws} draws)"}
        save_checkpoint(args.store, without_resume_state(ckpt))
        LOG.info("wrote %s with inference settings %s", args.store, ckpt["inference"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
