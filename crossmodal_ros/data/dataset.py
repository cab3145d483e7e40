"""Training datasets extracted from recordings, on disk as shards, and a torch ``Dataset``.

Extraction (``extract_bag``) replays a bag through the same ``InputPipeline`` and
``build_model_inputs`` the live node uses (messages in log order; a window at a tracks
message's stamp every ``stride_s``), adds ground-truth targets, and writes samples.

On-disk layout of a dataset directory::

    dataset.json              config (InputsConfig), flow method, modalities, encoding,
                              per-bag counts, totals and the sample index
    shards/<bag>-<nnnn>.npz   zip (deflate) of .npy members "<sample>/<field>.npy",
                              ``shard_size`` samples per shard, written incrementally

Encoding (``FIELD_ENCODING``): ``bev_static`` and ``frontal_static`` as uint8 (value x 255;
lossless — BEV heights are quantised to 1/255 and labels/images are 0/1 or uint8/255 by
construction), flows as float16 (zero outside boxes, so deflate shrinks them), trajectories
float32, masks bool, ids int64. Extra per-sample fields beside ``ModelInputs``:
``frontal_future_in_front`` (K, T_pred) bool (the pixel target is meaningful),
``gt_agent_ids`` (K,), ``stamp_ns`` ().
"""

from __future__ import annotations

import dataclasses
import io
import json
import logging
import os
import zipfile
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from crossmodal_ros.core.config_loading import config_from_dict, config_to_dict
from crossmodal_ros.core.flow import flow_method_label
from crossmodal_ros.core.inputs import MODALITIES, build_model_inputs, fill_targets, frontal_future_px
from crossmodal_ros.core.model_inputs import InputsConfig, ModelInputs
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.windows import InputPipeline
from crossmodal_ros.data.bag_reading import ReadStats, feed, read_bag
from crossmodal_ros.data.ground_truth import GroundTruth, future_targets

LOG = logging.getLogger(__name__)
FORMAT_VERSION = 1
DATASET_JSON = "dataset.json"

#: field -> (storage dtype, scale): stored = round(value * scale) when scale, else astype.
FIELD_ENCODING: dict[str, tuple[str, float | None]] = {
    "bev_static": ("uint8", 255.0),
    "frontal_static": ("uint8", 255.0),
    "bev_flow": ("float16", None),
    "frontal_flow": ("float16", None),
    "bev_past_m": ("float32", None),
    "frontal_past_px": ("float32", None),
    "bev_future_m": ("float32", None),
    "frontal_future_px": ("float32", None),
    "past_valid": ("bool", None),
    "frontal_valid": ("bool", None),
    "future_valid": ("bool", None),
    "frontal_future_in_front": ("bool", None),
    "class_ids": ("int64", None),
    "track_ids": ("int64", None),
    "gt_agent_ids": ("int64", None),
    "neighbor_idx": ("int64", None),
    "stamp_ns": ("int64", None),
}
#: Fields with one row per agent (padded across a batch by ``collate_samples``).
AGENT_FIELDS = ("bev_past_m", "frontal_past_px", "bev_future_m", "frontal_future_px", "past_valid",
                "frontal_valid", "future_valid", "frontal_future_in_front", "class_ids", "track_ids",
                "gt_agent_ids", "neighbor_idx")


def encode_field(name: str, value: np.ndarray) -> np.ndarray:
    dtype, scale = FIELD_ENCODING[name]
    arr = np.asarray(value)
    if scale is not None:
        return np.round(arr.astype(np.float32) * np.float32(scale)).clip(0, 255).astype(dtype)
    return arr.astype(dtype)


def decode_field(name: str, stored: np.ndarray) -> np.ndarray:
    dtype, scale = FIELD_ENCODING[name]
    if scale is not None:
        return stored.astype(np.float32) / np.float32(scale)
    if stored.dtype == np.float16:
        return stored.astype(np.float32)
    return stored


