"""``crossmodal-bench --json OUT [--agents 1 8 32 64 128] [--samples 1 20] [--quick]``: speed of the node (issue 7).

Measures, on the machine it runs on:

- **cycle**: per-cycle latency (p50/p99/max, ms) split by stage for each predictor variant,
  agent count and sample count. Inputs are a synthetic recording's messages (rosbags objects,
  the same attribute-access path as rclpy messages), fed to ``PredictionEngine`` in log-time
  order, so windows are assembled by ``InputPipeline`` exactly as in the node. Clouds are
  densified to ``--cloud-points`` points (tiled with 5 cm jitter) and tracks replicated/jittered
  to the requested agent count. A cycle is everything the node does for one tracks message:
  decoding the messages that arrived since the previous cycle and the tracks, the engine
  cycle (health, branch, window, inputs, flow, network, post-processing) and the marker
  strips. Variants: ``lidar`` (shipped model, LiDAR branch), ``rgb`` (shipped model, RGB
  branch: LiDAR muted), ``fusion`` and ``single_modal`` (LiDAR branch), ``constant_velocity``.
- **dds** and **rss** (``crossmodal_ros.ros.bench_dds`` in a subprocess: only ``ros/`` imports
  rclpy): end-to-end latency over DDS between three processes and the node's RSS over a
  looping replay.
- **train**: training throughput (windows/s) of the compact config on a synthetic dataset.
- **failover** (``crossmodal_ros.ros.failover_bench`` in a subprocess, once per DDS setting):
  the real node under ``--failover-burners`` CPU burners with the LiDAR muted for 4 s: the
  branch sequence an outside subscriber saw, changes, the failover delay and the LiDAR's state at
  the mute (issue 15's load test, too slow for the default test suite).

Writes JSON (``cycle[variant]["<agents>"]["N=<n>"]``, ``dds``, ``rss_growth_pct``, ``train``,
``machine``), a Markdown table beside it (``.md``) and a PNG of latency vs agents (``.png``).
Weights do not change the cost: variants without a checkpoint are built with random weights.
A ``--bag`` whose topics have other names is read with ``--remap FROM:=TO`` (``core.remapping``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from crossmodal_ros.core.helper_thread import beside, helper_thread_enabled, set_helper_thread
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, DEFAULT_TOPICS, LIDAR, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.percentiles import latency_summary_ms
from crossmodal_ros.core.remapping import REMAP_HELP, node_topic, parse_input_remaps
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.offline.workloads import densify_cloud, replicate_tracks
from crossmodal_ros.sim.cached_recording import BENCH_SEED, CACHED_DURATION_S, cached_recording

REPO = Path(__file__).resolve().parents[2]
VARIANTS = ("lidar", "rgb", "fusion", "single_modal", "constant_velocity")
#: variant -> (train config for a random-weight model when no checkpoint is given, branch fed)
VARIANT_CONFIG = {
    "lidar": ("config/train/compact.yaml", "lidar"),
    "rgb": ("config/train/compact.yaml", "rgb"),
    "fusion": ("config/train/fusion.yaml", "lidar"),
    "single_modal": ("config/train/single_modal.yaml", "lidar"),
    "constant_velocity": (None, "lidar"),
}
STAGE_ORDER = ("decode", "health_branch", "window", "bev_static", "bev_flow", "frontal_static", "frontal_px",
               "frontal_flow", "network", "modes", "post", "markers", "predicted_objects", "overlay_off_cycle")


# ------------------------------------------------------------------ machine / stats
def machine_state() -> dict:
    """Load average and CPU count now (every figure is reported with it)."""
    la = os.getloadavg()
    return {"load_avg": [round(x, 2) for x in la], "cpus": os.cpu_count(), "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def machine_speed() -> dict:
    """Fixed workloads that date a figure's machine: ``python_loop_ms`` (one million integer
    additions in the interpreter, best of 3), ``matmul_gflops`` (256 x 256 float32 products on
    one torch thread, best of 3) and ``two_thread_scaling`` (how much sooner two threads finish two
    such runs of 20 products beside each other, on the cycle's helper thread, than one after the other,
    best of 3: 2.0 on two free cores, 1.0 when the second core adds nothing). The VM's speed drifts by 2-3x between hours
    (docs/performance.md, sessions 4-6); cycle figures are comparable only at a similar speed, and
    the helper thread (``cycle.helper_thread``) pays only where the second core adds something."""
    import timeit

    import torch

    loop_s = min(timeit.repeat("s = 0\nfor i in range(1_000_000): s += i", number=1, repeat=3))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        a = torch.randn(256, 256)
        mm_s = min(timeit.repeat(lambda: a @ a, number=50, repeat=3)) / 50

        def products() -> None:
            for _ in range(20):
                a @ a

        was_on = helper_thread_enabled()
        set_helper_thread(True)  # the node's own helper (core.helper_thread), off again after unless it was on
        try:
            beside(products, products)  # the helper's first run starts it
            in_order_s = min(timeit.repeat(lambda: (products(), products()), number=1, repeat=3))
            beside_s = min(timeit.repeat(lambda: beside(products, products), number=1, repeat=3))
        finally:
            set_helper_thread(was_on)
    finally:
        torch.set_num_threads(threads)
    return {"python_loop_ms": round(loop_s * 1e3, 1), "matmul_gflops": round(2 * 256**3 / mm_s / 1e9, 1),
            "two_thread_scaling": round(in_order_s / beside_s, 2)}


def percentiles(values) -> dict:
    """The project's latency summary (``core.percentiles``)."""
    return latency_summary_ms(values)


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def minor_faults() -> int:
    """Minor page faults of this process so far (memory mapped in on first touch)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def load_messages(bag: Path, seconds: float | None = None, remaps: dict[str, str] | None = None
                  ) -> list[tuple[str, object]]:
    """[(topic, message)] in log-time order (rosbags objects), topics named as the node reads them
    under ``remaps`` (``core.remapping``: node topic -> recording topic)."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([Path(bag)]) as reader:
        names = {c.topic: node_topic(remaps or {}, c.topic) for c in reader.connections}
        conns = [c for c in reader.connections if names[c.topic] is not None]
        t0 = reader.start_time
        for conn, t_ns, raw in reader.messages(connections=conns):
            if seconds is not None and (t_ns - t0) / NS_PER_S > seconds:
                break
            out.append((names[conn.topic], reader.deserialize(raw, conn.msgtype)))
    return out


