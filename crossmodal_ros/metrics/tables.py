"""Result tables: JSON and Markdown.

JSON layout (scripts read it)::

    results[method]["N=<n>"][view] = {
        "minADE": {"1s": .., "2s": .., "3s": .., "4s": ..},
        "minFDE": {"1s": .., ...},
        "SR": {"1.0m": .., "1.5m": .., "2.0m": ..},   # frontal view: {"10px": .., "15px": .., "20px": ..}
        "count": int,
        "smoothness": {...},                              # bev, N=1 only (see below)
        "per_class": {"all" | class_name: {same keys, no per_class}},   # optional
    }
    results[method]["K=6"]["bev"] = {                     # AV2 metrics on 6 published modes
        "minADE": {"1s": .., ...}, "minFDE": {..}, "MR": {..}, "brier_minFDE": {..},
        "count": int, "num_modes": 6,
        "smoothness": {"second_difference_m_per_step2": .., "heading_change_rad_per_step": ..,
                       "ground_truth": {same two keys, the true futures of the same agents}},
        "per_class": {...},
    }

``method`` is the variant name or a baseline (``constant_velocity``, ``kalman_cv``,
``kalman_ctrv``, ``lane_following``); ``view`` is ``bev`` (metres) or ``frontal`` (pixels).
Means are over agents; a cell with no agents has ``None`` values and count 0.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from crossmodal_ros.metrics.displacement import HORIZONS_S, horizon_label
from crossmodal_ros.metrics.success_rate import SR_THRESHOLDS_M, success_rate

#: Success-rate thresholds per view (view units) and their key suffix.
SR_THRESHOLDS: dict[str, tuple[tuple[float, ...], str]] = {
    "bev": (SR_THRESHOLDS_M, "m"),
    "frontal": ((10.0, 15.0, 20.0), "px"),
}


def sr_key(threshold: float, unit: str) -> str:
    """1.0, "m" -> "1.0m"; 10.0, "px" -> "10px"."""
    return f"{threshold:.1f}{unit}" if unit == "m" else f"{threshold:g}{unit}"


def summarize(min_ade: np.ndarray, min_fde: np.ndarray, view: str,
              horizons_s: tuple[float, ...] = HORIZONS_S) -> dict[str, Any]:
    """Per-agent (K, H) best-of-N errors -> one table cell (means over agents)."""
    thresholds, unit = SR_THRESHOLDS.get(view, SR_THRESHOLDS["bev"])  # a run's branches are metres
    count = int(min_ade.shape[0])

    def mean(x: np.ndarray) -> float | None:
        return float(np.mean(x)) if x.size else None

    return {
        "minADE": {horizon_label(t): mean(min_ade[:, i]) for i, t in enumerate(horizons_s)},
        "minFDE": {horizon_label(t): mean(min_fde[:, i]) for i, t in enumerate(horizons_s)},
        "SR": {sr_key(e, unit): (success_rate(min_fde[:, -1], e) if count else None) for e in thresholds},
        "count": count,
    }


def _mean(x: np.ndarray) -> float | None:
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)] if x.ndim == 1 else x
    return float(np.mean(x)) if x.size else None


def forecasting_cell(per_agent: dict[str, np.ndarray], horizons_s: tuple[float, ...] = HORIZONS_S) -> dict[str, Any]:
    """Per-agent (A, H) ``minADE``, ``minFDE``, ``miss``, ``brier_minFDE`` -> one K-mode cell
    (means over agents; ``miss`` becomes ``MR``)."""
    names = {"minADE": "minADE", "minFDE": "minFDE", "miss": "MR", "brier_minFDE": "brier_minFDE"}
    count = int(per_agent["minFDE"].shape[0])
    cell: dict[str, Any] = {out: {horizon_label(t): (_mean(per_agent[k][:, i]) if count else None)
                                  for i, t in enumerate(horizons_s)} for k, out in names.items()}
    cell["count"] = count
    return cell


def smoothness_cell(per_agent: dict[str, np.ndarray], ground_truth: dict[str, np.ndarray] | None = None
                    ) -> dict[str, Any]:
    """Per-agent smoothness (A,) -> means over agents where defined (and the ground truth's)."""
    cell: dict[str, Any] = {k: _mean(v) for k, v in per_agent.items()}
    if ground_truth is not None:
        cell["ground_truth"] = {k: _mean(v) for k, v in ground_truth.items()}
    return cell


def write_json(results: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2, sort_keys=True))
    return path


