"""Model forward latency on random inputs of the contract's shapes:
``python -m crossmodal_ros.tools.bench_model [--config config/train/compact.yaml] [--threads 2]``.

Times ``predict`` (one window) per branch for several agent counts and N, p50/p95 over
``--reps`` runs after warm-up. Random weights and inputs: the cost does not depend on them.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.networks.registry import build_model
from crossmodal_ros.training.config import load_experiment_config
from crossmodal_ros.training.synthetic_batch import synthetic_batch


def time_predict(model, inputs_cfg: InputsConfig, modality: str, agents: int, samples: int, reps: int
                 ) -> tuple[float, float]:
    """(p50, p95) milliseconds of ``model.predict`` for one window."""
    batch = synthetic_batch(inputs_cfg, batch_size=1, num_agents=agents, modalities=(modality,), with_targets=False,
                            with_rasters=model.spec.use_env, bev_channels=model.cfg.bev_static_channels,
                            frontal_channels=model.cfg.frontal_static_channels)
    for _ in range(5):
        model.predict(batch, modality, samples)
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        model.predict(batch, modality, samples)
        times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    return statistics.median(times), times[max(int(0.95 * len(times)) - 1, 0)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/train/compact.yaml")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--agents", type=int, nargs="+", default=[8, 32, 64])
    parser.add_argument("--samples", type=int, nargs="+", default=[1, 20])
    parser.add_argument("--reps", type=int, default=50)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    inputs_cfg = InputsConfig()
    model = build_model(load_experiment_config(args.config).model, inputs_cfg).eval()
    print(f"{args.config}: {sum(p.numel() for p in model.parameters()) / 1e6:.2f} M parameters, {args.threads} threads")
    for modality in model.modalities:
        for k in args.agents:
            for n in args.samples:
                p50, p95 = time_predict(model, inputs_cfg, modality, k, n, args.reps)
                print(f"{modality:8s} K={k:3d} N={n:2d}: p50 {p50:7.2f} ms  p95 {p95:7.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
