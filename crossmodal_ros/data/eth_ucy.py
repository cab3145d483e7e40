"""ETH/UCY pedestrian trajectories: loader, windows, leave-one-scene-out splits, datasets.

Raw files (the Social-GAN release): one observation a line, whitespace/tab separated
``frame ped_id x y`` (floats; metres, world frame). Frame ids step 10 per 0.4 s (2.5 Hz).

Windows follow the standard protocol: every start frame (stride 1 frame = 0.4 s) whose
``obs + pred`` frames are consecutive; agents are the pedestrians seen at any observed frame
(context), **targets** the ones present at every one of the ``obs + pred`` frames (the usual
"pedestrian in all 20 frames" rule, :func:`target_mask`). Positions are shifted so that the
mean last observed position of the window is the origin (the trajectory-only model is
translation invariant; this only keeps the numbers small), axes unchanged (world frame).

Leave-one-scene-out: ``<root>/<scene>/{train,val}/*.txt``; scene X trains on ``X/train`` and is
selected/reported on ``X/val`` (both hold the *other* scenes' files; ``X/test`` is not shipped).

Samples are written in the :mod:`crossmodal_ros.data.dataset` shard format with the fields the
trajectory-only model needs (``bev_past_m``, ``past_valid``, ``bev_future_m``, ``future_valid``,
``class_ids`` = pedestrian, ``track_ids`` = ``gt_agent_ids`` = ped id, ``neighbor_idx``,
``stamp_ns`` = first observed frame id), so ``crossmodal-train`` reads them unchanged.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crossmodal_ros.core.config_loading import config_to_dict
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.types import CLASS_ID
from crossmodal_ros.core.windows import nearest_neighbors

SCENES = ("eth", "hotel", "univ", "zara1", "zara2")
#: The recordings of each scene (file stems before ``_train`` / ``_val``), as the standard split names them.
SCENE_RECORDINGS = {"eth": ("biwi_eth",), "hotel": ("biwi_hotel",), "univ": ("students001", "students003"),
                    "zara1": ("crowds_zara01",), "zara2": ("crowds_zara02",)}
#: ``--split`` name of :func:`heldout_files`.
HELDOUT_SPLIT = "heldout"
DT_S = 0.4
FLOW_LABEL = "none:eth_ucy"


def default_data_root() -> Path:
    """``$CROSSMODAL_DATA_DIR/eth_ucy`` (default ``<repo>/../shared/data/eth_ucy``)."""
    base = os.environ.get("CROSSMODAL_DATA_DIR", Path(__file__).resolve().parents[2].parent / "shared" / "data")
    return Path(base) / "eth_ucy"


def read_file(path: str | Path) -> np.ndarray:
    """(N, 4) float64 rows ``frame, ped_id, x, y`` sorted by (frame, ped); blank lines skipped."""
    rows = []
    with open(path) as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if len(parts) < 4:
                raise ValueError(f"{path}: expected 'frame ped_id x y', got {line!r}")
            rows.append([float(p) for p in parts[:4]])
    data = np.asarray(rows, dtype=np.float64).reshape(-1, 4)
    order = np.lexsort((data[:, 1], data[:, 0]))
    return data[order]


def frame_step(frames: np.ndarray) -> float:
    """Most common difference between consecutive distinct frame ids (10 in these files)."""
    u = np.unique(frames)
    if u.size < 2:
        return 1.0
    d = np.diff(u)
    vals, counts = np.unique(d, return_counts=True)
    return float(vals[np.argmax(counts)])


@dataclass
class SceneWindow:
    """One window: K agents (targets first), positions in metres relative to ``origin``."""

    past: np.ndarray          # (K, obs, 2) float32, invalid steps filled with the nearest valid one
    past_valid: np.ndarray    # (K, obs) bool
    future: np.ndarray        # (K, pred, 2) float32, 0 where invalid
    future_valid: np.ndarray  # (K, pred) bool
    ped_ids: np.ndarray       # (K,) int64
    origin: np.ndarray        # (2,) float64 world position of the window origin
    frame: float              # first observed frame id
    source: str = ""

    @property
    def targets(self) -> np.ndarray:
        return target_mask(self.past_valid, self.future_valid)


def target_mask(past_valid: np.ndarray, future_valid: np.ndarray) -> np.ndarray:
    """Agents present at every observed and predicted frame (the standard evaluation set)."""
    return np.asarray(past_valid).all(-1) & np.asarray(future_valid).all(-1)


def _fill_invalid(xy: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Fill invalid steps with the previous valid position (leading ones with the first valid)."""
    out = xy.copy()
    for k in range(xy.shape[0]):
        idx = np.flatnonzero(valid[k])
        if idx.size == 0:
            out[k] = 0.0
            continue
        src = np.maximum.accumulate(np.where(valid[k], np.arange(valid.shape[1]), -1))
        src = np.where(src < 0, idx[0], src)
        out[k] = xy[k, src]
    return out


