"""Refit a checkpoint's mode-probability head on its test-time candidates:
``python -m crossmodal_ros.tools.refit_scorer --checkpoint C --train-data TRAIN [TRAIN2 ...] --val-data VAL --out OUT.pt``.

The rest of the model is frozen (``training/scorer_refit.py``): the head is fine-tuned on z = 0
and the k-means centres it ranks in the node, picked on ``--val-data`` by cross-entropy (never
the test split). Writes ``OUT.pt`` (the checkpoint with the new head and a ``scorer_refit``
record; its stored mode temperature is dropped, it was fitted for the old head: run
``crossmodal_ros.tools.calibration --fit-data VAL --store`` next) and ``OUT.json`` / ``OUT.md`` /
``OUT.png`` (cross-entropy per epoch).
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

LOG = logging.getLogger("crossmodal_ros.tools.refit_scorer")


def to_markdown(report: dict) -> str:
    lines = [f"## Mode-head refit of `{report['checkpoint']}`", "",
             f"{report['train_targets']} training targets x {report['draw_sets']} draw sets from `{report['train_data']}`, "
             f"{report['val_targets']} validation targets from `{report['val_data']}`; candidates: z = 0 and "
             f"{report['num_modes'] - 1} k-means centres of {report['mode_draws'] - 1} draws (`mode_centres` "
             f"{report['mode_centres']}, latent scale "
             f"{report['latent_scale']:g}). Target: "
             + (f"softmax(-FDE / {report['target_temperature_m']:g} m)" if report["target_temperature_m"] > 0
                else "the closest candidate") + f". Kept: epoch {report['best_epoch']}.", "",
             "| epoch | train cross-entropy | validation cross-entropy |", "|---|---|---|"]
    for row in report["history"]:
        mark = " (kept)" if row["epoch"] == report["best_epoch"] else ""
        lines.append(f"| {row['epoch']}{mark} | {row['train_ce']:.4f} | {row['val_ce']:.4f} |")
    return "\n".join(lines) + "\n"


def plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [r["epoch"] for r in report["history"]]
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    ax.plot(epochs, [r["train_ce"] for r in report["history"]], "o-", label="train")
    ax.plot(epochs, [r["val_ce"] for r in report["history"]], "s-", label="validation")
    ax.axvline(report["best_epoch"], color="grey", ls=":", label="kept")
    ax.set_xlabel("epoch (0 = the head as trained)")
    ax.set_ylabel("class-weighted cross-entropy")
    ax.set_title("mode-head refit on test-time candidates", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crossmodal_ros.tools.refit_scorer", description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--train-data", required=True, nargs="+",
                   help="dataset(s) the head is fitted on (training splits)")
    p.add_argument("--val-data", required=True, help="dataset that picks the epoch (validation; never test)")
    p.add_argument("--out", type=Path, required=True, help="OUT.pt (+ OUT.json, OUT.md, OUT.png)")
    p.add_argument("--modality", default="bev", help="the branch whose head is refitted")
    p.add_argument("--num-samples", type=int, default=20, help="published samples N (the node's model.num_samples)")
    p.add_argument("--num-modes", type=int, default=6)
    p.add_argument("--draw-sets", type=int, default=4, help="independent candidate sets per training target")
    p.add_argument("--target-temperature-m", type=float, default=0.0,
                   help="soften the head's target to softmax(-FDE / T) over the candidates (metres; 0: the "
                        "closest candidate, as training). Larger T moves the most probable mode towards the "
                        "candidate of least expected error")
    p.add_argument("--epochs", type=int, default=20)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--batch-size", type=int, default=512, help="targets per optimiser step")
    p.add_argument("--data-batch-size", type=int, default=8, help="windows per forward pass while collecting")
    p.add_argument("--max-batches", type=int, default=0, help="windows batches per split (0 = all; for tests)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    import torch
    from torch.utils.data import DataLoader
    from tqdm import tqdm

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.inference.checkpoint import (
        check_preprocessing,
        inference_settings_of,
        inputs_config_of,
        load_checkpoint,
        model_from_checkpoint,
        save_checkpoint,
    )
    from crossmodal_ros.tools.train import variant_fields
    from crossmodal_ros.training.scorer_refit import collect_examples, concat_examples, refit_scorer

    torch.set_num_threads(args.threads)
    ckpt = load_checkpoint(args.checkpoint)
    model = model_from_checkpoint(ckpt)
    if not model.has_mode_scorer(args.modality):
        p.error(f"{args.checkpoint} has no mode-probability head on its {args.modality!r} branch")
    stored = inference_settings_of(ckpt)
    mode_samples = int(stored["mode_samples"])
    mode_draws = mode_samples or args.num_samples
    train_cfg = ckpt.get("train_config") or {}
    class_weights = tuple(train_cfg.get("class_loss_weights") or ())
    generator = torch.Generator().manual_seed(args.seed)
    # the branch's own view only (fusion: every view): the other view's rasters are half the reading
    fields = variant_fields(ckpt["variant"], model.modalities if model.spec.fusion else (args.modality,))

    def examples(data_dir: str, draw_sets: int, semantic_dropout: float, desc: str):
        data = TrajectoryDataset(data_dir, fields=fields)
        check_preprocessing(inputs_config_of(ckpt), data.inputs_config)
        loader = DataLoader(data, batch_size=args.data_batch_size, shuffle=False, collate_fn=collate_samples)
        total = min(len(loader), args.max_batches) if args.max_batches else len(loader)
        batches = (b for j, b in zip(range(total), loader))
        return collect_examples(model, tqdm(batches, total=total, desc=desc, unit="batch"), args.modality,
                                args.num_samples, args.num_modes, draw_sets, generator, stored["latent_scale"],
                                mode_samples, semantic_dropout, class_weights)

    # training windows as training saw them (label channels dropped at the recipe's rate); the
    # validation windows as crossmodal-eval scores them
    train = concat_examples([examples(d, args.draw_sets, float(train_cfg.get("semantic_dropout", 0.0)),
                                      f"train targets ({Path(d).parent.name}/{Path(d).name})")
                             for d in args.train_data])
    val = examples(args.val_data, 1, 0.0, "validation targets")
    scorer = model.branches[args.modality].scorer
    bar = tqdm(total=args.epochs, desc="refit", unit="epoch")

    def progress(epoch: int, row: dict) -> None:
        bar.update(1)
        bar.set_postfix(train=f"{row['train_ce']:.4f}", val=f"{row['val_ce']:.4f}")

    # the shuffle draws from its own generator: refits of the same examples with other settings
    # (say, another target temperature) differ only by that setting
    shuffle = torch.Generator().manual_seed(args.seed + 1)
    result = refit_scorer(scorer, train, val, args.epochs, args.lr, args.batch_size, shuffle, progress,
                          args.target_temperature_m)
    bar.close()
    prefix = f"branches.{args.modality}.scorer."
    for k, v in result.state_dict.items():
        ckpt["state_dict"][prefix + k] = v.detach().clone()
    report = {"checkpoint": args.checkpoint, "train_data": ", ".join(args.train_data), "val_data": args.val_data,
              "modality": args.modality, "num_samples": args.num_samples, "num_modes": args.num_modes,
              "mode_draws": mode_draws, "mode_centres": model.cfg.mode_centres, "latent_scale": stored["latent_scale"],
              "draw_sets": args.draw_sets, "target_temperature_m": args.target_temperature_m,
              "epochs": args.epochs, "lr": args.lr, "batch_size": args.batch_size, "seed": args.seed,
              "train_targets": len(train), "val_targets": len(val), "best_epoch": result.best_epoch,
              "history": result.history}
    ckpt["scorer_refit"] = {k: v for k, v in report.items() if k != "history"} | {
        "val_ce_before": result.history[0]["val_ce"], "val_ce_after": result.history[result.best_epoch]["val_ce"]}
    if "inference" in ckpt:
        dropped = ckpt["inference"].pop("mode_temperature", None)
        if dropped is not None:
            ckpt["inference"]["fitted_on"] = (f"{ckpt['inference'].get('fitted_on', '')}; mode temperature {dropped:g} "
                                              "dropped by the scorer refit (fitted for the old head)")
            LOG.warning("dropped the stored mode temperature %g (fitted for the old head): run "
                        "`python -m crossmodal_ros.tools.calibration --fit-data %s --store ...` on %s", dropped,
                        args.val_data, args.out)
    save_checkpoint(args.out, ckpt)
    out = args.out.with_suffix("")
    Path(f"{out}.json").write_text(json.dumps(report, indent=2))
    md = to_markdown(report)
    Path(f"{out}.md").write_text(md)
    plot(report, Path(f"{out}.png"))
    print(md)
    LOG.info("wrote %s (+ .json, .md, .png)", args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
