"""Evaluate a model and the baselines on exactly the same agents, over batches of windows.

An agent is evaluated in a view when its past is valid in that view (frontal: visible) and all
``T_pred`` future steps are valid. Every method sees the same agents, and every evaluated agent
is one row of a per-view ``AgentTable`` (recording, stamp, track id, class, then each method's
per-agent errors), so any two methods can be compared pairwise (``crossmodal-compare``).

Methods and blocks (JSON layout in :mod:`crossmodal_ros.metrics.tables`):

- the model: ``N=<n>`` for each requested n (paper metrics: best of n samples by ADE at 4 s,
  N = 1 uses z = 0) and ``K=6``: the K published modes and probabilities that
  ``core.modes.select_modes`` makes of the largest n's samples (AV2 metrics,
  :mod:`crossmodal_ros.metrics.forecasting`);
- a baseline (``constant_velocity``, ``kalman_cv``, ``kalman_ctrv``: one trajectory; lane
  following: one path per lane branch): ``N=<n>`` with its first min(n, P) paths and ``K=6``
  with its first min(6, P) paths at equal probability (K = 1, probability 1 for the kinematic
  ones);
- smoothness (:mod:`crossmodal_ros.metrics.smoothness`) of each method's N = 1 trajectory and of
  its K modes (mean over modes), the true futures' beside them.

K-mode metrics and smoothness are computed in the top-down view (metres) only.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np
import torch

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.frontal import frontal_target_in_range
from crossmodal_ros.core.model_inputs import METRIC_MODALITIES, InputsConfig, view_mask
from crossmodal_ros.core.modes import published_modes
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.metrics.displacement import best_of_n, displacement_errors
from crossmodal_ros.metrics.forecasting import K_MODES, forecasting_errors
from crossmodal_ros.metrics.smoothness import SMOOTHNESS_KEYS, smoothness
from crossmodal_ros.metrics.success_rate import success_rate_curve
from crossmodal_ros.metrics.tables import forecasting_cell, smoothness_cell, summarize

LOG = logging.getLogger(__name__)

CONSTANT_VELOCITY = "constant_velocity"
GROUND_TRUTH = "ground_truth"
VIEW_KEYS = {"bev": ("bev_past_m", "bev_future_m"), "frontal": ("frontal_past_px", "frontal_future_px"),
             "frontal_m": ("bev_past_m", "bev_future_m")}
#: Classes reported per class (``AGENT_CLASSES`` without ``unknown``), plus "all".
REPORTED_CLASSES: tuple[str, ...] = tuple(c for c in AGENT_CLASSES if c != "unknown")
META_KEYS = ("recording", "stamp_ns", "track_id", "class_id")
#: A baseline method: (batch, mask (B, K) bool, view) -> paths (A, P, T, 2) for the A masked agents
#: (NaN paths where an agent has fewer than P).
Method = Callable[[dict, torch.Tensor, str], np.ndarray]


@dataclass
class AgentTable:
    """Rows = evaluated agents of one view (in batch order). ``meta``: ``META_KEYS`` -> chunks;
    ``values``: ``(method, block, metric)`` -> chunks of (A, H) or (A,) arrays."""

    meta: dict[str, list[np.ndarray]] = field(default_factory=lambda: {k: [] for k in META_KEYS})
    values: dict[tuple[str, str, str], list[np.ndarray]] = field(default_factory=dict)

    def add_rows(self, recording: np.ndarray, stamp_ns: np.ndarray, track_id: np.ndarray, class_id: np.ndarray):
        for k, v in zip(META_KEYS, (recording, stamp_ns, track_id, class_id)):
            self.meta[k].append(np.asarray(v))

    def add(self, method: str, block: str, metric: str, value: np.ndarray) -> None:
        self.values.setdefault((method, block, metric), []).append(np.asarray(value, dtype=np.float64))

    def column(self, key: tuple[str, str, str]) -> np.ndarray:
        return np.concatenate(self.values[key]) if self.values.get(key) else np.zeros((0,))

    def meta_column(self, name: str) -> np.ndarray:
        chunks = self.meta[name]
        return np.concatenate(chunks) if chunks else np.zeros((0,), np.int64 if name != "recording" else str)

    @property
    def num_rows(self) -> int:
        return int(sum(len(c) for c in self.meta["class_id"]))

    def methods(self) -> list[tuple[str, str]]:
        return sorted({(m, b) for m, b, _ in self.values})


@dataclass
class EvaluationRecords:
    """Per-view agent tables of one evaluation (``evaluate``)."""

    tables: dict[str, AgentTable] = field(default_factory=dict)

    def merge(self, other: EvaluationRecords) -> EvaluationRecords:
        """Add ``other``'s methods (same agents required; a method already here is kept)."""
        for view, table in other.tables.items():
            mine = self.tables.get(view)
            if mine is None:
                self.tables[view] = table
                continue
            for name in META_KEYS:
                if not np.array_equal(mine.meta_column(name), table.meta_column(name)):
                    raise ValueError(f"{view}: the evaluations were made on different agents ({name} differs)")
            for key, chunks in table.values.items():
                mine.values.setdefault(key, chunks)
        return self

    @staticmethod
    def from_npz_arrays(arrays) -> EvaluationRecords:
        """The inverse of ``to_npz_arrays`` (errors come back as float64 of the stored float32)."""
        records = EvaluationRecords()
        for key in arrays:
            parts = key.split("/")
            if len(parts) == 2 and parts[1] in META_KEYS:
                table = records.tables.setdefault(parts[0], AgentTable())
                table.meta[parts[1]] = [np.asarray(arrays[key], dtype=object if parts[1] == "recording" else None)]
        for key in arrays:
            parts = key.split("/")
            if len(parts) == 4:
                records.tables[parts[0]].values[tuple(parts[1:])] = [np.asarray(arrays[key], dtype=np.float64)]
        return records

    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        """``<view>/<meta>`` and ``<view>/<method>/<block>/<metric>`` arrays (the per-agent .npz;
        errors as float32, enough for centimetres)."""
        out = {}
        for view, table in self.tables.items():
            for name in META_KEYS:
                col = table.meta_column(name)
                out[f"{view}/{name}"] = col.astype(str) if name == "recording" else col
            for (method, block, metric) in table.values:
                out[f"{view}/{method}/{block}/{metric}"] = table.column((method, block, metric)).astype(np.float32)
        return out