def write_evaluation(results: dict[str, Any], per_agent: dict[str, np.ndarray], path: str | Path) -> Path:
    """``results`` as JSON at ``path`` and the per-agent errors (``EvaluationRecords.to_npz_arrays()``)
    beside it with the suffix ``.npz``, where ``crossmodal-compare`` looks for them."""
    path = write_json(results, path)
    np.savez_compressed(path.with_suffix(".npz"), **per_agent)
    return path


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _blocks(by_block: dict[str, Any], prefix: str) -> list[tuple[str, Any]]:
    return sorted(((k, v) for k, v in by_block.items() if isinstance(v, dict) and k.startswith(prefix)),
                  key=lambda kv: int(kv[0].split("=")[1]))


def _methods(results: dict[str, Any]) -> list[str]:
    return [m for m in results if not m.startswith("_") and isinstance(results[m], dict)]


def per_class_markdown(results: dict[str, Any], view: str = "bev", horizon: str = "4s") -> str:
    """The headline table: per class (all first), each method's single-trajectory FDE (N = 1),
    its best of the largest N, and the AV2 metrics on K modes, all at ``horizon``; the best value
    of each column within a class in bold (so a baseline that beats the model shows)."""
    methods = _methods(results)
    n_blocks = sorted({k for m in methods for k, _ in _blocks(results[m], "N=")}, key=lambda k: int(k[2:]))
    k_blocks = sorted({k for m in methods for k, _ in _blocks(results[m], "K=")})
    if not n_blocks:
        return ""
    n_max = n_blocks[-1]
    k_key = k_blocks[0] if k_blocks else None
    classes: list[str] = []
    for m in methods:
        for key, cell in _blocks(results[m], "N="):
            for c in (cell.get(view) or {}).get("per_class", {"all": None}):
                if c not in classes:
                    classes.append(c)
    order = ("all", "car", "truck", "bus", "pedestrian", "cyclist")
    classes.sort(key=lambda c: order.index(c) if c in order else len(order))
    kk = k_key.split("=")[1] if k_key else "K"
    lines = [(f"| agents | method | ADE / FDE@{horizon} N=1 | minFDE@{horizon} N={n_max[2:]} | "
              f"minADE_{kk} / minFDE_{kk}@{horizon} | MR_{kk}@{horizon} (2 m) | brier-minFDE_{kk}@{horizon} | count |"),
             "|---|---|---|---|---|---|---|---|"]
    def cell_of(method: str, block: str | None, c: str):
        cell = (results[method].get(block) or {}).get(view) if block else None
        if cell is None:
            return None
        by_class = cell.get("per_class")
        if by_class is None:
            return cell if c == "all" else None
        return by_class.get(c)

    def bold_if(v: float | None, best: float | None, digits: int = 2) -> str:
        text = _fmt(v, digits)
        return f"**{text}**" if v is not None and best is not None and round(v, digits) == round(best, digits) else text

    for c in classes:
        rows = []
        for m in methods:
            n1, nn, kc = cell_of(m, "N=1", c), cell_of(m, n_max, c), cell_of(m, k_key, c)
            if n1 is not None and n1.get("count"):
                rows.append((m, n1, nn, kc))

        def best(values):
            values = [v for v in values if v is not None]
            return min(values) if values else None

        b_fde = best(r[1]["minFDE"][horizon] for r in rows)
        b_nn = best(r[2]["minFDE"][horizon] for r in rows if r[2])
        b_k = best(r[3]["minFDE"][horizon] for r in rows if r[3])
        b_brier = best(r[3]["brier_minFDE"][horizon] for r in rows if r[3])
        b_mr = best(r[3]["MR"][horizon] for r in rows if r[3])
        for m, n1, nn, kc in rows:
            k_txt = (f"{_fmt(kc['minADE'][horizon])} / {bold_if(kc['minFDE'][horizon], b_k)} | "
                     f"{bold_if(kc['MR'][horizon], b_mr, 3)} | {bold_if(kc['brier_minFDE'][horizon], b_brier)}") \
                if kc else "- | - | -"
            lines.append(f"| {c} | {m} | {_fmt(n1['minADE'][horizon])} / {bold_if(n1['minFDE'][horizon], b_fde)} | "
                         f"{bold_if(nn['minFDE'][horizon], b_nn) if nn else '-'} | {k_txt} | {n1['count']} |")
    return "\n".join(lines)