def agents_per_message(messages, tracks_topic: str) -> float:
    counts = [len(m.markers) for t, m in messages if t == tracks_topic and len(m.markers)]
    return float(np.mean(counts)) if counts else 0.0


# ------------------------------------------------------------------ predictors
class TimedPredictor:
    """Wraps a predictor and adds ``predictor_total`` (ms of ``step``) to its stage times."""

    def __init__(self, inner):
        self.inner = inner

    def backend_name(self, branch: str) -> str:
        return self.inner.backend_name(branch)

    def step(self, window, branch):
        t0 = time.perf_counter()
        p = self.inner.step(window, branch)
        p.stage_ms = dict(p.stage_ms)
        p.stage_ms["predictor_total"] = (time.perf_counter() - t0) * 1e3
        return p


def random_checkpoint(config_path: str, out_dir: Path, inputs_cfg=None) -> Path:
    """A checkpoint of ``config_path``'s model with random weights (latency does not depend on them)."""
    import torch

    from crossmodal_ros.core.model_inputs import InputsConfig
    from crossmodal_ros.networks.registry import build_model, resolve_model_config
    from crossmodal_ros.inference.checkpoint import make_checkpoint, save_checkpoint
    from crossmodal_ros.training.config import load_experiment_config

    torch.manual_seed(0)
    inputs_cfg = inputs_cfg or InputsConfig()
    cfg = resolve_model_config(load_experiment_config(str(REPO / config_path)).model, inputs_cfg)
    model = build_model(cfg, inputs_cfg)
    path = out_dir / f"random_{Path(config_path).stem}.pt"
    save_checkpoint(path, make_checkpoint(model, cfg, inputs_cfg))
    return path


def shipped_checkpoint() -> Path | None:
    from crossmodal_ros.inference.predictor_loading import default_checkpoint

    return default_checkpoint()


def make_predictor(variant: str, checkpoints: dict[str, Path], num_samples: int, torchscript: bool = False):
    """(predictor, inputs config, model name); ``torchscript`` as the node's ``model.torchscript``."""
    from crossmodal_ros.core.model_inputs import InputsConfig
    from crossmodal_ros.core.predictor import ConstantVelocityPredictor

    if variant == "constant_velocity":
        return ConstantVelocityPredictor(), InputsConfig(), "constant_velocity"
    from crossmodal_ros.inference.learned_predictor import load_learned_predictor

    pred, name, inputs = load_learned_predictor(checkpoints[variant], num_samples, torchscript=torchscript)
    return pred, inputs, name


