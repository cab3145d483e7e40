"""Datasets generated straight from the simulator, without intermediate bags.

``generate_split`` runs one scenario per seed (in parallel processes) and writes its samples
with the code that ``data.dataset.extract_bag`` uses on a bag: the simulator's rosbags message
objects (``sim.recording.frame_messages``) go through the same readers
(``data.bag_reading.read_messages`` -> ``core.readers``), in the order a bag replay yields
them, into the same ``iter_windows`` (``InputPipeline`` window assembly) and
``extract_windows`` (targets from the ground truth, ``build_model_inputs`` rasterisation,
shards). The only difference: sensors are rendered only on the frames a window uses (the first
observed step of each window: see ``sensor_frames``), unless ``keep_bag`` asks for the full
bag. A sample is byte-identical to the one extracted from the same seed's bag
(``test/sim/test_generation.py``).

Dataset directory (``data.dataset`` layout plus sidecars)::

    dataset.json                    as ``build_dataset`` writes it, plus ``generation``
                                    (split, seeds, sim version, duration, inputs config)
    shards/<name>-<nnnn>.npz        samples; ``name`` = ``seed<seed>``
    parts/<name>.json               one per finished recording (written last, atomically)
    recordings/<name>/              ground_truth.npz, extrinsics.yaml, scenario.json,
                                    lane_graph.json (and bag/ with ``keep_bag``)

Resuming: a recording whose part file exists is skipped.
"""

from __future__ import annotations

import dataclasses
import logging
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crossmodal_ros.core.config_loading import config_from_dict, config_to_dict
from crossmodal_ros.core.flow import flow_method_label
from crossmodal_ros.core.inputs import MODALITIES
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.data.bag_reading import ReadStats, read_messages
from crossmodal_ros.data.dataset import (
    ExtractionStats,
    WindowSchedule,
    extract_windows,
    iter_windows,
    write_dataset_json,
)
from crossmodal_ros.data.ground_truth import GroundTruth
from crossmodal_ros.sim.tracker import TrackerConfig
from crossmodal_ros.sim.recording import (
    FRAME_DT_S,
    SIM_VERSION,
    TOPIC_TRACKS,
    BagSink,
    GroundTruthLog,
    Scenario,
    frame_messages,
    tracks_message,
    write_sidecars,
)

LOG = logging.getLogger(__name__)

#: First seed of each split of the v2 corpus (disjoint from the 0 / 1 000 000 / 2 000 000 suites,
#: the demo's 9 000 007 and the test seeds used so far).
CORPUS_SEED_BASE = {"train": 3_000_000, "val": 4_000_000, "test": 5_000_000}


@dataclass(frozen=True)
class GenerationConfig:
    """What one generated recording is: simulator arguments and dataset extraction settings."""

    duration_s: float = 60.0
    layout: str | None = None
    num_agents: int | None = None
    beams: int = 32
    camera: bool = True
    stride_s: float = 0.4
    shard_size: int = 256
    keep_bag: bool = False
    #: per-agent tracker noise multiplier range (``TrackerConfig.noise_scale_range``; 1, 1: corpus v2)
    tracker_noise_scale: tuple[float, float] = (1.0, 1.0)
    #: the parked cars are tracked agents too (``Scenario(parked_agents=True)``; False: corpora v2, v3)
    parked_agents: bool = False
    #: the parked cars stand in a parking lane at the kerb (``Scenario(kerb_parking=True)``;
    #: False: on the verge beyond the sidewalk, corpora v2-v4)
    kerb_parking: bool = False


def recording_name(seed: int) -> str:
    return f"seed{int(seed)}"


def sensor_frames(frames: list, config: InputsConfig, stride_s: float) -> set[int]:
    """Frames whose sensors some window uses: the first observed step of every window the
    ``WindowSchedule`` takes (``build_model_inputs`` rasterises the step-0 sweep and image; a
    step-0 frame is always rendered here, so the fallback to a later step never happens)."""
    schedule = WindowSchedule(config, stride_s)
    span_ns = schedule.span_ns
    need = set()
    by_stamp = {fs.stamp_ns: fs.frame for fs in frames}
    tracks_only = ((TOPIC_TRACKS, tracks_message(fs)) for fs in frames)
    for _, tracks in read_messages(tracks_only):
        if schedule.fed(tracks) and schedule.due(tracks.stamp_ns):
            f = by_stamp.get(tracks.stamp_ns - span_ns)
            if f is not None:
                need.add(f)
    return need