def eval_mask(batch: dict[str, torch.Tensor], view: str, inputs_cfg: InputsConfig | None = None) -> torch.Tensor:
    """(B, K) agents evaluated in ``view``: valid past, complete future; frontal: visible, in
    front of the camera and within the image margin (``FRONTAL_TARGET_MARGIN``) at every step;
    frontal_m (metres): visible (the agents the camera branch serves)."""
    mask = view_mask(batch, view) & batch["future_valid"].all(-1)
    if view == "frontal" and "frontal_future_in_front" in batch:
        mask = mask & batch["frontal_future_in_front"].all(-1)
    if view == "frontal" and inputs_cfg is not None and "frontal_future_px" in batch:
        fr = inputs_cfg.frontal
        mask = mask & frontal_target_in_range(batch["frontal_future_px"], fr.width_px, fr.height_px).all(-1)
    return mask


def kinematic_method(forecast: Callable[..., np.ndarray], dt_s: float) -> Method:
    """A ``Method`` from a kinematic forecast ``(past_xy, past_valid, class_ids, dt_s, steps)``."""

    def run(batch: dict, mask: torch.Tensor, view: str) -> np.ndarray:
        past = batch[VIEW_KEYS[view][0]][mask].numpy()
        steps = batch[VIEW_KEYS[view][1]].shape[-2]
        return forecast(past, batch["past_valid"][mask].numpy(), batch["class_ids"][mask].numpy(), dt_s, steps)

    return run


