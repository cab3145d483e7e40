"""Result tables: JSON and Markdown.

JSON layout (scripts read it)::

    results[method]["N=<n>"][view] = {
        "minADE": {"1s": .., "2s": .., "3s": .., "4s": ..},
        "minFDE": {"1s": .., ...},
        "SR": {"1.0m": .., "1.5m": .., "2.0m": ..},   # frontal view: {"10px": .., "15px": .., "20px": ..}
        "count": int,
        "per_class": {class_name: {same keys, no per_class}},   # optional
    }

``method`` is the variant name or ``constant_velocity``; ``view`` is ``bev`` (metres) or
``frontal`` (pixels).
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
    thresholds, unit = SR_THRESHOLDS[view]
    count = int(min_ade.shape[0])

    def mean(x: np.ndarray) -> float | None:
        return float(np.mean(x)) if x.size else None

    return {
        "minADE": {horizon_label(t): mean(min_ade[:, i]) for i, t in enumerate(horizons_s)},
        "minFDE": {horizon_label(t): mean(min_fde[:, i]) for i, t in enumerate(horizons_s)},
        "SR": {sr_key(e, unit): (success_rate(min_fde[:, -1], e) if count else None) for e in thresholds},
        "count": count,
    }


def write_json(results: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=2, sort_keys=True))
    return path


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def results_to_markdown(results: dict[str, Any]) -> str:
    """One table per view: rows method x N, columns minADE / minFDE at each horizon and SR."""
    views = sorted({view for m in results.values() for n in m.values() for view in n})
    lines: list[str] = []
    for view in views:
        unit = "m" if view == "bev" else "px"
        rows = [(method, n_key, cell[view]) for method, by_n in results.items()
                for n_key, cell in sorted(by_n.items(), key=lambda kv: int(kv[0].split("=")[1])) if view in cell]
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
    return "\n".join(lines)


def write_markdown(results: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(results_to_markdown(results))
    return path
