"""Plain PyTorch training loop: seeded, tqdm progress, periodic validation, best and last
checkpoints, resumable from ``<out_dir>/last.pt``; data-parallel over processes with
``torchrun`` when ``WORLD_SIZE`` > 1 (NCCL on CUDA, gloo on the CPU). ``train.device`` picks
the device (``auto``: CUDA when available); model, batches and loss live there; validation
runs on a CPU copy of the model (the evaluation code is CPU numpy).

Validation score: minADE@4s (N = ``val_samples``) of the "bev" view when the model has one
(else its first view); lower is better; ``best.pt`` holds the best so far.
"""

from __future__ import annotations

import logging
import os
import random
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset
from tqdm import tqdm

from crossmodal_ros.core.model_inputs import METRIC_MODALITIES, InputsConfig
from crossmodal_ros.metrics.evaluation import evaluate, results_from_errors
from crossmodal_ros.networks.registry import build_model, resolve_model_config
from crossmodal_ros.inference.checkpoint import load_checkpoint, make_checkpoint, save_checkpoint
from crossmodal_ros.training.augment import drop_semantic_channels
from crossmodal_ros.training.config import ExperimentConfig
from crossmodal_ros.training.losses import LossWeights, total_loss
from crossmodal_ros.training.lr_schedule import budget_progress, check_schedule, lr_factor
from crossmodal_ros.training.tracks_warm_start import check_same_meaning, freeze_tracks_parts, warm_start_from_tracks

LOG = logging.getLogger(__name__)


@dataclass
class TrainResult:
    """What a run ended with."""

    best_score: float
    best_metrics: dict[str, float]
    steps: int
    epochs: int
    seconds: float
    out_dir: Path


