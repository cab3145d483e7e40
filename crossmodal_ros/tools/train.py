"""Train a trajectory-prediction model: ``crossmodal-train --config config/train/<name>.yaml [key=value ...]``.

Overrides use dotted keys of the YAML (``train.epochs=3 model.latent_dim=8``). The training
and validation datasets (``train.train_data``, read as one with any ``train.extra_train_data``,
and ``train.val_data``; directories written by ``crossmodal-dataset``, refused unless they share
one preprocessing and flow method) decide the preprocessing; the checkpoints in ``train.out_dir``
(``best.pt``, ``last.pt``) record it. Multi-process: ``torchrun --nproc_per_node=2 -m
crossmodal_ros.tools.train --config ...`` (gloo, CPU).
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

import yaml

from crossmodal_ros.core.config_loading import config_to_dict
from crossmodal_ros.networks.variants import variant_spec
from crossmodal_ros.inference.checkpoint import check_preprocessing
from crossmodal_ros.training.config import ExperimentConfig, load_experiment_config

LOG = logging.getLogger("crossmodal_ros.tools.train")


def dataset_fields(cfg: ExperimentConfig) -> tuple[str, ...] | None:
    """The dataset fields the model needs (rasters skipped without Env, other views skipped)."""
    return variant_fields(cfg.model.variant, tuple(cfg.model.modalities))


def variant_fields(variant: str, modalities: tuple[str, ...]) -> tuple[str, ...]:
    """The dataset fields a ``variant`` model reads for ``modalities`` (its views' fields, rasters
    only with Env; a trajectory-only model reads the top-down view's; ``frontal_m`` reads the
    frontal view's and the top-down positions)."""
    from crossmodal_ros.data.dataset import FIELD_ENCODING

    spec = variant_spec(variant)
    mods = ("bev",) if spec.trajectory_only else modalities
    keep = []
    for name in FIELD_ENCODING:
        view = "bev" if name.startswith("bev_") else "frontal" if name.startswith("frontal_") else None
        raster = name.endswith("_static") or name.endswith("_flow")
        # frontal_m: the camera's fields, and the top-down positions without the top-down rasters
        wanted = view is None or view in mods or (
            "frontal_m" in mods and (view == "frontal" or (view == "bev" and not raster)))
        if not wanted or (raster and not spec.use_env):
            continue
        keep.append(name)
    return tuple(keep)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="crossmodal-train", description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="config/train/<name>.yaml")
    parser.add_argument("overrides", nargs="*", help="section.key=value overrides")
    parser.add_argument("--log-level", default="INFO")
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")

    from torch.utils.data import ConcatDataset

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.training.loop import train

    cfg = load_experiment_config(args.config, args.overrides)
    fields = dataset_fields(cfg)
    train_set = TrajectoryDataset(cfg.train.train_data, fields=fields)
    extra_sets = [TrajectoryDataset(d, fields=fields) for d in cfg.train.extra_train_data]
    val_set = TrajectoryDataset(cfg.train.val_data, fields=fields) if cfg.train.val_data else None
    for other in [*extra_sets, *([val_set] if val_set is not None else [])]:
        check_preprocessing(train_set.inputs_config, other.inputs_config)
        if other.flow_method != train_set.flow_method:
            raise ValueError(f"{other.root}: flow method {other.flow_method} != {train_set.flow_method} of "
                             f"{train_set.root}")
    windows = ConcatDataset([train_set, *extra_sets]) if extra_sets else train_set
    out_dir = Path(cfg.train.out_dir)
    rank0 = int(os.environ.get("RANK", "0")) == 0  # under torchrun only rank 0 validates, saves and reports
    if rank0:
        out_dir.mkdir(parents=True, exist_ok=True)
        with open(out_dir / "config.yaml", "w") as fh:
            yaml.safe_dump({**config_to_dict(cfg), "overrides": list(args.overrides), "source": str(args.config)}, fh)
    LOG.info("training %s on %d windows (val %s) -> %s", cfg.model.variant, len(windows),
             len(val_set) if val_set is not None else "none", out_dir)
    result = train(cfg, train_set.inputs_config, windows, val_set, collate_samples, flow_method=train_set.flow_method)
    if rank0:
        LOG.info("best score %.4f after %d steps in %.1f min; checkpoints in %s", result.best_score, result.steps,
                 result.seconds / 60, out_dir)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
