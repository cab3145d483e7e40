"""What the session-23 measurement scripts share (imported from beside them; run from the repository root).

- ``bench_messages``: the bench recording as ``crossmodal-bench`` feeds it (32 agents, 100 000-point sweeps).
- ``shipped_predictor``: the shipped model with N = 20, TorchScript on, helper thread on, one torch thread.
- ``session22_module``: a module as it was at 9a72054 (session 22's end), loaded from git.
- ``alternate``: whole cycles (engine cycle + markers + PredictedObjects, without the intake) with the modes
  taking turns cycle by cycle, in one process, so that the machine's drift falls on every mode alike.
- ``same_predictions``: whether the modes predict the same, one pass of each from the same latent draws.
"""
import dataclasses
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from crossmodal_ros.core import helper_thread
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, LIDAR, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.markers import line_strips
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.predicted_objects import cycle_predicted_objects, predicted_objects_cdr
from crossmodal_ros.tools import bench

SESSION_22 = "9a72054"
AGENTS = 32
WARMUP_CYCLES = 12


def bench_messages(agents: int = AGENTS, cloud_points: int = 100_000) -> list:
    """[(topic, message)] of the bench recording (generated into .cache/ if missing), clouds densified and
    tracks replicated as ``crossmodal-bench --agents 32`` does."""
    base = bench.load_messages(bench.cached_recording(bench.REPO / ".cache", bench.BENCH_SEED,
                                                      bench.CACHED_DURATION_S)[1])
    tp = bench.DEFAULT_TOPICS
    dense = [(t, bench.densify_cloud(m, cloud_points, seed=i) if t == tp[LIDAR] else m) for i, (t, m) in enumerate(base)]
    return [(t, bench.replicate_tracks(m, agents) if t == tp[TRACKS] else m) for t, m in dense]


def shipped_predictor(num_samples: int = 20, agents: int = AGENTS):
    """(predictor, inputs config): the shipped checkpoint as the node runs it."""
    torch.set_num_threads(1)
    helper_thread.set_helper_thread(True)
    pred, inputs, _ = bench.make_predictor("lidar", {"lidar": Path("models/crossmodal_tracks_cam_v5.pt")}, num_samples,
                                           True)
    return pred, dataclasses.replace(inputs, max_agents=max(inputs.max_agents, agents))


def session22_module(path: str, rev: str = SESSION_22):
    """The module at ``path`` (e.g. "crossmodal_ros/core/predicted_objects.py") as of session 22's end
    (or of git revision ``rev``)."""
    source = subprocess.run(["git", "show", f"{rev}:{path}"], capture_output=True, text=True, check=True).stdout
    name = Path(path).stem + "_" + ("s22" if rev == SESSION_22 else rev)
    file = Path(tempfile.mkdtemp()) / f"{name}.py"
    file.write_text(source)
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def publish_shipped(engine, result) -> None:
    """What the node builds after each cycle: the markers' line strips and the PredictedObjects bytes."""
    line_strips(result.predictions, 6, 0.3)
    objects = cycle_predicted_objects(engine.pipeline, result.predictions)
    if objects is not None:
        predicted_objects_cdr(objects)


def alternate(pred, inputs, messages, modes, use_mode, passes: int = 3, publish=None) -> dict:
    """{mode: [ms per cycle]}: ``passes`` passes over ``messages``, cycle n run under ``modes[n % len(modes)]``
    (``use_mode(mode)`` is called before it); ``publish(engine, result, mode)`` builds the outputs (default:
    :func:`publish_shipped`). The first ``WARMUP_CYCLES`` cycles of each pass are not counted."""
    tp = bench.DEFAULT_TOPICS
    times = {mode: [] for mode in modes}
    for _ in range(passes):
        engine = PredictionEngine(NodeConfig(), pred, inputs)
        handlers = {tp[LIDAR]: engine.on_cloud, tp[CAMERA]: engine.on_image, tp[CAMERA_INFO]: engine.on_camera_info,
                    tp[SEMANTIC]: engine.on_semantic, tp[ODOMETRY]: engine.on_odometry}
        n = 0
        for topic, msg in messages:
            if topic != tp[TRACKS]:
                handler = handlers.get(topic)
                if handler:
                    handler(msg)
                continue
            mode = modes[n % len(modes)]
            use_mode(mode)
            t0 = time.perf_counter()
            result = engine.on_tracks(msg)
            if result is None or result.predictions is None:
                continue
            if publish is None:
                publish_shipped(engine, result)
            else:
                publish(engine, result, mode)
            ms = (time.perf_counter() - t0) * 1e3
            n += 1
            if n > WARMUP_CYCLES:
                times[mode].append(ms)
    return times


def same_predictions(pred, inputs, messages, modes, use_mode) -> tuple[int, bool]:
    """(cycles, whether every mode's predictions, top paths and samples, equal the first mode's on
    every cycle): one pass over ``messages`` per mode, each from the same latent draws, so that the
    modes predict the same cycles."""
    outputs = {mode: [] for mode in modes}

    def keep(engine, result, mode):
        outputs[mode].append((result.predictions.trajectories, result.predictions.samples))

    start = pred.generator.get_state()
    for mode in modes:
        pred.generator.set_state(start)
        alternate(pred, inputs, messages, [mode], use_mode, passes=1, publish=keep)
    first, *others = outputs.values()
    same = all(len(other) == len(first) and all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
                                                for a, b in zip(first, other)) for other in others)
    return len(first), same


def summary(label: str, ms: list) -> str:
    """One line: cycles, p50, mean, p90 and p99 in ms."""
    v = np.asarray(ms)
    return (f"{label}: {len(v)} cycles, p50 {np.median(v):.2f} mean {v.mean():.2f} p90 {np.percentile(v, 90):.2f} "
            f"p99 {np.percentile(v, 99):.2f} ms")


def passes_argument(default: int = 3) -> int:
    """The scripts' one argument: passes over the recording."""
    return int(sys.argv[1]) if len(sys.argv) > 1 else default
