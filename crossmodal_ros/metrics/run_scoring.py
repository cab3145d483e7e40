"""Score recorded prediction runs (predict-bag, the demo, av2-score) with the same metrics module
and the same ground-truth association as ``crossmodal-eval``.

A run is a list of ``core.run_summary.CycleRecord``; several runs over the same recording (the
model and each baseline on the same cycles) are scored on the same rows: the (stamp, track)
pairs that every run predicted and whose true future is complete. Rows are grouped by the
branch the *first* run was on at that cycle (``lidar``, ``rgb``, ``motion_only``), which plays
the part of the view in ``metrics.evaluation``'s layout, so the result is
``results[method][block][branch]`` with the usual cells (``per_class`` included). Where the first
run's cycles say which agents their branch's own network did not serve (``CycleRecord.motion_only``:
an rgb cycle hands the agents the camera cannot see to the ``motion_only`` predictor), the others
are also scored as the view ``<branch>_own`` (``rgb_own``). The blocks are

- ``N=1``: the published most probable mode (mode 0) of every method; ``N=<n>``: best of the
  run's ``samples`` (its N raw draws, best by ADE at 4 s as the paper) when the cycles carry them;
- ``K=6``: AV2 metrics on the published modes with their probabilities (a kinematic baseline:
  one mode, probability 1), smoothness beside the true futures';
- ``served``: per branch (or view), the scored cycles counted by ``"<branch>: <backend>"``, so a
  row labelled with a model name says whether the model served it (a model run's
  ``motion_only`` cycles are served by constant velocity).

``truth`` is duck-typed (``data.truth_lookup.TruthLookup``): ``truth(track_id, stamp_ns)`` ->
(T, 2) odom future or None, ``truth.class_of(track_id, stamp_ns)`` -> class id or -1.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

import numpy as np

from crossmodal_ros.core.run_summary import CycleRecord
from crossmodal_ros.metrics.displacement import best_of_n, displacement_errors
from crossmodal_ros.metrics.evaluation import (
    GROUND_TRUTH,
    AgentTable,
    EvaluationRecords,
    add_smoothness,
    nan_safe,
    results_from_errors,
    score_modes,
)
from crossmodal_ros.metrics.forecasting import K_MODES

#: (track_id, stamp_ns, true future (T, 2), class id) -> keep the row?
RowFilter = Callable[[int, int, np.ndarray, int], bool]


def own_view(branch: str) -> str:
    """The view of a branch's rows that its own network served (``rgb_own``: the agents the camera
    branch predicted, not those it handed to the ``motion_only`` predictor)."""
    return f"{branch}_own"


def _rows(cycles: list[CycleRecord]) -> dict[tuple[int, int], tuple[CycleRecord, int]]:
    out = {}
    for c in cycles:
        if c.trajectories is None or c.track_ids is None:
            continue
        for k, tid in enumerate(c.track_ids):
            out[(int(c.stamp_ns), int(tid))] = (c, k)
    return out


def score_runs(runs: dict[str, list[CycleRecord]], truth, recording: str = "run", dt_s: float = 0.4, steps: int = 10,
               k_modes: int = K_MODES, row_filter: RowFilter | None = None, view: str | None = None,
               paths: dict | None = None) -> tuple[dict, EvaluationRecords]:
    """``runs``: method name -> its cycles (the first run's branches group the rows, or all rows go
    to one ``view`` when given). Returns ``(results, records)`` (see the module docstring);
    ``records`` holds the per-agent rows. ``paths``, when given, receives per view the rows'
    ``stamp_ns``, ``track_id``, ``class_id``, the true future ``truth`` (A, steps, 2) and each
    method's published most probable mode ``<method>`` (A, steps, 2) and, where the cycles carry
    samples, its first sample ``<method>/sample0`` (a learned model's z = 0 prediction), in the
    cycles' frame (metres), so that a reader can see *how* a method is wrong, not only by how much."""
    names = list(runs)
    if not names:
        return {}, EvaluationRecords()
    by_run = {name: _rows(cycles) for name, cycles in runs.items()}
    keys = sorted(set.intersection(*(set(r) for r in by_run.values())))
    per_branch: dict[str, list] = {}
    for stamp, tid in keys:
        fut = truth(tid, stamp)
        if fut is None:
            continue
        fut = np.asarray(fut, dtype=np.float64)[:steps]
        if fut.shape[0] < steps:
            continue
        first_cycle, first_k = by_run[names[0]][(stamp, tid)]
        # the tracker's class (what the predictors saw, as the datasets store it); else the truth's
        cls = int(first_cycle.class_ids[first_k]) if first_cycle.class_ids is not None else -1
        if cls < 0 and hasattr(truth, "class_of"):
            cls = truth.class_of(tid, stamp)
        if row_filter is not None and not row_filter(tid, stamp, fut, cls):
            continue
        row = (stamp, tid, fut, cls)
        per_branch.setdefault(view or first_cycle.branch, []).append(row)
        if view is None and first_cycle.motion_only is not None and not first_cycle.motion_only[first_k]:
            per_branch.setdefault(own_view(first_cycle.branch), []).append(row)
    records = EvaluationRecords()
    served: dict[tuple[str, str], Counter] = {}
    for branch, rows in sorted(per_branch.items()):
        table = records.tables.setdefault(branch, AgentTable())
        gt = np.stack([r[2] for r in rows])
        table.add_rows(np.array([recording] * len(rows), dtype=object), np.array([r[0] for r in rows], np.int64),
                       np.array([r[1] for r in rows], np.int64), np.array([r[3] for r in rows], np.int64))
        add_smoothness(table, GROUND_TRUTH, "future", gt)
        for name in names:
            cyc = [by_run[name][(r[0], r[1])] for r in rows]
            served[(name, branch)] = Counter(f"{c.branch}: {c.backend}" for c, _ in {id(c): (c, k) for c, k in cyc}.values())
            modes = _stack([np.asarray(c.trajectories[k], dtype=np.float64)[:, :steps] for c, k in cyc])
            probs = _stack([_probabilities(c, k) for c, k in cyc])
            has_samples = all(c.samples is not None for c, _ in cyc)
            blocks = {"N=1": modes[:, :1]}  # the published most probable mode
            samples = None
            if has_samples:
                samples = _stack([np.asarray(c.samples[k], dtype=np.float64)[:, :steps] for c, k in cyc])
                blocks[f"N={samples.shape[1]}"] = samples
            for block, draws in blocks.items():
                ade, fde = displacement_errors(draws, gt, dt_s)
                a, f, _ = best_of_n(nan_safe(ade), fde)
                table.add(name, block, "minADE", a)
                table.add(name, block, "minFDE", f)
            add_smoothness(table, name, "N=1", modes[:, 0])
            if paths is not None:
                out = paths.setdefault(branch, {"stamp_ns": table.meta_column("stamp_ns"),
                                                "track_id": table.meta_column("track_id"),
                                                "class_id": table.meta_column("class_id"), "truth": gt})
                out[name] = modes[:, 0]
                if samples is not None:  # a learned model's first sample is its z = 0 prediction
                    out[f"{name}/sample0"] = samples[:, 0]
            score_modes(table, name, modes[:, :k_modes], probs[:, :k_modes], gt, dt_s, k_modes)
    results = results_from_errors(records)
    for (name, branch), counts in served.items():
        results.setdefault(name, {}).setdefault("served", {})[branch] = dict(counts)
    return results, records


def _probabilities(c: CycleRecord, k: int) -> np.ndarray:
    if c.probabilities is not None:
        return np.asarray(c.probabilities[k], dtype=np.float64)
    m = np.asarray(c.trajectories[k]).shape[0]
    return np.full(m, 1.0 / m)


def _stack(arrays: list[np.ndarray]) -> np.ndarray:
    """Stack per-row arrays whose first axis (modes/samples) may differ, NaN-padding the shorter."""
    m = max(a.shape[0] for a in arrays)
    out = np.full((len(arrays), m) + arrays[0].shape[1:], np.nan)
    for i, a in enumerate(arrays):
        out[i, : a.shape[0]] = a
    return out