# ------------------------------------------------------------------ the cycle benchmark
def run_cycles(messages, variant: str, predictor, inputs_cfg, agents: int, cycles: int, warmup: int,
               max_modes: int = 6) -> dict:
    """Feed the messages to a fresh engine; time ``cycles`` cycles after ``warmup`` cycles."""
    from crossmodal_ros.core.engine import PredictionEngine
    from crossmodal_ros.core.markers import line_strips
    from crossmodal_ros.core.overlay import cycle_overlay, encode_jpeg
    from crossmodal_ros.core.predicted_objects import cycle_predicted_objects, predicted_objects_cdr

    config = NodeConfig()
    tp = DEFAULT_TOPICS
    inputs_cfg = dataclasses.replace(inputs_cfg, max_agents=max(inputs_cfg.max_agents, agents))
    engine = PredictionEngine(config, TimedPredictor(predictor), inputs_cfg)
    mute_lidar = variant == "rgb"
    handlers = {tp[LIDAR]: engine.on_cloud, tp[CAMERA]: engine.on_image, tp[CAMERA_INFO]: engine.on_camera_info,
                tp[SEMANTIC]: engine.on_semantic, tp[ODOMETRY]: engine.on_odometry}
    totals, stages_acc, agents_seen, branches, backends = [], {}, [], {}, {}
    decode_ms = 0.0
    done = 0
    cpu0 = None
    wall0 = None
    faults0 = 0
    for topic, msg in messages:
        if topic == tp[TRACKS]:
            t0 = time.perf_counter()
            result = engine.on_tracks(msg)
            t_tracks = (time.perf_counter() - t0) * 1e3
            if result is None:
                continue
            t1 = time.perf_counter()
            if result.predictions is not None:  # timed only: the node builds these markers every cycle
                line_strips(result.predictions, max_modes, 0.3)
            markers_ms = (time.perf_counter() - t1) * 1e3
            objects_ms = overlay_ms = 0.0
            if result.predictions is not None:  # the node builds PredictedObjects in the cycle when enabled
                t2 = time.perf_counter()
                objects = cycle_predicted_objects(engine.pipeline, result.predictions)
                if objects is not None:
                    predicted_objects_cdr(objects)
                objects_ms = (time.perf_counter() - t2) * 1e3
                t3 = time.perf_counter()  # the overlay is drawn in its own timer: timed, not added to the cycle
                drawn = cycle_overlay(engine.pipeline, result.predictions)
                if drawn is not None:
                    encode_jpeg(drawn[2])
                overlay_ms = (time.perf_counter() - t3) * 1e3
            st = dict(result.stage_ms)
            pred_total = st.pop("predictor_total", 0.0)
            inner = sum(v for k, v in st.items() if k != "window")
            stage = {k: v for k, v in st.items()}
            stage["decode"] = decode_ms + max(t_tracks - result.latency_ms, 0.0)
            stage["post"] = max(pred_total - inner, 0.0)
            stage["health_branch"] = max(result.latency_ms - st.get("window", 0.0) - pred_total, 0.0)
            stage["markers"] = markers_ms
            stage["predicted_objects"] = objects_ms
            stage["overlay_off_cycle"] = overlay_ms
            decode_ms = 0.0
            done += 1
            if done == warmup:
                cpu0, wall0, faults0 = cpu_s(), time.perf_counter(), minor_faults()
            if done <= warmup or result.predictions is None:
                continue
            totals.append(stage["decode"] + result.latency_ms + markers_ms + objects_ms)
            for k, v in stage.items():
                stages_acc.setdefault(k, []).append(v)
            agents_seen.append(result.num_agents)
            branches[result.decision.branch] = branches.get(result.decision.branch, 0) + 1
            backends[result.backend] = backends.get(result.backend, 0) + 1
            if len(totals) >= cycles:
                break
            continue
        h = handlers.get(topic)
        if h is None or (mute_lidar and topic == tp[LIDAR]):
            continue
        t0 = time.perf_counter()
        h(msg)
        decode_ms += (time.perf_counter() - t0) * 1e3
    wall = (time.perf_counter() - wall0) if wall0 is not None else 0.0
    cpu = (cpu_s() - cpu0) if cpu0 is not None else 0.0
    faults = (minor_faults() - faults0) if cpu0 is not None else 0
    out = percentiles(totals)
    out["mean_ms"] = round(float(np.mean(totals)), 3) if totals else None
    out["stages"] = {k: latency_summary_ms(v)
                     for k, v in sorted(stages_acc.items(), key=lambda kv: STAGE_ORDER.index(kv[0])
                                        if kv[0] in STAGE_ORDER else 99)}
    out["agents_mean"] = round(float(np.mean(agents_seen)), 1) if agents_seen else 0.0
    out["branches"], out["backends"] = branches, backends
    out["cpu_ms_per_cycle"] = round(1e3 * cpu / max(len(totals), 1), 3)
    out["cpu_share"] = round(cpu / wall, 2) if wall > 0 else None
    out["page_faults_per_cycle"] = round(faults / max(len(totals), 1), 1)  # minor: memory mapped in again
    out["problems"] = sorted(engine.problems)
    return out