def seed_everything(seed: int) -> None:
    """Python, numpy and torch RNGs."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def resolve_device(name: str) -> torch.device:
    """``auto`` -> CUDA when available, else CPU; ``cuda`` without a GPU is a clear error. Under
    torchrun on CUDA each process takes the GPU of its ``LOCAL_RANK``."""
    if name not in ("auto", "cpu", "cuda"):
        raise ValueError(f"train.device must be auto, cpu or cuda, got {name!r}")
    if name == "cpu" or (name == "auto" and not torch.cuda.is_available()):
        return torch.device("cpu")
    if not torch.cuda.is_available():
        raise ValueError("train.device is cuda but torch sees no CUDA device (this torch build is "
                         f"{torch.__version__}; CPU builds have no CUDA)")
    return torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))


def _distributed(device: torch.device) -> tuple[int, int]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not torch.distributed.is_initialized():
        torch.distributed.init_process_group(backend="nccl" if device.type == "cuda" else "gloo")
    rank = torch.distributed.get_rank() if world > 1 else 0
    return rank, world


def tracks_modalities(model: torch.nn.Module) -> tuple[str, ...]:
    """The branches ``train.init_tracks_from`` starts from the tracks-only model: those in metres
    ("bev", "frontal_m"; ``METRIC_MODALITIES``)."""
    return tuple(m for m in model.modalities if m in METRIC_MODALITIES)


def validation_metrics(model: torch.nn.Module, loader: DataLoader, cfg: ExperimentConfig, dt_s: float,
                       max_batches: int = 0) -> tuple[float, dict[str, float]]:
    """(score, flat metrics) on the validation loader."""
    model.eval()

    def batches():
        for i, b in enumerate(loader):
            if max_batches and i >= max_batches:
                return
            yield b

    n = cfg.train.val_samples
    views = tuple(model.modalities)
    errors = evaluate(model, batches(), views, (1, n) if n > 1 else (1,), dt_s, cfg.model.variant,
                      seed=cfg.train.seed, with_constant_velocity=False)
    results = results_from_errors(errors, per_class=False).get(cfg.model.variant, {})
    flat: dict[str, float] = {}
    for n_key, by_view in results.items():
        for view, cell in by_view.items():
            for h, v in cell["minADE"].items():
                if v is not None:
                    flat[f"val/{view}/{n_key}/minADE@{h}"] = v
            for h, v in cell["minFDE"].items():
                if v is not None:
                    flat[f"val/{view}/{n_key}/minFDE@{h}"] = v
    main_view = "bev" if "bev" in views else views[0]
    score = flat.get(f"val/{main_view}/N={n}/minADE@4s", float("inf"))
    model.train()
    return score, flat


def training_step(net: torch.nn.Module, modalities: tuple[str, ...], batch: dict[str, torch.Tensor],
                  opt: torch.optim.Optimizer, weights: LossWeights, grad_clip: float,
                  autocast_dtype: torch.dtype | None = None) -> dict[str, float]:
    """One optimisation step (forward with ``weights.samples`` posterior samples and the z = 0
    pass when weighted, loss, backward, optional clipping, ``opt.step()``); returns the loss parts.
    ``autocast_dtype``: run forward and loss under CUDA autocast with that dtype."""
    with torch.autocast("cuda", dtype=autocast_dtype or torch.bfloat16, enabled=autocast_dtype is not None):
        outputs = net(batch, num_samples=weights.samples, zero_z=weights.zero_z > 0,
                      mode_candidates=weights.mode_candidates if weights.mode_score > 0 else 0)
        loss, parts = total_loss(outputs, weights, modalities, batch.get("class_ids"))
    opt.zero_grad(set_to_none=True)
    loss.backward()
    if grad_clip > 0:
        torch.nn.utils.clip_grad_norm_(net.parameters(), grad_clip)
    opt.step()
    return parts


def train(cfg: ExperimentConfig, inputs_cfg: InputsConfig, train_set: Dataset, val_set: Dataset | None,
          collate_fn: Callable, flow_method: str | None = None) -> TrainResult:
    """Train ``cfg.model`` on ``train_set``; checkpoints in ``cfg.train.out_dir``."""
    tc = cfg.train
    device = resolve_device(tc.device)
    rank, world = _distributed(device)
    autocast_dtype = torch.bfloat16 if tc.mixed_precision and device.type == "cuda" else None
    if tc.torch_threads > 0:
        torch.set_num_threads(tc.torch_threads)
    seed_everything(tc.seed + rank)
    out_dir = Path(tc.out_dir)
    model_cfg = resolve_model_config(cfg.model, inputs_cfg)
    model = build_model(model_cfg, inputs_cfg).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=tc.lr, weight_decay=tc.weight_decay, foreach=True)
    check_schedule(tc.lr_schedule, tc.max_steps, tc.max_minutes)
    if tc.init_from and tc.init_tracks_from:
        raise ValueError("train.init_from and train.init_tracks_from are two warm starts: set one")
    if tc.freeze_tracks and not tc.init_tracks_from:
        raise ValueError("train.freeze_tracks keeps train.init_tracks_from's weights fixed: set that too")
    step, epoch, best_score, best_metrics = 0, 0, float("inf"), {}
    minutes_before = 0.0  # training minutes of the earlier sessions of a resumed run
    last_path = out_dir / "last.pt"
    if tc.resume and last_path.is_file():
        ckpt = load_checkpoint(last_path)
        model.load_state_dict(ckpt["state_dict"])
        if "optimizer" in ckpt:
            opt.load_state_dict(ckpt["optimizer"])
        if "torch_rng_state" in ckpt:
            torch.set_rng_state(ckpt["torch_rng_state"])
        step, epoch = int(ckpt["step"]), int(ckpt["epoch"])
        minutes_before = float(ckpt.get("train_minutes", 0.0))
        best_score = float(ckpt["metrics"].get("best_score", float("inf")))
        best_metrics = dict(ckpt["metrics"])
        if rank == 0:
            LOG.info("resumed from %s at epoch %d step %d (best %.4f)", last_path, epoch, step, best_score)
    elif tc.init_from:
        model.load_state_dict(load_checkpoint(tc.init_from)["state_dict"])
        if rank == 0:
            LOG.info("weights from %s (warm start at step 0)", tc.init_from)
    elif tc.init_tracks_from:
        tracks = load_checkpoint(tc.init_tracks_from)
        check_same_meaning(tracks.get("model_config", {}), model.cfg)
        for m in tracks_modalities(model):
            copied = warm_start_from_tracks(model, tracks["state_dict"], m)
            if rank == 0:
                LOG.info("%s branch from the tracks-only %s (%d tensors; environment terms at zero; warm start at "
                         "step 0)", m, tc.init_tracks_from, len(copied))
    if tc.freeze_tracks:
        for m in tracks_modalities(model):
            frozen = freeze_tracks_parts(model, m)
            if rank == 0:
                LOG.info("%d tracks-only tensors of the %s branch fixed (train.freeze_tracks)", len(frozen), m)
    net: torch.nn.Module = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == "cuda" else None, find_unused_parameters=True)
    sampler = torch.utils.data.distributed.DistributedSampler(train_set, seed=tc.seed) if world > 1 else None
    g = torch.Generator().manual_seed(tc.seed + rank)
    augment_g = torch.Generator().manual_seed(tc.seed + 7919 + rank)
    loader = DataLoader(train_set, batch_size=tc.batch_size, shuffle=sampler is None, sampler=sampler,
                        collate_fn=collate_fn, num_workers=tc.num_workers, generator=g, drop_last=False,
                        pin_memory=device.type == "cuda")
    val_loader = (DataLoader(val_set, batch_size=tc.batch_size, shuffle=False, collate_fn=collate_fn,
                             num_workers=tc.num_workers) if val_set is not None and rank == 0 else None)
    weights = LossWeights.from_config(tc, diversity_on=model.spec.diversity)
    started = time.monotonic()
    train_cfg_for_ckpt = tc

    def checkpoint(path: Path, metrics: dict[str, float], with_optimizer: bool) -> None:
        save_checkpoint(path, make_checkpoint(model, model_cfg, inputs_cfg, metrics=metrics, train_cfg=train_cfg_for_ckpt,
                                              step=step, epoch=epoch, optimizer=opt if with_optimizer else None,
                                              flow_method=flow_method, train_minutes=train_minutes()))

    def validate() -> None:
        nonlocal best_score, best_metrics
        if val_loader is None:
            return
        scored = model
        if device.type != "cpu":  # the evaluation code is CPU numpy: score a CPU copy
            scored = build_model(model_cfg, inputs_cfg)
            scored.load_state_dict({k: v.detach().cpu() for k, v in model.state_dict().items()})
        score, metrics = validation_metrics(scored, val_loader, cfg, inputs_cfg.dt_s, tc.val_max_batches)
        LOG.info("step %d validation score %.4f %s", step, score,
                 {k: round(v, 3) for k, v in metrics.items() if k.endswith("@4s")})
        if score < best_score:
            best_score, best_metrics = score, {**metrics, "best_score": score, "best_step": float(step)}
            checkpoint(out_dir / "best.pt", best_metrics, with_optimizer=False)

    def train_minutes() -> float:
        return minutes_before + (time.monotonic() - started) / 60

    def out_of_budget() -> bool:
        return (tc.max_steps and step >= tc.max_steps) or (tc.max_minutes and train_minutes() >= tc.max_minutes)

    def set_scheduled_lr(minutes: float) -> None:
        factor = lr_factor(tc.lr_schedule, budget_progress(step, minutes, tc.max_steps, tc.max_minutes),
                           tc.lr_final_fraction)
        for group in opt.param_groups:
            group["lr"] = tc.lr * factor

    model.train()
    done = bool(out_of_budget())
    while epoch < tc.epochs and not done:
        if sampler is not None:
            sampler.set_epoch(epoch)
        bar = tqdm(loader, desc=f"epoch {epoch + 1}/{tc.epochs}", disable=rank != 0, leave=False)
        for batch in bar:
            batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
            empty = batch["past_valid"].shape[1] == 0 or not bool(batch["future_valid"].any())
            minutes = train_minutes()
            if world > 1:  # every rank must take the same decisions (DDP all-reduces gradients)
                # ... and use one clock: the learning rate follows it and must be equal on all ranks
                flags = torch.tensor([float(empty), float(bool(out_of_budget())), minutes], dtype=torch.float64)
                torch.distributed.all_reduce(flags, op=torch.distributed.ReduceOp.MAX)
                empty, stop, minutes = bool(flags[0]), bool(flags[1]), float(flags[2])
                if stop:
                    done = True
                    break
            if empty:
                continue  # no agent with a target in this batch
            batch = drop_semantic_channels(batch, tc.semantic_dropout, augment_g)
            if device.type != "cpu":
                batch = {k: v.to(device, non_blocking=True) for k, v in batch.items()}
            if tc.lr_schedule != "constant":
                set_scheduled_lr(minutes)
            parts = training_step(net, model.modalities, batch, opt, weights, tc.grad_clip, autocast_dtype)
            step += 1
            if rank == 0:
                bar.set_postfix(loss=f"{parts['total']:.3f}")
                if tc.log_every_steps and step % tc.log_every_steps == 0:
                    LOG.info("step %d lr %.2e %s", step, opt.param_groups[0]["lr"],
                             {k: round(v, 4) for k, v in parts.items()})
                if tc.val_every_steps and step % tc.val_every_steps == 0:
                    validate()
                    checkpoint(last_path, {**best_metrics, "best_score": best_score}, with_optimizer=True)
            if world == 1 and out_of_budget():
                done = True
                break
        if not done:
            epoch += 1
        if rank == 0:
            if not tc.val_every_steps or done or epoch >= tc.epochs:  # step-based runs validate at the end only
                validate()
            checkpoint(last_path, {**best_metrics, "best_score": best_score}, with_optimizer=True)
    if rank == 0 and not (out_dir / "best.pt").is_file():
        checkpoint(out_dir / "best.pt", {**best_metrics, "best_score": best_score}, with_optimizer=False)
    seconds = time.monotonic() - started
    if rank == 0:
        LOG.info("training done: %d steps, %d epochs, %.1f s, best score %.4f", step, epoch, seconds, best_score)
    if world > 1:
        torch.distributed.barrier()
        torch.distributed.destroy_process_group()
    return TrainResult(best_score, best_metrics, step, epoch, seconds, out_dir)
