"""Evaluate checkpoints the way the paper does: ``crossmodal-eval --checkpoint C [C ...] --data D --json OUT [--samples 1 10 20]``.

ADE/FDE at 1-4 s (best of N by ADE at 4 s; N = 1 uses z = 0), success rate at 1.0/1.5/2.0 m
(frontal: 10/15/20 px) and SR curves (PNG), per class, for every view the model has
(top-down in metres, frontal in pixels), with constant velocity on the same agents.
JSON layout: ``results[method]["N=<n>"][view]`` (crossmodal_ros/metrics/tables.py).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from torch.utils.data import DataLoader

from crossmodal_ros.metrics.evaluation import evaluate, results_from_errors, success_curves
from crossmodal_ros.metrics.plots import plot_success_rate_curves
from crossmodal_ros.metrics.tables import results_to_markdown, write_json, write_markdown
from crossmodal_ros.inference.checkpoint import check_preprocessing, inputs_config_of, load_checkpoint, model_from_checkpoint

LOG = logging.getLogger("crossmodal_ros.tools.evaluate")
SR_CURVE_MAX = {"bev": 5.0, "frontal": 50.0}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="crossmodal-eval", description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", nargs="+", required=True, help="one or more checkpoints (.pt)")
    parser.add_argument("--name", nargs="*", default=None, help="method names (default: each checkpoint's variant)")
    parser.add_argument("--data", required=True, help="dataset directory (crossmodal-dataset)")
    parser.add_argument("--json", required=True, help="output JSON")
    parser.add_argument("--markdown", default=None, help="output Markdown (default: JSON path with .md)")
    parser.add_argument("--png-dir", default=None, help="SR curve PNGs (default: beside the JSON)")
    parser.add_argument("--samples", type=int, nargs="+", default=[1, 10, 20])
    parser.add_argument("--views", nargs="*", default=None, help="bev and/or frontal (default: the model's)")
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--max-batches", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--log-level", default="INFO")
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples

    data = TrajectoryDataset(args.data)
    names = args.name or []
    all_errors: dict = {}
    for i, path in enumerate(args.checkpoint):
        ckpt = load_checkpoint(path)
        check_preprocessing(inputs_config_of(ckpt), data.inputs_config)
        model = model_from_checkpoint(ckpt)
        method = names[i] if i < len(names) else ckpt["variant"]
        views = tuple(v for v in (args.views or model.modalities) if v in model.modalities)
        loader = DataLoader(data, batch_size=args.batch_size, shuffle=False, collate_fn=collate_samples)

        def batches():
            for j, b in enumerate(loader):
                if args.max_batches and j >= args.max_batches:
                    return
                yield b

        LOG.info("evaluating %s (%s) on %s, views %s, N %s", method, path, args.data, views, args.samples)
        errors = evaluate(model, batches(), views, tuple(args.samples), data.inputs_config.dt_s, method,
                          seed=args.seed, with_constant_velocity=True)
        for key, acc in errors.items():
            if key[0] == "constant_velocity" and key in all_errors:
                continue  # same agents, same numbers: keep the first
            all_errors[key] = acc
    results = results_from_errors(all_errors)
    json_path = write_json(results, args.json)
    md_path = write_markdown(results, args.markdown or Path(args.json).with_suffix(".md"))
    png_dir = Path(args.png_dir) if args.png_dir else json_path.parent
    for view in sorted({k[2] for k in all_errors}):
        unit = "m" if view == "bev" else "px"
        plot_success_rate_curves(success_curves(all_errors, view, SR_CURVE_MAX[view]),
                                 png_dir / f"{json_path.stem}_sr_{view}.png", unit=unit, title=f"{view} view")
    print(results_to_markdown(results))
    LOG.info("wrote %s, %s and SR curves in %s", json_path, md_path, png_dir)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