def cycle_benchmark(args, checkpoints: dict[str, Path], log) -> dict:
    import torch

    torch.set_num_threads(args.threads)
    base = load_messages(args.bag, args.seconds, args.remaps)
    tp_tracks, tp_lidar = DEFAULT_TOPICS[TRACKS], DEFAULT_TOPICS[LIDAR]
    log(f"recording {args.bag}: {len(base)} messages, {agents_per_message(base, tp_tracks):.1f} agents per tracks "
        f"message; clouds densified to {args.cloud_points} points")
    dense = []
    for i, (topic, msg) in enumerate(base):
        if topic == tp_lidar:
            msg = densify_cloud(msg, args.cloud_points, seed=i)
        dense.append((topic, msg))
    cloud_bytes = [len(m.data) for t, m in dense if t == tp_lidar]
    result: dict = {}
    for variant in args.variants:
        result[variant] = {}
        for k in args.agents:
            msgs = [(t, replicate_tracks(m, k) if t == tp_tracks else m) for t, m in dense]
            result[variant][str(k)] = {}
            for n in args.samples:
                if variant == "constant_velocity" and n != args.samples[0]:
                    # constant velocity has one mode whatever N is: same figures
                    result[variant][str(k)][f"N={n}"] = result[variant][str(k)][f"N={args.samples[0]}"]
                    continue
                predictor, inputs_cfg, name = make_predictor(variant, checkpoints, n, args.torchscript == "on")
                load0 = os.getloadavg()[0]
                r = run_cycles(msgs, variant, predictor, inputs_cfg, k, args.cycles, args.warmup)
                r["load_avg_1min"] = [round(load0, 2), round(os.getloadavg()[0], 2)]
                r["model"] = name
                result[variant][str(k)][f"N={n}"] = r
                log(f"{variant:17s} K={k:3d} N={n:2d}: p50 {r['p50_ms']} p99 {r['p99_ms']} max {r['max_ms']} ms "
                    f"(cpu {r['cpu_ms_per_cycle']} ms/cycle, {r['page_faults_per_cycle']} page faults/cycle, agents {r['agents_mean']}, {r['backends']}, "
                    f"load {r['load_avg_1min']})")
    return {"cycle": result, "cloud_bytes_mean": float(np.mean(cloud_bytes)) if cloud_bytes else 0.0}


# ------------------------------------------------------------------ training throughput
def usable_batch(batch: dict):
    """The tensors of a collated batch, or None when it has no past step or no valid future."""
    import torch

    batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
    if batch["past_valid"].shape[1] == 0 or not bool(batch["future_valid"].any()):
        return None
    return batch


def timed_training_steps(loader, step, steps: int, warmup: int = 2) -> tuple[int, int, float, float] | None:
    """Run ``warmup`` + ``steps`` calls of ``step(batch)`` over the usable batches of ``loader``
    (passed over again as needed) and time the last ``steps``: (windows, agents, wall s, CPU s).
    None when a whole pass over ``loader`` has no usable batch (nothing to time)."""
    if steps < 1:
        raise ValueError("steps must be >= 1")
    done, windows, agents = 0, 0, 0
    t_wall = t_cpu = 0.0
    while done < warmup + steps:
        used = 0
        for raw in loader:
            batch = usable_batch(raw)
            if batch is None:
                continue
            used += 1
            if done == warmup:
                t_wall, t_cpu = time.perf_counter(), cpu_s()
            step(batch)
            done += 1
            if done > warmup:
                windows += int(batch["past_valid"].shape[0])
                agents += int(batch["agent_mask"].sum()) if "agent_mask" in batch else 0
            if done >= warmup + steps:
                break
        if used == 0:
            return None
    return windows, agents, time.perf_counter() - t_wall, cpu_s() - t_cpu