def windows_from_table(data: np.ndarray, obs: int, pred: int, stride: int = 1, max_agents: int = 64,
                       source: str = "", require_target: bool = True) -> list[SceneWindow]:
    """All windows of ``obs + pred`` consecutive frames of one file (see module docstring).

    ``stride`` in frames (1 = 0.4 s). Windows without a target are dropped when
    ``require_target``. More than ``max_agents`` agents: targets first, then context agents
    nearest to the targets' centroid."""
    if data.size == 0:
        return []
    frames = np.unique(data[:, 0])
    step = frame_step(data[:, 0])
    seq = obs + pred
    by_frame = [data[data[:, 0] == f] for f in frames]
    out: list[SceneWindow] = []
    for start in range(0, len(frames) - seq + 1, stride):
        fr = frames[start:start + seq]
        if not np.allclose(np.diff(fr), step):
            continue  # a gap in the recording
        rows = by_frame[start:start + seq]
        ids = np.unique(np.concatenate([r[:, 1] for r in rows[:obs]]))
        if ids.size == 0:
            continue
        col = {p: i for i, p in enumerate(ids)}
        xy = np.zeros((ids.size, seq, 2))
        valid = np.zeros((ids.size, seq), bool)
        for t, r in enumerate(rows):
            for f, p, x, y in r:
                i = col.get(p)
                if i is not None:
                    xy[i, t] = (x, y)
                    valid[i, t] = True
        tgt = valid.all(1)
        if require_target and not tgt.any():
            continue
        order = np.argsort(~tgt, kind="stable")  # targets first
        if ids.size > max_agents:
            last = _fill_invalid(xy[:, :obs], valid[:, :obs])[:, -1]
            centre = last[tgt].mean(0) if tgt.any() else last.mean(0)
            dist = np.linalg.norm(last - centre, axis=1)
            order = np.lexsort((dist, ~tgt))[:max_agents]
        xy, valid, ids = xy[order], valid[order], ids[order]
        past_v = valid[:, :obs]
        past = _fill_invalid(xy[:, :obs], past_v)
        last_obs = past[:, -1]
        origin = last_obs[past_v[:, -1]].mean(0) if past_v[:, -1].any() else last_obs.mean(0)
        fut_v = valid[:, obs:]
        fut = np.where(fut_v[..., None], xy[:, obs:] - origin, 0.0)
        out.append(SceneWindow(past=(past - origin).astype(np.float32), past_valid=past_v,
                          future=fut.astype(np.float32), future_valid=fut_v, ped_ids=ids.astype(np.int64),
                          origin=origin, frame=float(fr[0]), source=source))
    return out


def split_files(root: str | Path, scene: str, split: str) -> list[Path]:
    """``<root>/<scene>/<split>/*.txt`` sorted."""
    d = Path(root) / scene / split
    files = sorted(d.glob("*.txt"))
    if not files:
        raise FileNotFoundError(f"no ETH/UCY files in {d}")
    return files


def heldout_files(root: str | Path, scene: str) -> list[Path]:
    """The held-out scene of fold ``scene``: its own recordings' ``_train`` and ``_val`` parts, which
    the other folds train and validate on (``<root>/<other>/{train,val}/<recording>_{train,val}.txt``).

    Together they are the whole scene, the frames a fold's ``test`` folder holds (e.g. eth: 3666 +
    1826 lines of ``biwi_eth``); windows do not cross from one part to the other. Fold ``scene``'s
    own ``train`` and ``val`` never contain them, so its model has not seen them."""
    root = Path(root)
    out = []
    for rec in SCENE_RECORDINGS[scene]:
        for part in ("train", "val"):
            found = sorted(root.glob(f"*/{part}/{rec}_{part}.txt"))
            found = [f for f in found if f.parts[-3] != scene]
            if not found:
                raise FileNotFoundError(f"no {rec}_{part}.txt in any other fold's {part} folder under {root}")
            out.append(found[0])
    return out


def folder_files(folder: str | Path) -> list[Path]:
    """Every ``*.txt`` in ``folder`` (any split in this format, e.g. a held-out test split)."""
    files = sorted(Path(folder).glob("*.txt"))
    if not files:
        raise FileNotFoundError(f"no ETH/UCY files in {folder}")
    return files