def constant_velocity_method(dt_s: float) -> Method:
    return kinematic_method(lambda p, v, c, dt, s: constant_velocity_forecast(p, v, dt, s), dt_s)


def nan_safe(ade: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(ade), ade, np.inf)


def _score_paths(table: AgentTable, method: str, paths: np.ndarray, gt: np.ndarray, dt_s: float,
                 samples: tuple[int, ...], k_modes: int, bev: bool) -> None:
    """Score a baseline's paths (A, P, T, 2) under every N and K = k_modes (equal probabilities)."""
    paths = np.asarray(paths, dtype=np.float64)
    ade, fde = displacement_errors(paths, gt, dt_s)
    for n in samples:
        a, f, _ = best_of_n(nan_safe(ade[:, :n]), fde[:, :n])
        table.add(method, f"N={n}", "minADE", np.where(np.isfinite(a), a, np.nan))
        table.add(method, f"N={n}", "minFDE", f)
    if not bev:
        return
    modes = paths[:, :k_modes]
    real = np.isfinite(modes).all(axis=(2, 3))
    probs = real / np.maximum(real.sum(axis=1, keepdims=True), 1)
    score_modes(table, method, modes, probs, gt, dt_s, k_modes)
    add_smoothness(table, method, "N=1", paths[:, 0])


def score_modes(table: AgentTable, method: str, modes: np.ndarray, probs: np.ndarray, gt: np.ndarray,
                 dt_s: float, k_modes: int) -> None:
    """The ``K=<k>`` block (AV2 metrics on the modes and probabilities) and the ``top`` block:
    ADE/FDE at every horizon of the published most probable mode (mode 0)."""
    block = f"K={k_modes}"
    top_ade, top_fde = displacement_errors(modes[:, :1], gt, dt_s)
    table.add(method, "top", "minADE", top_ade[:, 0])
    table.add(method, "top", "minFDE", top_fde[:, 0])
    errs = forecasting_errors(modes, probs, gt, dt_s)
    for metric in ("minADE", "minFDE", "miss", "brier_minFDE"):
        table.add(method, block, metric, errs[metric])
    real = np.isfinite(modes).all(axis=(2, 3)) & (np.asarray(probs) > 0)
    table.add(method, block, "num_modes", real.sum(axis=1))
    sm = smoothness(modes)  # (A, K)
    for key in SMOOTHNESS_KEYS:
        with np.errstate(invalid="ignore"), _quiet():
            table.add(method, block, key, np.nanmean(sm[key], axis=1))


def add_smoothness(table: AgentTable, method: str, block: str, traj: np.ndarray) -> None:
    sm = smoothness(traj)
    for key in SMOOTHNESS_KEYS:
        table.add(method, block, key, sm[key])


class _quiet:
    """Silence numpy's 'mean of empty slice' for agents whose modes are all undefined."""

    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)