def train_benchmark(args, log) -> dict:
    """Windows (and agents) per second of training steps (forward + backward + Adam) of the
    compact config on batches from a synthetic dataset, ``train.batch_size`` windows a batch."""
    import torch
    from torch.utils.data import DataLoader

    from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
    from crossmodal_ros.networks.registry import build_model, resolve_model_config
    from crossmodal_ros.tools.train import dataset_fields
    from crossmodal_ros.training.config import load_experiment_config
    from crossmodal_ros.training.loop import training_step
    from crossmodal_ros.training.losses import LossWeights

    torch.set_num_threads(args.threads)
    cfg = load_experiment_config(str(REPO / "config/train/compact.yaml"))
    data = Path(args.train_data)
    if not (data / "dataset.json").is_file():
        log(f"train: no dataset at {data}; skipped")
        return {"skipped": f"no dataset at {data}"}
    ds = TrajectoryDataset(data, fields=dataset_fields(cfg))
    inputs_cfg = ds.inputs_config
    model = build_model(resolve_model_config(cfg.model, inputs_cfg), inputs_cfg).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.train.lr)
    weights = LossWeights.from_config(cfg.train, diversity_on=model.spec.diversity)
    loader = DataLoader(ds, batch_size=cfg.train.batch_size, shuffle=True, collate_fn=collate_samples,
                        num_workers=0, generator=torch.Generator().manual_seed(0))
    load0 = os.getloadavg()[0]
    timed = timed_training_steps(
        loader, lambda batch: training_step(model, model.modalities, batch, opt, weights, cfg.train.grad_clip),
        args.train_steps)
    if timed is None:
        log(f"train: no batch of {data} has both past and future steps; skipped")
        return {"skipped": f"no usable batch in {data}"}
    windows, agents, wall, cpu = timed
    r = {"config": "config/train/compact.yaml", "dataset": str(data), "batch_size": cfg.train.batch_size,
         "train_samples": weights.samples, "threads": args.threads, "steps": args.train_steps,
         "windows_per_s": round(windows / wall, 2), "agents_per_s": round(agents / wall, 1),
         "s_per_step": round(wall / args.train_steps, 3), "cpu_s_per_step": round(cpu / args.train_steps, 3),
         "windows_per_cpu_s": round(windows / cpu, 2) if cpu > 0 else None,
         "load_avg_1min": [round(load0, 2), round(os.getloadavg()[0], 2)]}
    log(f"train: {r['windows_per_s']} windows/s ({r['agents_per_s']} agents/s), {r['s_per_step']} s/step, "
        f"{r['cpu_s_per_step']} CPU s/step, load {r['load_avg_1min']}")
    return r


# ------------------------------------------------------------------ DDS / RSS (subprocess)
def dds_benchmark(args, checkpoint: Path | None, out_json: Path, log) -> dict:
    """Runs ``python -m crossmodal_ros.ros.bench_dds`` (only ros/ imports rclpy)."""
    cmd = [sys.executable, "-m", "crossmodal_ros.ros.bench_dds", "--out", str(out_json),
           "--bag", str(args.bag), "--agents", str(args.dds_agents), "--seconds", str(args.dds_seconds),
           "--cloud-mb", str(args.dds_cloud_mb), "--rss-minutes", str(args.rss_minutes),
           "--rss-rate", str(args.rss_rate), "--threads", str(args.threads), "--helper-thread", args.helper_thread,
           "--torchscript", args.torchscript,
           *[f"--remap={spec}" for spec in args.remap]]
    if checkpoint is not None:
        cmd += ["--checkpoint", str(checkpoint)]
    if args.skip_rss:
        cmd += ["--skip-rss"]
    log("running: " + " ".join(cmd))
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(REPO / "config/fastdds_large_messages.xml"))
    timeout = 300 + 120 * args.dds_seconds / 10 + (0 if args.skip_rss else 60 * args.rss_minutes * 2 / args.rss_rate + 120)
    proc = subprocess.run(cmd, env=env, cwd=REPO, timeout=timeout, text=True, capture_output=True)
    sys.stderr.write(proc.stderr[-4000:])
    if proc.returncode != 0 or not out_json.is_file():
        log(f"bench_dds failed (exit {proc.returncode})")
        return {"error": f"bench_dds exit {proc.returncode}", "stderr_tail": proc.stderr[-2000:]}
    return json.loads(out_json.read_text())


# ------------------------------------------------------------------ failover under load (subprocess)
#: (node, replay) Fast DDS settings of the failover runs: a default-configured driver, and both profiled.
FAILOVER_SETTINGS = (("default", "default"), ("shipped", "shipped"))
FAILOVER_MUTE_S = (8.0, 12.0)