def smoothness_markdown(results: dict[str, Any], view: str = "bev") -> str:
    """Smoothness of each method's N = 1 trajectory and K modes beside the true futures'."""
    lines = [("| method | trajectories | 2nd difference (m/step^2) | heading change (rad/step) | "
              "true futures: 2nd difference | true futures: heading change |"), "|---|---|---|---|---|---|"]
    for m in _methods(results):
        for block, by_view in _blocks(results[m], "N=") + _blocks(results[m], "K="):
            sm = (by_view.get(view) or {}).get("smoothness")
            if not sm:
                continue
            gt = sm.get("ground_truth") or {}
            lines.append(f"| {m} | {block} | {_fmt(sm['second_difference_m_per_step2'], 3)} | "
                         f"{_fmt(sm['heading_change_rad_per_step'], 3)} | {_fmt(gt.get('second_difference_m_per_step2'), 3)} | "
                         f"{_fmt(gt.get('heading_change_rad_per_step'), 3)} |")
    return "\n".join(lines) if len(lines) > 2 else ""


def results_to_markdown(results: dict[str, Any]) -> str:
    """Per view: the per-class headline table (bev), rows method x N (minADE / minFDE at each
    horizon and SR), the K-mode AV2 table and the smoothness table."""
    methods = _methods(results)
    views = sorted({view for m in methods for _, cell in _blocks(results[m], "N=") for view in cell})
    lines: list[str] = []
    for view in views:
        unit = "px" if view == "frontal" else "m"
        if view != "frontal":
            head = per_class_markdown(results, view)
            if head:
                lines += [f"### {view} view, per class (m)", "", head, ""]
        rows = [(method, n_key, cell[view]) for method in methods
                for n_key, cell in _blocks(results[method], "N=") if view in cell]
        if not rows:
            continue
        horizons = list(rows[0][2]["minADE"])
        srs = list(rows[0][2]["SR"])
        lines.append(f"### {view} view (ADE / FDE in {unit})")
        lines.append("")
        lines.append("| method | N | " + " | ".join(horizons) + " | " + " | ".join(f"SR@{s}" for s in srs) + " | count |")
        lines.append("|---|---|" + "---|" * (len(horizons) + len(srs) + 1))
        for method, n_key, cell in rows:
            ade_fde = [f"{_fmt(cell['minADE'][h])} / {_fmt(cell['minFDE'][h])}" for h in horizons]
            sr = [_fmt(cell["SR"][s], 3) for s in srs]
            lines.append(f"| {method} | {n_key.split('=')[1]} | " + " | ".join(ade_fde) + " | " + " | ".join(sr)
                         + f" | {cell['count']} |")
        lines.append("")
        k_rows = [(method, k_key, cell[view]) for method in methods
                  for k_key, cell in _blocks(results[method], "K=") if view in cell]
        if k_rows:
            lines += [f"### {view} view, K published modes (AV2 metrics, {unit}; MR: minFDE > 2 m)", "",
                      "| method | K | " + " | ".join(f"minADE / minFDE / MR / brier @{h}" for h in horizons) + " | count |",
                      "|---|---|" + "---|" * (len(horizons) + 1)]
            for method, k_key, cell in k_rows:
                vals = [f"{_fmt(cell['minADE'][h])} / {_fmt(cell['minFDE'][h])} / {_fmt(cell['MR'][h], 3)} / "
                        f"{_fmt(cell['brier_minFDE'][h])}" for h in horizons]
                lines.append(f"| {method} | {cell.get('num_modes', k_key.split('=')[1])} | " + " | ".join(vals)
                             + f" | {cell['count']} |")
            lines.append("")
        sm = smoothness_markdown(results, view)
        if sm:
            lines += [f"### {view} view, smoothness", "", sm, ""]
    served = served_markdown(results)
    if served:
        lines += ["### what served the scored rows (cycles per backend)", "", served, ""]
    return "\n".join(lines)


def served_markdown(results: dict[str, Any]) -> str:
    """Rows method x branch: which backends produced the scored cycles (``results[m]["served"]``)."""
    lines = ["| method | branch | cycles per backend |", "|---|---|---|"]
    for m in _methods(results):
        for branch, counts in sorted((results[m].get("served") or {}).items()):
            lines.append(f"| {m} | {branch} | " + ", ".join(f"{b}: {n}" for b, n in sorted(counts.items())) + " |")
    return "\n".join(lines) if len(lines) > 2 else ""


def write_markdown(results: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(results_to_markdown(results))
    return path