@torch.no_grad()
def evaluate(model: torch.nn.Module | None, batches: Iterable[dict[str, torch.Tensor]], views: tuple[str, ...],
             samples: tuple[int, ...], dt_s: float, method: str, seed: int = 0,
             with_constant_velocity: bool = True, inputs_cfg: InputsConfig | None = None,
             baselines: dict[str, Method] | None = None, recording_of: Callable[[int], str] | None = None,
             k_modes: int = K_MODES, bev_only_baselines: tuple[str, ...] = (), latent_scale: float = 1.0,
             mode_temperature: float = 1.0, mode_samples: int = 0) -> EvaluationRecords:
    """Evaluate ``model`` (``method`` names it; None: baselines only) and the ``baselines``
    (default: constant velocity when ``with_constant_velocity``) on the same agents.

    ``recording_of(sample_index)`` names the recording of a batch row (batches carry
    ``sample_index`` (B,) when built by ``IndexedDataset``); without it every row is "unknown".
    Baselines named in ``bev_only_baselines`` are not run in the frontal view (their noise is in
    metres).

    ``latent_scale`` multiplies the model's latent draws, ``mode_temperature`` calibrates its
    mode probabilities and ``mode_samples`` (0 = the largest N) sets the draws its modes come
    from, as the node's ``model.latent_scale`` / ``model.mode_temperature`` / ``model.mode_samples`` do.
    A model with a mode scorer is scored as the node publishes it: one ``predict_modes`` call per
    batch (its samples are the ``N=n`` blocks, z = 0 first) and its kinematic handoff, if any, on
    the modes (``apply_handoff``)."""
    generator = torch.Generator().manual_seed(seed)
    if baselines is None:
        baselines = {CONSTANT_VELOCITY: constant_velocity_method(dt_s)} if with_constant_velocity else {}
    records = EvaluationRecords()
    for batch in batches:
        batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
        for view in views:
            future_key = VIEW_KEYS[view][1]
            if future_key not in batch:
                continue
            mask = eval_mask(batch, view, inputs_cfg if inputs_cfg is not None else getattr(model, "inputs_cfg", None))
            if not bool(mask.any()):
                continue
            table = records.tables.setdefault(view, AgentTable())
            rows_b = torch.nonzero(mask)[:, 0].numpy()
            gt = batch[future_key][mask].numpy().astype(np.float64)
            cls = batch["class_ids"][mask].numpy()
            index = batch["sample_index"].numpy()[rows_b] if "sample_index" in batch else None
            rec = np.array([recording_of(int(i)) if recording_of is not None and index is not None else "unknown"
                            for i in (index if index is not None else rows_b)], dtype=object)
            stamps = batch["stamp_ns"].numpy()[rows_b] if "stamp_ns" in batch else np.zeros(len(rows_b), np.int64)
            tracks = batch["track_ids"][mask].numpy() if "track_ids" in batch else np.arange(len(rows_b))
            table.add_rows(rec, stamps, tracks, cls)
            bev = view in METRIC_MODALITIES  # metres: modes, smoothness and the Kalman baselines
            if bev:
                add_smoothness(table, GROUND_TRUTH, "future", gt)
            if model is not None:
                largest = None
                drawn = None  # with a mode scorer: the published samples, modes, handed-off agents, probabilities
                if bev and getattr(model, "has_mode_scorer", lambda _: False)(view):
                    # what the node publishes: one predict_modes call, the kinematic handoff (if
                    # any) on its modes; N = n scores the first n samples (0: z = 0)
                    drawn, modes_raw, probs = model.predict_modes(batch, view, max(samples), k_modes, generator,
                                                                  latent_scale, mode_samples)
                    handed_modes, toward = model.apply_handoff(batch, view, modes_raw)
                for n in sorted(samples):
                    if drawn is not None:
                        pred = drawn[mask.numpy()][:, :n]
                    else:
                        pos, _ = model.predict(batch, view, n, generator=generator, latent_scale=latent_scale)
                        pred = pos[mask].numpy()
                    ade, fde = displacement_errors(pred, gt, dt_s)
                    a, f, _ = best_of_n(ade, fde)
                    table.add(method, f"N={n}", "minADE", a)
                    table.add(method, f"N={n}", "minFDE", f)
                    if n == 1 and bev:
                        add_smoothness(table, method, "N=1", pred[:, 0])
                    largest = pred
                if bev and largest is not None:
                    # the node's modes: the model's own (z = 0 + scored clusters) when it has a
                    # mode-probability head, else the clustered samples
                    m = mask.numpy()
                    scored = taken = paths = None
                    if drawn is not None:
                        taken, paths = toward[m] > 0, handed_modes[m][:, 0]
                        if probs is not None:  # None: too few samples to score
                            scored = (handed_modes[m], probs[m])
                    modes = published_modes(largest, k_modes, mode_temperature, scored, taken, paths)
                    score_modes(table, method, modes.trajectories.astype(np.float64), modes.probabilities, gt, dt_s,
                                k_modes)
            for name, run in baselines.items():
                if not bev and name in bev_only_baselines:
                    continue
                _score_paths(table, name, run(batch, mask, view), gt, dt_s, tuple(samples), k_modes, bev)
    return records