def load_windows(files: list[Path], obs: int, pred: int, stride: int = 1, max_agents: int = 64) -> list[SceneWindow]:
    out = []
    for f in files:
        out.extend(windows_from_table(read_file(f), obs, pred, stride, max_agents, source=Path(f).stem))
    return out


def rotate_window(w: SceneWindow, angle_rad: float, flip: bool = False) -> SceneWindow:
    """The window rotated about its origin (and mirrored in y first when ``flip``): augmentation."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    R = np.array([[c, -s], [s, c]], np.float32)
    if flip:
        R = R @ np.diag([1.0, -1.0]).astype(np.float32)
    fut = np.where(w.future_valid[..., None], w.future @ R.T, 0.0).astype(np.float32)
    return SceneWindow(past=(w.past @ R.T).astype(np.float32), past_valid=w.past_valid, future=fut,
                  future_valid=w.future_valid, ped_ids=w.ped_ids, origin=w.origin, frame=w.frame, source=w.source)


def sample_from_window(w: SceneWindow, num_neighbors: int) -> dict[str, np.ndarray]:
    """Dataset sample (decoded dtypes) of one window."""
    k = w.ped_ids.size
    return {
        "bev_past_m": w.past, "past_valid": w.past_valid, "bev_future_m": w.future,
        "future_valid": w.future_valid, "class_ids": np.full(k, CLASS_ID["pedestrian"], np.int64),
        "track_ids": w.ped_ids, "gt_agent_ids": w.ped_ids,
        "neighbor_idx": nearest_neighbors(w.past[:, -1].astype(np.float64), num_neighbors),
        "stamp_ns": np.int64(round(w.frame)),
    }


def inputs_config(obs: int, pred: int, max_agents: int = 64, num_neighbors: int = 8) -> InputsConfig:
    return InputsConfig(dt_s=DT_S, observed_steps=obs, predicted_steps=pred, max_agents=max_agents,
                        num_neighbors=num_neighbors)


def write_dataset(windows: list[SceneWindow], out_dir: str | Path, config: InputsConfig, name: str = "eth_ucy",
                  shard_size: int = 512, augment_rotations: int = 0, seed: int = 0) -> dict:
    """Write windows as a ``TrajectoryDataset`` directory (``dataset.json`` + ``shards/``).

    ``augment_rotations`` > 0: each window is also written that many more times, rotated by a
    uniform random angle (and mirrored with probability 1/2) — training sets only."""
    from crossmodal_ros.data.dataset import (DATASET_JSON, FIELD_ENCODING, FORMAT_VERSION, ShardWriter,
                                             encode_field)

    out_dir = Path(out_dir)
    if (out_dir / DATASET_JSON).exists():
        raise FileExistsError(f"{out_dir} already holds a dataset")
    rng = np.random.default_rng(seed)
    writer = ShardWriter(out_dir / "shards", name, shard_size)
    samples, agents = [], 0
    try:
        for w in windows:
            variants = [w] + [rotate_window(w, rng.uniform(0, 2 * np.pi), bool(rng.integers(2)))
                              for _ in range(augment_rotations)]
            for v in variants:
                arrays = {k: encode_field(k, a) for k, a in sample_from_window(v, config.num_neighbors).items()}
                shard, key = writer.write(arrays)
                samples.append({"shard": shard, "key": key, "stamp_ns": int(round(v.frame)),
                                "num_agents": int(v.ped_ids.size), "bag": v.source})
                agents += int(v.ped_ids.size)
    finally:
        writer.close()
    desc = {
        "format_version": FORMAT_VERSION, "inputs_config": config_to_dict(config), "flow_method": FLOW_LABEL,
        "modalities": ["bev"], "stride_s": DT_S,
        "encoding": {k: {"dtype": v[0], "scale": v[1]} for k, v in FIELD_ENCODING.items()},
        "totals": {"bags": len({s["bag"] for s in samples}), "samples": len(samples), "agents": agents,
                   "bytes": writer.bytes_written, "augment_rotations": augment_rotations},
        "bags": [], "samples": samples,
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / DATASET_JSON, "w") as fh:
        json.dump(desc, fh)
    return desc


def batch_windows(windows: list[SceneWindow], num_neighbors: int) -> dict:
    """``collate_samples`` batch of windows (torch tensors)."""
    from crossmodal_ros.data.dataset import collate_samples

    return collate_samples([sample_from_window(w, num_neighbors) for w in windows])