def generate_recording_samples(seed: int, out_dir: str | Path, gen: GenerationConfig = GenerationConfig(),
                               config: InputsConfig | None = None, modalities=MODALITIES) -> dict:
    """Simulate ``seed`` and write its samples, part file and sidecars into ``out_dir``.
    Returns the part's stats with timings (``cpu_s``, ``wall_s``)."""
    config = config or InputsConfig()
    out_dir = Path(out_dir)
    name = recording_name(seed)
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    tracker = TrackerConfig(noise_scale_range=tuple(float(v) for v in gen.tracker_noise_scale))
    sc = Scenario(seed, layout=gen.layout, num_agents=gen.num_agents, beams=gen.beams, camera=gen.camera,
                  tracker=tracker, parked_agents=gen.parked_agents, kerb_parking=gen.kerb_parking)
    n_frames = max(1, int(round(gen.duration_s / FRAME_DT_S)))
    frames = []  # pass 1: traffic and tracker only (cheap); the sensors need to know which frames
    log = GroundTruthLog()
    for _ in range(n_frames):
        fs = sc.observe()
        frames.append(fs)
        log.add(fs)
        sc.advance()
    gt_arrays = log.arrays()
    rec_dir = out_dir / "recordings" / name
    if rec_dir.exists():
        shutil.rmtree(rec_dir)
    paths = write_sidecars(rec_dir, sc, gt_arrays, gen.duration_s, n_frames, {"generated": True})
    render = set(range(n_frames)) if gen.keep_bag else sensor_frames(frames, config, gen.stride_s)
    sink = BagSink(paths.bag_path, "mcap", gen.camera) if gen.keep_bag else None

    def messages():
        for fs in frames:  # pass 2: sensors where needed, messages in bag write order
            if fs.frame in render:
                sc.render(fs)
            items = frame_messages(sc, fs)
            if sink is not None:
                sink.write(fs.stamp_ns, items)
            fs.sensors = {}  # free the sweep and images
            yield from items

    T_ego_from_lidar = np.asarray(sc.rig.T_ego_from_lidar, dtype=np.float64)
    T_ego_from_camera = np.asarray(sc.rig.T_ego_from_camera, dtype=np.float64)
    read_stats = ReadStats()
    try:
        windows = iter_windows(read_messages(messages(), stats=read_stats), config, T_ego_from_lidar,
                               T_ego_from_camera, gen.stride_s)
        recording = {"seed": int(seed), "sim_version": SIM_VERSION, "duration_s": float(gen.duration_s),
                     "layout": sc.layout, "agent_counts": sc.counts, "rendered_frames": len(render),
                     "frames": n_frames, "dir": str(rec_dir.relative_to(out_dir))}
        stats = ExtractionStats(bag=name)
        stats = extract_windows(windows, GroundTruth(gt_arrays), out_dir, name, config, modalities, gen.shard_size,
                                stats, read_stats, part_extra={"recording": recording})
    finally:
        if sink is not None:
            sink.close()
    out = stats.to_dict()
    out.update(cpu_s=time.process_time() - t_cpu, wall_s=time.perf_counter() - t_wall)
    return out


def _job(args) -> dict:
    seed, out_dir, gen_dict, config_dict, modalities = args
    gen = GenerationConfig(**gen_dict)
    config = config_from_dict(InputsConfig, config_dict)
    return generate_recording_samples(seed, out_dir, gen, config, tuple(modalities))


def generate_split(split: str, seeds: list[int], out_dir: str | Path, gen: GenerationConfig = GenerationConfig(),
                   config: InputsConfig | None = None, modalities=MODALITIES, workers: int = 2,
                   progress: bool = True) -> dict:
    """Generate one recording per seed into ``out_dir`` (``workers`` processes), skipping seeds
    whose part file exists, and (re)write ``dataset.json`` after every finished recording.
    Returns the dataset description."""
    import multiprocessing as mp

    config = config or InputsConfig()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    label = flow_method_label(config.flow_method)  # fail early if the method is unavailable
    generation = {"split": split, "sim_version": SIM_VERSION, "seeds": [int(s) for s in seeds],
                  "duration_s": gen.duration_s, "config": dataclasses.asdict(gen),
                  "inputs_config": config_to_dict(config)}

    _check_resumable(out_dir, generation)

    def write_json():
        return write_dataset_json(out_dir, config, label, modalities, gen.stride_s, {"generation": generation})

    todo = [s for s in seeds if not (out_dir / "parts" / f"{recording_name(s)}.json").exists()]
    LOG.info("%s: %d of %d recordings to generate", split, len(todo), len(seeds))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), desc=f"generate {split}", unit="rec",
                   smoothing=0.0)
    jobs = [(s, str(out_dir), dataclasses.asdict(gen), config_to_dict(config), list(modalities)) for s in todo]
    samples = cpu = sim_s = 0.0

    def done(res):
        nonlocal samples, cpu, sim_s
        samples += res["samples_written"]
        cpu += res["cpu_s"]
        sim_s += gen.duration_s
        write_json()
        if bar is not None:
            bar.update(1)
            bar.set_postfix(samples=int(samples), sim_s_per_cpu_s=f"{sim_s / max(cpu, 1e-9):.2f}")

    workers = max(1, min(workers, len(todo) or 1))
    if workers == 1:
        for job in jobs:
            done(_job(job))
    elif jobs:
        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, maxtasksperchild=8) as pool:
            for res in pool.imap_unordered(_job, jobs):
                done(res)
    if bar is not None:
        bar.close()
    return write_json()


def _check_resumable(out_dir: Path, generation: dict) -> None:
    """Refuse to resume a dataset generated with other settings (the parts would mix)."""
    desc_path = out_dir / "dataset.json"
    if not desc_path.exists():
        return
    import json
    old = json.loads(desc_path.read_text()).get("generation")
    if old is None:
        raise ValueError(f"{out_dir} holds a dataset that was not generated; choose another --out")
    if isinstance(old.get("config"), dict):
        # a setting added after the split was generated has a default that generates as before
        defaults = json.loads(json.dumps(dataclasses.asdict(GenerationConfig())))
        old["config"] = {**{k: v for k, v in defaults.items() if k not in old["config"]}, **old["config"]}
    for key in ("split", "sim_version", "config", "inputs_config"):
        if old.get(key) != json.loads(json.dumps(generation[key])):  # tuples read back as lists
            raise ValueError(f"{out_dir} was generated with another {key} ({old.get(key)} != {generation[key]}); "
                             "resume with the same settings or choose another --out")


def split_seeds(split: str, recordings: int, seed_base: int | None = None) -> list[int]:
    """Seeds of ``recordings`` recordings of ``split`` (``CORPUS_SEED_BASE`` unless ``seed_base``)."""
    base = CORPUS_SEED_BASE[split] if seed_base is None else int(seed_base)
    return [base + i for i in range(int(recordings))]