# ---------------------------------------------------------------------------------- writing
class ShardWriter:
    """Appends samples to ``<dir>/<prefix>-<nnnn>.npz`` shards of ``shard_size`` samples."""

    def __init__(self, shard_dir: Path, prefix: str, shard_size: int = 256, compresslevel: int = 6):
        self.dir = Path(shard_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.prefix, self.shard_size, self.compresslevel = prefix, shard_size, compresslevel
        self._zip: zipfile.ZipFile | None = None
        self._count_in_shard = 0
        self._shard_no = -1
        self.bytes_written = 0

    @property
    def shard_name(self) -> str:
        return f"{self.prefix}-{self._shard_no:04d}.npz"

    def write(self, arrays: dict[str, np.ndarray]) -> tuple[str, str]:
        """Store one sample; returns (shard file name, sample key)."""
        if self._zip is None or self._count_in_shard >= self.shard_size:
            self.close()
            self._shard_no += 1
            self._zip = zipfile.ZipFile(self.dir / self.shard_name, "w", compression=zipfile.ZIP_DEFLATED,
                                        compresslevel=self.compresslevel, allowZip64=True)
            self._count_in_shard = 0
        key = f"{self._count_in_shard:05d}"
        for name, value in arrays.items():
            buf = io.BytesIO()
            value = np.asarray(value)
            if not value.flags.c_contiguous:
                value = np.ascontiguousarray(value)
            np.lib.format.write_array(buf, value, allow_pickle=False)
            self._zip.writestr(f"{key}/{name}.npy", buf.getvalue())
        self._count_in_shard += 1
        return self.shard_name, key

    def close(self) -> None:
        if self._zip is not None:
            self._zip.close()
            self.bytes_written += (self.dir / self.shard_name).stat().st_size
            self._zip = None


def sample_arrays(inputs: ModelInputs, extras: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Encoded arrays of one sample (ModelInputs fields + extras)."""
    out = {}
    for name, value in {**inputs.as_dict(), **extras}.items():
        out[name] = encode_field(name, value)
    return out


def load_extrinsics(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(T_ego_from_lidar, T_ego_from_camera_optical) 4x4 from a recording's ``extrinsics.yaml``."""
    with open(path) as fh:
        data = yaml.safe_load(fh)
    return (np.asarray(data["lidar"]["T_ego_from_lidar"], dtype=np.float64),
            np.asarray(data["camera_front"]["T_ego_from_camera_optical"], dtype=np.float64))


def find_sidecar(bag_path: str | Path, name: str) -> Path | None:
    """``name`` inside the bag directory or beside it."""
    bag = Path(bag_path)
    for cand in (bag / name, bag.parent / name, bag.with_suffix("").parent / name):
        if cand.is_file():
            return cand
    return None


@dataclass
class ExtractionStats:
    """What ``extract_bag`` did with one bag."""

    bag: str
    tracks_messages: int = 0
    windows_considered: int = 0
    samples_written: int = 0
    skipped: Counter = field(default_factory=Counter)  # reason -> windows
    agents_written: int = 0
    agents_incomplete_future: int = 0
    agents_unassociated: int = 0
    bytes_written: int = 0
    read_errors: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["skipped"] = dict(self.skipped)
        return d


class WindowSchedule:
    """Which tracks stamps get a window: the first tracks message whose stamp is a full observed
    span (T_obs - 1) x dt after the first tracks message (again after a bag loop/clock reset),
    then tracks messages at least ``stride_s`` after the last one taken (20 ms slack)."""

    def __init__(self, config: InputsConfig, stride_s: float = 0.4):
        self.span_ns = int(round((config.observed_steps - 1) * config.dt_s * NS_PER_S))
        self.stride_ns = int(round(stride_s * NS_PER_S))
        self.slack_ns = int(0.02 * NS_PER_S)
        self._first_ns: int | None = None
        self._next_ns: int | None = None

    @staticmethod
    def fed(tracks) -> bool:
        """Whether a tracks message is fed at all (empty ones without a stamp carry nothing and
        would look like a clock jump)."""
        return not (tracks.stamp_ns == 0 and tracks.num_objects == 0)

    def due(self, stamp_ns: int) -> bool:
        """Feed the next (fed) tracks stamp; True when a window is taken at it."""
        if self._first_ns is None or stamp_ns < self._first_ns:  # first message, or loop / clock reset
            self._first_ns, self._next_ns = stamp_ns, stamp_ns + self.span_ns
        if stamp_ns < self._next_ns - self.slack_ns:
            return False
        self._next_ns = stamp_ns + self.stride_ns
        return True


def iter_windows(messages, config: InputsConfig, T_ego_from_lidar: np.ndarray, T_ego_from_camera: np.ndarray,
                 stride_s: float = 0.4):
    """Feed ``(kind, core_object)`` items (``read_bag`` / ``read_messages``) in order to an
    ``InputPipeline``; yield ``(stamp_ns, window_or_None, reason)`` at the tracks stamps the
    ``WindowSchedule`` takes. ``reason`` names why a window is unusable (``no_window``,
    ``no_odometry``) or is ``""``."""
    pipe = InputPipeline(config, T_ego_from_lidar, T_ego_from_camera)
    schedule = WindowSchedule(config, stride_s)
    for kind, obj in messages:
        if kind == "tracks" and not schedule.fed(obj):
            continue
        feed(pipe, kind, obj)
        if kind != "tracks" or not schedule.due(obj.stamp_ns):
            continue
        stamp = obj.stamp_ns
        before = pipe.counters.windows_without_odometry
        window = pipe.window(stamp)
        if window is None:
            yield stamp, None, "no_window"
        elif pipe.counters.windows_without_odometry != before:
            yield stamp, None, "no_odometry"
        else:
            yield stamp, window, ""


def iter_bag_windows(bag_path: str | Path, config: InputsConfig, T_ego_from_lidar: np.ndarray,
                     T_ego_from_camera: np.ndarray, stride_s: float = 0.4, remaps: dict[str, str] | None = None,
                     read_stats: ReadStats | None = None):
    """``iter_windows`` over a bag's messages (see ``WindowSchedule`` for which stamps); ``remaps``:
    ``core.remapping`` rules (node topic -> the recording's topic)."""
    yield from iter_windows(read_bag(bag_path, remaps, stats=read_stats), config, T_ego_from_lidar,
                            T_ego_from_camera, stride_s)


def recording_name(bag_path: str | Path) -> str:
    """Name of a recording's samples (shard prefix, part file, ``bag`` in the index)."""
    bag_path = Path(bag_path)
    name = bag_path.name if bag_path.is_dir() else bag_path.stem
    if name in ("bag", "recording"):
        name = bag_path.parent.name + "_" + name
    return name


def write_json_atomic(path: Path, data, **kwargs) -> None:
    """Write JSON to ``path`` through a temporary file and a rename (readers never see half a file)."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with open(tmp, "w") as fh:
        json.dump(data, fh, **kwargs)
    os.replace(tmp, path)


def extract_windows(windows, gt: GroundTruth, out_dir: str | Path, name: str, config: InputsConfig,
                    modalities=MODALITIES, shard_size: int = 256, stats: ExtractionStats | None = None,
                    read_stats: ReadStats | None = None, progress_position: int | None = None,
                    part_extra: dict | None = None) -> ExtractionStats:
    """Write the samples of ``windows`` (``iter_windows`` items) with targets from ``gt`` into
    ``<out_dir>/shards/<name>-<nnnn>.npz`` and then ``<out_dir>/parts/<name>.json`` (stats, sample
    index and ``part_extra``; written atomically, so a part file means a finished recording).

    A window is written when at least one of its agents has a complete future; agents with an
    incomplete future stay in the sample (as context) with ``future_valid`` False where missing.
    """
    out_dir = Path(out_dir)
    stats = stats or ExtractionStats(bag=name)
    writer = ShardWriter(out_dir / "shards", name, shard_size)
    index = []
    bar = None
    if progress_position is not None:
        from tqdm import tqdm
        bar = tqdm(desc=name[:24], unit="win", position=progress_position, leave=False)
    try:
        for stamp, window, reason in windows:
            stats.windows_considered += 1
            if bar is not None:
                bar.update(1)
            if window is None:
                stats.skipped[reason] += 1
                continue
            if window.agents.num_agents == 0:
                stats.skipped["no_agents"] += 1
                continue
            fut, fut_valid, agent_ids = future_targets(gt, window, config.predicted_steps)
            complete = fut_valid.all(axis=1)
            if not complete.any():
                stats.skipped["incomplete_future"] += 1
                continue
            inputs = build_model_inputs(window, config, modalities)
            inputs = fill_targets(inputs, window, fut, fut_valid, config)
            _, in_front = frontal_future_px(window, fut, config)
            extras = {"frontal_future_in_front": in_front, "gt_agent_ids": agent_ids,
                      "stamp_ns": np.int64(stamp)}
            shard, key = writer.write(sample_arrays(inputs, extras))
            k = window.agents.num_agents
            index.append({"shard": shard, "key": key, "stamp_ns": int(stamp), "num_agents": int(k),
                          "bag": name})
            stats.samples_written += 1
            stats.agents_written += k
            stats.agents_incomplete_future += int((~complete).sum())
            stats.agents_unassociated += int((agent_ids < 0).sum())
    finally:
        writer.close()
        if bar is not None:
            bar.close()
    stats.bytes_written = writer.bytes_written
    if read_stats is not None:
        stats.read_errors = dict(read_stats.errors)
        stats.tracks_messages = int(read_stats.yielded["tracks"])
    parts = out_dir / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    write_json_atomic(parts / f"{name}.json", {"stats": stats.to_dict(), "samples": index, **(part_extra or {})})
    return stats


def extract_bag(bag_path: str | Path, out_dir: str | Path, config: InputsConfig | None = None,
                stride_s: float = 0.4, modalities=MODALITIES, ground_truth_path: str | Path | None = None,
                extrinsics_path: str | Path | None = None, shard_size: int = 256,
                remaps: dict[str, str] | None = None, progress_position: int | None = None) -> ExtractionStats:
    """Extract one bag's samples into ``<out_dir>/shards/`` and write ``<out_dir>/parts/<bag>.json``
    (its stats + sample index; ``build_dataset`` merges parts into ``dataset.json``); see
    ``extract_windows``. ``remaps``: ``core.remapping`` rules for a recording on other topics."""
    config = config or InputsConfig()
    bag_path = Path(bag_path)
    out_dir = Path(out_dir)
    gt_path = Path(ground_truth_path) if ground_truth_path else find_sidecar(bag_path, "ground_truth.npz")
    ext_path = Path(extrinsics_path) if extrinsics_path else find_sidecar(bag_path, "extrinsics.yaml")
    if gt_path is None or ext_path is None:
        raise FileNotFoundError(f"{bag_path}: need ground_truth.npz and extrinsics.yaml beside the bag "
                                f"(or pass them): found gt={gt_path}, extrinsics={ext_path}")
    gt = GroundTruth.load(gt_path)
    T_ego_from_lidar, T_ego_from_camera = load_extrinsics(ext_path)
    read_stats = ReadStats()
    windows = iter_bag_windows(bag_path, config, T_ego_from_lidar, T_ego_from_camera, stride_s, remaps, read_stats)
    return extract_windows(windows, gt, out_dir, recording_name(bag_path), config, modalities, shard_size,
                           ExtractionStats(bag=str(bag_path)), read_stats, progress_position)


def _extract_job(args):
    bag, out_dir, config_dict, stride_s, modalities, shard_size, position, remaps = args
    config = config_from_dict(InputsConfig, config_dict)
    return extract_bag(bag, out_dir, config, stride_s, tuple(modalities), shard_size=shard_size, remaps=remaps,
                       progress_position=position).to_dict()


def build_dataset(bags: list[str | Path], out_dir: str | Path, config: InputsConfig | None = None,
                  stride_s: float = 0.4, modalities=MODALITIES, shard_size: int = 256,
                  workers: int | None = None, progress: bool = True, overwrite: bool = False,
                  remaps: dict[str, str] | None = None) -> dict:
    """Extract every bag (one process per bag, ``workers`` at a time) and write ``dataset.json``.
    Returns the dataset description (as written). An existing dataset in ``out_dir`` is an
    error unless ``overwrite`` (then its shards and parts are removed first). ``remaps``:
    ``core.remapping`` rules (node topic -> recording topic) applied to every bag."""
    import multiprocessing as mp
    import shutil

    config = config or InputsConfig()
    out_dir = Path(out_dir)
    if (out_dir / DATASET_JSON).exists() or (out_dir / "parts").exists():
        if not overwrite:
            raise FileExistsError(f"{out_dir} already holds a dataset (use overwrite / --overwrite)")
        for sub in ("shards", "parts"):
            shutil.rmtree(out_dir / sub, ignore_errors=True)
        (out_dir / DATASET_JSON).unlink(missing_ok=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    label = flow_method_label(config.flow_method)  # fail early if the method is unavailable
    workers = max(1, min(workers or os.cpu_count() or 1, len(bags)))
    jobs = [(str(b), str(out_dir), config_to_dict(config), stride_s, list(modalities), shard_size,
             (i % workers) + 1 if progress else None, dict(remaps or {})) for i, b in enumerate(bags)]
    results = []
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(bags), desc="bags", unit="bag", position=0)
    if workers == 1:
        for job in jobs:
            results.append(_extract_job(job))
            if bar is not None:
                bar.update(1)
    else:
        ctx = mp.get_context("spawn")  # no forked torch/OpenCV thread state
        initializer, initargs = None, ()
        if progress:
            from tqdm import tqdm
            lock = ctx.RLock()  # one lock shared by every worker's bar (no leaked semaphores)
            tqdm.set_lock(lock)
            initializer, initargs = tqdm.set_lock, (lock,)
        with ctx.Pool(workers, initializer=initializer, initargs=initargs) as pool:
            for res in pool.imap_unordered(_extract_job, jobs):
                results.append(res)
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    return write_dataset_json(out_dir, config, label, modalities, stride_s)


def write_dataset_json(out_dir: Path, config: InputsConfig, flow_label: str, modalities, stride_s: float,
                       extra: dict | None = None) -> dict:
    """Merge ``parts/*.json`` into ``dataset.json`` (written atomically); ``extra`` adds top-level
    keys (e.g. ``generation``: seeds, simulator version)."""
    out_dir = Path(out_dir)
    bags, samples = [], []
    for part in sorted((out_dir / "parts").glob("*.json")):
        with open(part) as fh:
            data = json.load(fh)
        bags.append({**data["stats"], **({"recording": data["recording"]} if "recording" in data else {})})
        samples.extend(data["samples"])
    skipped = Counter()
    for b in bags:
        skipped.update(b["skipped"])
    totals = {
        "bags": len(bags), "samples": len(samples),
        "windows_considered": sum(b["windows_considered"] for b in bags),
        "skipped": dict(skipped),
        "agents": sum(b["agents_written"] for b in bags),
        "agents_incomplete_future": sum(b["agents_incomplete_future"] for b in bags),
        "bytes": sum(b["bytes_written"] for b in bags),
    }
    totals["bytes_per_sample"] = totals["bytes"] / max(len(samples), 1)
    desc = {
        "format_version": FORMAT_VERSION,
        "inputs_config": config_to_dict(config),
        "flow_method": flow_label,
        "modalities": list(modalities),
        "stride_s": stride_s,
        "encoding": {k: {"dtype": v[0], "scale": v[1]} for k, v in FIELD_ENCODING.items()},
        "totals": totals,
        "bags": bags,
        "samples": samples,
        **(extra or {}),
    }
    write_json_atomic(out_dir / DATASET_JSON, desc, indent=1)
    return desc


# ---------------------------------------------------------------------------------- reading
try:  # a real torch Dataset when torch is installed (it is for training); duck-typed otherwise
    from torch.utils.data import Dataset as _MapDataset
except ImportError:  # pragma: no cover
    _MapDataset = object


class TrajectoryDataset(_MapDataset):
    """torch map-style dataset over an extracted dataset directory.

    ``dataset[i]`` is a dict of numpy arrays (decoded: statics/flows float32), with the
    ``ModelInputs`` field names plus the extras; ``collate_samples`` batches them.
    ``inputs_config`` and ``flow_method`` say what built it (check them against a checkpoint).
    """

    def __init__(self, root: str | Path, fields: tuple[str, ...] | None = None):
        self.root = Path(root)
        with open(self.root / DATASET_JSON) as fh:
            self.description = json.load(fh)
        if self.description.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{root}: dataset format {self.description.get('format_version')} != {FORMAT_VERSION}")
        self.samples = self.description["samples"]
        self.inputs_config = config_from_dict(InputsConfig, self.description["inputs_config"])
        self.flow_method = self.description["flow_method"]
        self.fields = fields
        self._open: dict[str, zipfile.ZipFile] = {}
        self._members: dict[str, dict[str, list[str]]] = {}
        self._pid = None

    def __len__(self) -> int:
        return len(self.samples)

    def __getstate__(self):  # open zip handles do not travel to DataLoader worker processes
        state = dict(self.__dict__)
        state["_open"], state["_pid"] = {}, None
        return state

    def _zip(self, shard: str) -> zipfile.ZipFile:
        if self._pid != os.getpid():  # after a DataLoader worker fork: reopen
            self._open, self._pid = {}, os.getpid()
        zf = self._open.get(shard)
        if zf is None:
            zf = self._open[shard] = zipfile.ZipFile(self.root / "shards" / shard)
            if shard not in self._members:
                members: dict[str, list[str]] = {}
                for n in zf.namelist():
                    members.setdefault(n.split("/", 1)[0], []).append(n)
                self._members[shard] = members
        return zf

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        entry = self.samples[i]
        zf = self._zip(entry["shard"])
        prefix = entry["key"] + "/"
        out = {}
        for name in self._members[entry["shard"]].get(entry["key"], ()):
            field_name = name[len(prefix):-4]
            if self.fields is not None and field_name not in self.fields:
                continue
            with zf.open(name) as fh:
                out[field_name] = decode_field(field_name, np.lib.format.read_array(fh, allow_pickle=False))
        return out


def collate_samples(batch: list[dict[str, np.ndarray]]) -> dict:
    """Stack samples into torch tensors, padding the agent axis K to the batch maximum.

    Adds ``agent_mask`` (B, K_max) bool and ``num_agents`` (B,). Padded agents have zeros,
    False masks and ``neighbor_idx`` -1 (indices stay per-sample, in [0, K_b)).
    """
    import torch

    b = len(batch)
    k_max = max(int(s["class_ids"].shape[0]) for s in batch)
    out: dict = {}
    num = np.array([s["class_ids"].shape[0] for s in batch], np.int64)
    out["num_agents"] = torch.from_numpy(num)
    out["agent_mask"] = torch.from_numpy(np.arange(k_max)[None, :] < num[:, None])
    for name in batch[0]:
        arrays = [s[name] for s in batch]
        if name in AGENT_FIELDS:
            if name == "neighbor_idx":
                m = max(a.shape[1] if a.ndim == 2 else 0 for a in arrays)
                padded = np.full((b, k_max, m), -1, np.int64)
                for i, a in enumerate(arrays):
                    if a.size:
                        padded[i, : a.shape[0], : a.shape[1]] = a
            else:
                shape = (b, k_max) + arrays[0].shape[1:]
                padded = np.zeros(shape, arrays[0].dtype)
                for i, a in enumerate(arrays):
                    padded[i, : a.shape[0]] = a
            out[name] = torch.from_numpy(padded)
        else:
            out[name] = torch.from_numpy(np.stack(arrays))
    return out