def _class_masks(cls: np.ndarray) -> dict[str, np.ndarray]:
    return {name: cls == AGENT_CLASSES.index(name) for name in REPORTED_CLASSES}


def results_from_errors(records: EvaluationRecords, per_class: bool = True) -> dict:
    """-> ``results[method][block][view]`` (see tables.py): ``N=<n>`` cells (paper metrics),
    ``K=<k>`` cells (AV2 metrics) and ``top`` cells (the most probable mode's ADE/FDE, paper
    metrics layout), each with ``smoothness`` where computed and ``per_class``."""
    results: dict = {}
    for view, table in sorted(records.tables.items()):
        cls = table.meta_column("class_id")
        groups = {"all": np.ones(len(cls), bool)}
        if per_class:
            groups.update(_class_masks(cls))
        gt_sm = {k: table.column((GROUND_TRUTH, "future", k)) for k in SMOOTHNESS_KEYS} \
            if (GROUND_TRUTH, "future", SMOOTHNESS_KEYS[0]) in table.values else None
        for method, block in table.methods():
            if method == GROUND_TRUTH:
                continue
            cells = {}
            for group, m in groups.items():
                if block.startswith("N=") or block == "top":
                    cell = summarize(table.column((method, block, "minADE"))[m],
                                     table.column((method, block, "minFDE"))[m], view)
                else:
                    cell = forecasting_cell({k: table.column((method, block, k))[m]
                                             for k in ("minADE", "minFDE", "miss", "brier_minFDE")})
                    k = table.column((method, block, "num_modes"))[m]
                    cell["num_modes"] = int(k.max()) if k.size else 0  # 1 for a kinematic baseline
                if (method, block, SMOOTHNESS_KEYS[0]) in table.values:
                    cell["smoothness"] = smoothness_cell({k: table.column((method, block, k))[m] for k in SMOOTHNESS_KEYS},
                                                         {k: v[m] for k, v in gt_sm.items()} if gt_sm else None)
                cells[group] = cell
            out = cells.pop("all")
            if per_class:
                out["per_class"] = {"all": {k: v for k, v in out.items()}, **cells}
            results.setdefault(method, {}).setdefault(block, {})[view] = out
    return results


def success_curves(records: EvaluationRecords, view: str, eps_max: float, class_name: str | None = None
                   ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """label -> SR curve over FDE@4s in one view (optionally one class): the model at every N
    ("<method> N=<n>"), each baseline at N = 1 (its name)."""
    table = records.tables.get(view)
    if table is None:
        return {}
    cls = table.meta_column("class_id")
    m = np.ones(len(cls), bool) if class_name in (None, "all") else cls == AGENT_CLASSES.index(class_name)
    curves = {}
    blocks = {}
    for method, block in table.methods():
        if block.startswith("N="):
            blocks.setdefault(method, []).append(int(block[2:]))
    kinematic = {meth for meth, ns in blocks.items()
                 if all(np.array_equal(table.column((meth, f"N={n}", "minFDE")),
                                       table.column((meth, f"N={min(ns)}", "minFDE"))) for n in ns)}
    for method, ns in sorted(blocks.items()):
        for n in sorted(ns):
            if method in kinematic and n != min(ns):
                continue
            f = table.column((method, f"N={n}", "minFDE"))[m]
            label = method if method in kinematic else f"{method} N={n}"
            curves[label] = success_rate_curve(f[:, -1] if f.ndim == 2 else f, eps_max)
    return curves
