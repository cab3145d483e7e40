"""Choose the Kalman baselines' per-class noise on a training split and write ``config/kalman_noise.yaml``.

    python -m crossmodal_ros.tools.fit_kalman --data datasets/corpus_v2/train --out config/kalman_noise.yaml

Procedure (docs/evaluation.md), per class, on the training split only:

1. The forecast of either filter depends on the noise only through the ratios of the process
   noise densities to the measurement variance (scaling every covariance by c scales P and S by
   c and leaves the gain unchanged). So the ratios are searched on a log grid (CV: ``q / r^2``;
   CTRV: ``q_a / r^2`` x ``q_w / r^2``), minimising the mean FDE at 4 s of the agents with a
   valid past and a complete 4 s future (the evaluated agents).
2. The scale ``r`` (measurement std) then follows in closed form by maximum likelihood of the
   innovations at the chosen ratios: run with ``r = 1``, ``r^2 = sum(nu^T S^-1 nu) / (2 M)``
   over all M position updates; ``q = ratio * r^2``.

Classes with fewer than ``--min-agents`` agents take the values fitted on all agents pooled
(so do ``unknown`` agents). The grid, the data, the counts and each class's objective are
written under ``fit`` in the YAML.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np
import yaml

from crossmodal_ros.core.kalman_ctrv import MODEL as CTRV_MODEL
from crossmodal_ros.core.kalman_cv import MODEL as CV_MODEL
from crossmodal_ros.core.kalman_filter import filter_window, forecast
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.metrics.displacement import displacement_errors

LOG = logging.getLogger("crossmodal_ros.tools.fit_kalman")
FIELDS = ("bev_past_m", "past_valid", "bev_future_m", "future_valid", "class_ids")
CV_RATIOS = tuple(float(v) for v in np.logspace(-5, 3, 33))
CTRV_ACCEL_RATIOS = tuple(float(v) for v in np.logspace(-5, 3, 17))
CTRV_YAW_RATIOS = tuple(float(v) for v in np.logspace(-5, 2, 15))
POOLED = "all"


def load_agents(root: str | Path, max_samples: int = 0) -> dict[str, np.ndarray]:
    """Evaluated agents of a dataset (valid past, complete future): ``past`` (A, T_obs, 2),
    ``valid`` (A, T_obs), ``future`` (A, T_pred, 2), ``class_ids`` (A,), and ``dt_s``.
    ``max_samples`` > 0 keeps that many windows, evenly spread over the split."""
    from tqdm import tqdm

    from crossmodal_ros.data.dataset import TrajectoryDataset

    data = TrajectoryDataset(root, fields=FIELDS)
    idx = np.arange(len(data))
    if max_samples and len(idx) > max_samples:
        idx = np.unique(np.linspace(0, len(idx) - 1, max_samples).round().astype(int))
    parts = {k: [] for k in ("past", "valid", "future", "class_ids")}
    for i in tqdm(idx, desc="windows", unit="win"):
        s = data[int(i)]
        keep = s["past_valid"].any(1) & s["future_valid"].all(1)
        parts["past"].append(s["bev_past_m"][keep])
        parts["valid"].append(s["past_valid"][keep])
        parts["future"].append(s["bev_future_m"][keep])
        parts["class_ids"].append(s["class_ids"][keep])
    out = {k: np.concatenate(v) for k, v in parts.items()}
    out["dt_s"] = data.inputs_config.dt_s
    out["windows"] = len(idx)
    return out


def fde4(model, agents: dict, params: np.ndarray, meas_std: float = 1.0, innovations: dict | None = None
         ) -> np.ndarray:
    """Per-agent FDE at 4 s of ``model`` with process-noise ``params`` (p,) for every agent."""
    a = len(agents["class_ids"])
    state, _, last = filter_window(model, agents["past"], agents["valid"], agents["dt_s"], np.full(a, meas_std),
                                   np.tile(np.asarray(params, dtype=np.float64), (a, 1)), innovations)
    pred = forecast(model, state, last, agents["past"].shape[1], agents["dt_s"], agents["future"].shape[1])
    _, fde = displacement_errors(pred, agents["future"], agents["dt_s"], (4.0,))
    return fde[:, 0, 0]


def class_groups(class_ids: np.ndarray, min_agents: int) -> dict[str, np.ndarray]:
    groups = {POOLED: np.ones(len(class_ids), bool)}
    for i, name in enumerate(AGENT_CLASSES):
        m = class_ids == i
        if m.sum() >= min_agents and name != "unknown":
            groups[name] = m
    return groups


def fit(agents: dict, min_agents: int = 50, cv_ratios: tuple[float, ...] = CV_RATIOS,
        ctrv_accel_ratios: tuple[float, ...] = CTRV_ACCEL_RATIOS,
        ctrv_yaw_ratios: tuple[float, ...] = CTRV_YAW_RATIOS) -> dict:
    """The YAML content (see the module docstring)."""
    CV_RATIOS, CTRV_ACCEL_RATIOS, CTRV_YAW_RATIOS = cv_ratios, ctrv_accel_ratios, ctrv_yaw_ratios
    from tqdm import tqdm

    groups = class_groups(agents["class_ids"], min_agents)
    grids = {"kalman_cv": [(r,) for r in CV_RATIOS],
             "kalman_ctrv": [(ra, rw) for ra in CTRV_ACCEL_RATIOS for rw in CTRV_YAW_RATIOS]}
    models = {"kalman_cv": CV_MODEL, "kalman_ctrv": CTRV_MODEL}
    out: dict = {"fit": {"procedure": "per class: grid search of the process/measurement noise ratios minimising "
                                      "mean FDE@4s, then the measurement std by maximum likelihood of the "
                                      "innovations (closed form); docs/evaluation.md",
                         "agents": {g: int(m.sum()) for g, m in groups.items()},
                         "grid": {"kalman_cv_q_over_r2": list(CV_RATIOS),
                                  "kalman_ctrv_qa_over_r2": list(CTRV_ACCEL_RATIOS),
                                  "kalman_ctrv_qw_over_r2": list(CTRV_YAW_RATIOS)},
                         "objective_fde4_m": {}, "at_grid_edge": [], "pooled_for": []}}
    for name, grid in grids.items():
        scores = np.zeros((len(grid), len(groups)))
        for j, ratios in enumerate(tqdm(grid, desc=name, unit="grid point")):
            f = fde4(models[name], agents, np.asarray(ratios))
            scores[j] = [float(np.nanmean(f[m])) for m in groups.values()]
        chosen = {}
        for g_i, (group, m) in enumerate(groups.items()):
            best = int(np.nanargmin(scores[:, g_i]))
            ratios = np.asarray(grid[best])
            sub = {k: (v[m] if isinstance(v, np.ndarray) else v) for k, v in agents.items()}
            inn: dict = {}
            fde4(models[name], sub, ratios, 1.0, inn)
            r2 = float(inn["nis"].sum() / max(2 * inn["updates"].sum(), 1))
            r = float(np.sqrt(r2))
            cell = {"accel_psd_m2ps3": float(ratios[0] * r2), "meas_std_m": r}
            if name == "kalman_ctrv":
                cell["yaw_accel_psd_rad2ps3"] = float(ratios[1] * r2)
            chosen[group] = cell
            axes = [CV_RATIOS] if name == "kalman_cv" else [CTRV_ACCEL_RATIOS, CTRV_YAW_RATIOS]
            if any(v in (ax[0], ax[-1]) for v, ax in zip(ratios, axes)):
                out["fit"]["at_grid_edge"].append(f"{name}/{group}")
            out["fit"]["objective_fde4_m"][f"{name}/{group}"] = float(scores[best, g_i])
            LOG.info("%s %s: ratios %s, r %.3f m, FDE@4s %.3f m (%d agents)", name, group, ratios.tolist(), r,
                     scores[best, g_i], int(m.sum()))
        out[name] = {}
        for cls in AGENT_CLASSES:
            if cls not in chosen:
                out["fit"]["pooled_for"].append(f"{name}/{cls}")
            out[name][cls] = {k: float(f"{v:.6g}") for k, v in chosen.get(cls, chosen[POOLED]).items()}
    out["fit"]["pooled_for"] = sorted(set(out["fit"]["pooled_for"]))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="fit_kalman", description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, help="training split (a crossmodal-dataset directory)")
    p.add_argument("--out", required=True, help="output YAML (config/kalman_noise.yaml)")
    p.add_argument("--max-samples", type=int, default=0, help="windows used, evenly spread (0 = all)")
    p.add_argument("--min-agents", type=int, default=50, help="fewer agents of a class: pooled values")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[fit_kalman] %(message)s")
    agents = load_agents(args.data, args.max_samples)
    result = fit(agents, args.min_agents)
    result["fit"].update({"data": str(args.data), "windows": int(agents["windows"]),
                          "command": f"python -m crossmodal_ros.tools.fit_kalman --data {args.data} --out {args.out}"
                                     + (f" --max-samples {args.max_samples}" if args.max_samples else "")})
    header = ("# Per-class noise of the Kalman baselines (core/kalman_noise.py), chosen on a training split by\n"
              "# crossmodal_ros/tools/fit_kalman.py (procedure: docs/evaluation.md). Regenerate, do not hand-edit.\n")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(header + yaml.safe_dump(result, sort_keys=False))
    print(yaml.safe_dump({k: v for k, v in result.items() if k != "fit"}, sort_keys=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