def failover_benchmark(args, checkpoint: Path | None, tmp: Path, log) -> dict:
    """Runs ``python -m crossmodal_ros.ros.failover_bench`` for each of ``FAILOVER_SETTINGS``."""
    from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS

    out: dict = {}
    for node_profile, replay_profile in FAILOVER_SETTINGS:
        name = f"node {node_profile} / replay {replay_profile}"
        path = tmp / f"failover_{node_profile}_{replay_profile}.json"
        cmd = [sys.executable, "-m", "crossmodal_ros.ros.failover_bench", "--bag", str(args.bag), "--burners",
               str(args.failover_burners), "--node-profile", node_profile, "--replay-profile", replay_profile,
               "--mute", f"{DEFAULT_TOPICS['lidar']}@{FAILOVER_MUTE_S[0]:g}-{FAILOVER_MUTE_S[1]:g}",
               "--domain-id", "93", "--out", str(path),
               "--param", f"cycle.helper_thread:={args.helper_thread == 'on'}",
               "--param", f"model.torchscript:={args.torchscript == 'on'}"]
        if checkpoint is not None:
            cmd += ["--param", f"model.checkpoint:={checkpoint}"]
        log("running: " + " ".join(cmd))
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        proc = subprocess.run(cmd, env=env, cwd=REPO, timeout=600, text=True, capture_output=True)
        if proc.returncode != 0 or not path.is_file():
            log(f"failover_bench failed (exit {proc.returncode})")
            out[name] = {"error": f"failover_bench exit {proc.returncode}", "stderr_tail": proc.stderr[-2000:]}
            continue
        r = json.loads(path.read_text())
        f = (r.get("failover") or [{}])[0]
        out[name] = {"branch_sequence": r["branch_sequence"], "changes_after_start": r["changes_after_start"],
                     "switch_stamps_s": r["switch_stamps_s"], "failover_delay_s": f.get("failover_delay_s"),
                     "lidar_state_at_mute": f.get("lidar_state_at_mute"), "back_after_end_s": f.get("back_after_end_s"),
                     "clouds_published": r["clouds_published"],
                     "clouds_accepted_by_node": r["node_lidar_status"].get("received"),
                     "burners": r["burners"], "load_avg_1min": r["load_avg_1min"]}
        log(f"failover, {name}: {r['branch_sequence']} ({r['changes_after_start']} changes; 2 = the mute only), "
            f"delay {f.get('failover_delay_s')} s with the LiDAR {f.get('lidar_state_at_mute')}")
    return out


# ------------------------------------------------------------------ outputs
def markdown(report: dict) -> str:
    lines = [f"# crossmodal-bench {report['machine']['time_utc']}", "",
             f"Machine: {report['machine']['cpus']} CPUs, {report['machine']['platform']}; torch threads "
             f"{report['settings']['threads']}, helper thread {report['settings'].get('helper_thread', 'off')}, "
             f"TorchScript {report['settings'].get('torchscript', 'off')}; load average at start "
             f"{report['machine']['load_avg']}, at end "
             f"{report['machine_end']['load_avg']}.", ""]
    speeds = [report[m].get("speed") for m in ("machine", "machine_end") if report[m].get("speed")]
    if speeds:
        lines += ["Machine speed at start / end (`tools.bench.machine_speed`): "
                  + " / ".join(f"{sp['python_loop_ms']} ms per million Python additions, {sp['matmul_gflops']} "
                               f"GFLOP/s matmul, {sp.get('two_thread_scaling', '?')}x from a second thread"
                               for sp in speeds) + ".", ""]
    cyc = report.get("cycle", {})
    if cyc:
        lines += ["## Cycle latency (ms): decode + engine cycle + markers", "",
                  "| variant | agents | N | p50 | p99 | max | CPU ms/cycle | page faults/cycle | load | top stages (p50 ms) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for variant, by_k in cyc.items():
            for k, by_n in by_k.items():
                for n, r in by_n.items():
                    top = sorted(r["stages"].items(), key=lambda kv: -kv[1]["p50_ms"])[:4]
                    tops = ", ".join(f"{s} {v['p50_ms']:.1f}" for s, v in top)
                    lines.append(f"| {variant} | {k} | {n[2:]} | {r['p50_ms']} | {r['p99_ms']} | {r['max_ms']} | "
                                 f"{r['cpu_ms_per_cycle']} | {r.get('page_faults_per_cycle', '')} | "
                                 f"{r['load_avg_1min'][0]}–{r['load_avg_1min'][1]} | {tops} |")
        lines.append("")
    d = report.get("dds")
    if d:
        lines += ["## End to end over DDS", "", "```", json.dumps({k: v for k, v in d.items() if k != "latencies_ms"},
                                                                   indent=1), "```", ""]
    if "rss_growth_pct" in report:
        lines += [f"RSS growth after warm-up: {report['rss_growth_pct']} %", ""]
    if report.get("failover"):
        lines += [f"## Failover under load (LiDAR muted {FAILOVER_MUTE_S[0]:g}-{FAILOVER_MUTE_S[1]:g} s)", "",
                  "| DDS | branches | changes (2 = the mute) | delay s | LiDAR at the mute | clouds accepted / sent | load |",
                  "|---|---|---|---|---|---|---|"]
        for name, r in report["failover"].items():
            if "error" in r:
                lines.append(f"| {name} | {r['error']} | | | | | |")
                continue
            lines.append(f"| {name} | {', '.join(r['branch_sequence'])} | {r['changes_after_start']} | "
                         f"{r['failover_delay_s']} | {r['lidar_state_at_mute']} | {r['clouds_accepted_by_node']} / "
                         f"{r['clouds_published']} | {r['load_avg_1min'][0]}–{r['load_avg_1min'][1]} |")
        lines.append("")
    if report.get("train"):
        lines += ["## Training throughput", "", "```", json.dumps(report["train"], indent=1), "```", ""]
    return "\n".join(lines)


def plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cyc = report.get("cycle", {})
    if not cyc:
        return
    ns = sorted({n for by_k in cyc.values() for by_n in by_k.values() for n in by_n}, key=lambda s: int(s[2:]))
    fig, axes = plt.subplots(1, len(ns), figsize=(5.5 * len(ns), 4), squeeze=False)
    for ax, n in zip(axes[0], ns):
        for variant, by_k in cyc.items():
            ks = sorted(int(k) for k in by_k if n in by_k[k])
            if not ks:
                continue
            p50 = [by_k[str(k)][n]["p50_ms"] for k in ks]
            p99 = [by_k[str(k)][n]["p99_ms"] for k in ks]
            line, = ax.plot(ks, p50, "o-", label=f"{variant} p50")
            ax.plot(ks, p99, "x--", color=line.get_color(), alpha=0.6, label=f"{variant} p99")
        ax.axhline(25, color="grey", lw=0.8, ls=":")
        ax.axhline(100, color="red", lw=0.8, ls=":")
        ax.set_xlabel("agents")
        ax.set_ylabel("cycle latency (ms)")
        ax.set_title(f"{n}, load {report['machine']['load_avg'][0]} on {report['machine']['cpus']} CPUs")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-bench", description=__doc__.splitlines()[0])
    p.add_argument("--json", type=Path, required=True, help="output JSON (Markdown .md and plot .png beside it)")
    p.add_argument("--agents", type=int, nargs="+", default=[1, 8, 32, 64, 128])
    p.add_argument("--samples", type=int, nargs="+", default=[1, 20])
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    p.add_argument("--bag", type=Path, default=None,
                   help=f"recording (default: the {CACHED_DURATION_S:g} s synthetic one of seed {BENCH_SEED}, "
                        "generated once into .cache/)")
    p.add_argument("--seconds", type=float, default=None, help="use only the first SECONDS of the recording")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO", help=REMAP_HELP)
    p.add_argument("--cycles", type=int, default=150, help="measured cycles per configuration")
    p.add_argument("--warmup", type=int, default=12,
                   help="cycles before measuring (the first 5 have no full window; 12 at 10 Hz outlast the 1 s "
                        "start-up grace of a muted input)")
    p.add_argument("--cloud-points", type=int, default=100_000, help="clouds densified to this many points")
    p.add_argument("--threads", type=int, default=1, help="torch intra-op threads (the node's cycle.torch_threads)")
    p.add_argument("--helper-thread", choices=["on", "off"], default="on" if NodeConfig().cycle.helper_thread else "off",
                   help="a cycle's independent parts beside each other (the node's cycle.helper_thread; default "
                        "as the node's)")
    p.add_argument("--torchscript", choices=["on", "off"], default="on" if NodeConfig().model.torchscript else "off",
                   help="the networks as TorchScript traces (the node's model.torchscript; default as the node's)")
    p.add_argument("--checkpoint", type=Path, default=None,
                   help="model for lidar/rgb (default: models/crossmodal_compact.pt, else random compact weights)")
    p.add_argument("--train-data", default=str(REPO / "datasets/synth/train"))
    p.add_argument("--train-steps", type=int, default=20, help="timed training steps (>= 1)")
    p.add_argument("--dds-agents", type=int, default=32)
    p.add_argument("--dds-seconds", type=float, default=30.0, help="recording seconds replayed for the DDS figures")
    p.add_argument("--dds-cloud-mb", type=float, default=1.2)
    p.add_argument("--rss-minutes", type=float, default=10.0, help="recording minutes of the looping replay for RSS")
    p.add_argument("--rss-rate", type=float, default=2.0, help="replay speed factor of the RSS run")
    p.add_argument("--failover-burners", type=int, default=2, help="CPU burners during the failover runs")
    p.add_argument("--skip", nargs="*", default=[], choices=["cycle", "dds", "rss", "train", "failover"])
    p.add_argument("--quick", action="store_true", help="tiny settings (smoke test): 1 and 8 agents, N=1 and 2, "
                   "10 cycles, no DDS/RSS/failover/training unless asked")
    return p


#: ``--quick`` settings, applied to the options not given on the command line.
QUICK_DEFAULTS = {
    "--agents": [1, 8], "--samples": [1, 2], "--cycles": 10, "--warmup": 12, "--seconds": 4.0,
    "--cloud-points": 30_000, "--skip": ["dds", "rss", "train", "failover"], "--train-steps": 2,
    "--dds-seconds": 5.0, "--rss-minutes": 0.5,
}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.quick:
        given = argv if argv is not None else sys.argv[1:]
        for flag, value in QUICK_DEFAULTS.items():
            if flag not in given:
                setattr(args, flag[2:].replace("-", "_"), value)
    args.skip_rss = "rss" in args.skip
    try:
        args.remaps = parse_input_remaps(args.remap)
    except ValueError as err:
        print(f"crossmodal-bench: error: {err}", file=sys.stderr)
        return 2
    if args.train_steps < 1 and "train" not in args.skip:
        print("crossmodal-bench: error: --train-steps must be >= 1 (use --skip train to leave training out)",
              file=sys.stderr)
        return 2

    def log(text: str) -> None:
        print(f"[crossmodal-bench {time.strftime('%H:%M:%S')} load {os.getloadavg()[0]:.2f}] {text}", flush=True)

    if args.bag is None:
        log(f"no --bag: the {CACHED_DURATION_S:g} s recording of seed {BENCH_SEED} in {REPO / '.cache'} "
            "(generated now if missing, a few minutes)")
        args.bag = cached_recording(REPO / ".cache", BENCH_SEED, CACHED_DURATION_S)[1]

    args.json.parent.mkdir(parents=True, exist_ok=True)
    speed = machine_speed()
    log(f"machine speed: {speed['python_loop_ms']} ms per million Python additions, "
        f"{speed['matmul_gflops']} GFLOP/s float32 matmul on one thread, "
        f"{speed['two_thread_scaling']}x as fast on two threads")
    report: dict = {"machine": {**machine_state(), "platform": platform.platform(), "speed": speed},
                    "settings": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items() if k != "json"}}
    with tempfile.TemporaryDirectory(prefix="crossmodal_bench_") as tmp:
        tmp = Path(tmp)
        shipped = args.checkpoint or shipped_checkpoint()
        checkpoints: dict[str, Path] = {}
        weights: dict[str, str] = {}
        for variant, (cfg_path, _) in VARIANT_CONFIG.items():
            node_needs_it = variant == "lidar" and not {"dds", "rss", "failover"} <= set(args.skip)
            if cfg_path is None or (variant not in args.variants and not node_needs_it):
                continue
            if variant in ("lidar", "rgb") and shipped is not None:
                checkpoints[variant], weights[variant] = shipped, str(shipped)
            else:
                checkpoints[variant] = random_checkpoint(cfg_path, tmp)
                weights[variant] = f"random weights of {cfg_path}"
        report["models"] = weights
        log(f"models: {weights}")
        if "cycle" not in args.skip:
            set_helper_thread(args.helper_thread == "on")  # process-wide: off again for what follows
            try:
                report.update(cycle_benchmark(args, checkpoints, log))
            finally:
                set_helper_thread(False)
        if "dds" not in args.skip or "rss" not in args.skip:
            d = dds_benchmark(args, checkpoints.get("lidar"), tmp / "dds.json", log)
            report["markers_message"] = d.get("markers_message")
            report["dds_recording"] = d.get("recording")
            if "dds" not in args.skip:
                report["dds"] = d.get("dds", d)
            if "rss" not in args.skip:
                report["rss"] = d.get("rss", d)
                report["rss_growth_pct"] = d.get("rss", {}).get("rss_growth_pct")
        if "failover" not in args.skip:
            report["failover"] = failover_benchmark(args, checkpoints.get("lidar"), tmp, log)
        if "train" not in args.skip:
            report["train"] = train_benchmark(args, log)
    report["machine_end"] = {**machine_state(), "speed": machine_speed()}
    args.json.write_text(json.dumps(report, indent=1))
    args.json.with_suffix(".md").write_text(markdown(report))
    try:
        plot(report, args.json.with_suffix(".png"))
    except ImportError as err:  # matplotlib missing: JSON and Markdown still written
        log(f"no plot: {err}")
    log(f"wrote {args.json}, {args.json.with_suffix('.md')}, {args.json.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
