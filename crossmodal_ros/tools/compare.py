"""Paired comparison of two evaluations with a recording-level bootstrap: ``crossmodal-compare A.json B.json``.

    crossmodal-compare A.json B.json [--metric minFDE --horizon 4s --by class] [--unit recording|track]
                       [--method-a M --method-b M] [--block-a N=1 --block-b N=1] [--json OUT --markdown OUT]

Reads the per-agent errors saved beside each JSON (same path, ``.npz``: written by
``crossmodal-eval``, ``evaluate_eth_ucy``, ``av2-score`` and ``crossmodal-predict-bag --json``; a
comma-joined list of JSONs is read as one evaluation, e.g. one replay per recording), pairs the rows of method A in A.json
with those of method B in B.json by (recording, stamp, track id), and reports the mean of A - B
over the paired agents with a 95 % interval from ``scipy.stats.bootstrap`` (BCa) that resamples
whole recordings (windows of one recording overlap in time and share agents, so agents are
not independent). With ``--unit track`` it resamples whole tracks instead (every window of one
agent together): for a real log, which is one recording, that is the interval there is, and it is
narrower than a recording-level one would be, since the agents of one log share its streets and
its traffic. Negative = A has the smaller error. ``A.json`` may equal ``B.json`` to compare
two methods of one evaluation.

Metrics: ``minADE``, ``minFDE`` (block ``N=<n>``, default ``N=1``; or ``K=6``), ``MR`` and
``brier_minFDE`` (block ``K=6``). ``--horizon final``: the last stored horizon, e.g. the 4.8 s of
``evaluate_eth_ucy``, whose files hold only that one. Markdown and JSON out.

Groups: "all", and with ``--by class`` each class, with ``--by jitter --data D`` each bin of the
agents' observed-track jitter (``metrics.history_jitter``, read from the dataset D the
evaluations ran on): where on the range from annotation-clean to noisy tracks a method wins.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.stats import bootstrap

from crossmodal_ros.core.predictor import BASELINE_PREDICTORS
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.metrics.displacement import HORIZONS_S, horizon_label
from crossmodal_ros.metrics.history_jitter import bin_names, history_jitter_m, jitter_bin_labels

#: ``--horizon`` for the last stored horizon.
FINAL = "final"

BASELINE_NAMES = (*BASELINE_PREDICTORS, "lane_following")
K_ONLY = {"MR": "miss", "brier_minFDE": "brier_minFDE"}
UNITS = ("recording", "track")


def row_key(recording: str, stamp_ns: int, track_id: int) -> str:
    """The key that pairs one agent's rows across evaluations (and with ``dataset_jitter``)."""
    return f"{recording}|{int(stamp_ns)}|{int(track_id)}"


def evaluation_files(json_paths: str | Path) -> list[Path]:
    """The evaluations named by one argument: a JSON path, or several joined by commas (one
    replay's file per recording, read as one evaluation)."""
    return [Path(p) for p in str(json_paths).split(",") if p]


def load_rows(json_paths: str | Path, method: str, block: str, metric: str, view: str) -> dict:
    """Per-agent values of one method's metric: ``keys`` (A,) of (recording, stamp, track),
    ``values`` (A, H), ``class_id`` (A,), ``recording`` (A,), ``track_id`` (A,); the rows of every
    file of ``json_paths`` (``evaluation_files``) in turn."""
    parts = [_load_rows(p, method, block, metric, view) for p in evaluation_files(json_paths)]
    if not parts:
        raise FileNotFoundError(f"no evaluation named by {json_paths!r}")
    return {k: np.concatenate([part[k] for part in parts]) for k in parts[0]}


def _load_rows(json_path: Path, method: str, block: str, metric: str, view: str) -> dict:
    npz = json_path.with_suffix(".npz")
    if not npz.is_file():
        raise FileNotFoundError(f"{npz}: no per-agent errors beside {json_path}")
    with np.load(npz, allow_pickle=False) as data:
        key = f"{view}/{method}/{block}/{K_ONLY.get(metric, metric)}"
        if key not in data.files:
            have = sorted({"/".join(k.split("/")[1:3]) for k in data.files if k.count("/") == 3 and k.startswith(view + "/")})
            raise KeyError(f"{npz}: no {key}; methods/blocks there: {have}")
        rec = data[f"{view}/recording"].astype(str)
        stamp, track, cls = data[f"{view}/stamp_ns"], data[f"{view}/track_id"], data[f"{view}/class_id"]
        values = np.asarray(data[key], dtype=np.float64)
    keys = [row_key(r, s, t) for r, s, t in zip(rec, stamp, track)]
    return {"keys": np.asarray(keys), "values": values, "class_id": cls, "recording": rec, "track_id": track}


def methods_in(json_paths: str | Path) -> list[str]:
    data = json.loads(evaluation_files(json_paths)[0].read_text())
    return [m for m in data if not m.startswith("_")]


def paired_difference(a: np.ndarray, b: np.ndarray, recording: np.ndarray, resamples: int = 9999,
                      seed: int = 0, confidence: float = 0.95) -> dict:
    """Mean of ``a - b`` over agents and its bootstrap interval resampling recordings (not agents):
    the statistic of a resample is sum(a - b) / count over the agents of the drawn recordings."""
    d = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    ok = np.isfinite(d)
    d, recording = d[ok], np.asarray(recording)[ok]
    names, inv = np.unique(recording, return_inverse=True)
    sums = np.bincount(inv, weights=d, minlength=len(names))
    counts = np.bincount(inv, minlength=len(names)).astype(np.float64)
    out = {"difference": float(d.mean()) if d.size else None, "mean_a": float(np.asarray(a)[ok].mean()) if d.size else None,
           "mean_b": float(np.asarray(b)[ok].mean()) if d.size else None, "agents": int(d.size),
           "recordings": len(names), "ci_low": None, "ci_high": None, "confidence": confidence}
    if len(names) < 2 or np.allclose(sums / np.maximum(counts, 1), (sums / np.maximum(counts, 1))[0]):
        return out  # no spread between recordings: no interval to give

    def statistic(idx, axis=-1):
        idx = idx.astype(np.int64)
        return sums[idx].sum(axis=axis) / counts[idx].sum(axis=axis)

    res = bootstrap((np.arange(len(names), dtype=np.float64),), statistic, n_resamples=resamples,
                    confidence_level=confidence, method="BCa", vectorized=True, random_state=np.random.default_rng(seed))
    low, high = res.confidence_interval
    if not (np.isfinite(low) and np.isfinite(high)):  # BCa can fail on tiny samples: percentile instead
        res = bootstrap((np.arange(len(names), dtype=np.float64),), statistic, n_resamples=resamples,
                        confidence_level=confidence, method="percentile", vectorized=True,
                        random_state=np.random.default_rng(seed))
        low, high = res.confidence_interval
    out["ci_low"], out["ci_high"] = float(low), float(high)
    return out


def dataset_jitter(data_dir: str | Path) -> dict[str, float]:
    """``row_key`` -> the observed track's jitter
    (m per step^2; NaN without three consecutive observed steps) for every agent of the dataset in ``data_dir``."""
    from crossmodal_ros.data.dataset import TrajectoryDataset

    ds = TrajectoryDataset(data_dir, fields=("bev_past_m", "past_valid", "track_ids", "stamp_ns"))
    out = {}
    for i, entry in enumerate(ds.samples):
        s = ds[i]
        jitter = history_jitter_m(s["bev_past_m"], s["past_valid"])
        for track, j in zip(s["track_ids"], jitter):
            out[row_key(entry["bag"], s["stamp_ns"], track)] = float(j)
    return out


def compare(a_json: str, b_json: str, method_a: str, method_b: str, metric: str, horizon: str, block_a: str,
            block_b: str, view: str = "bev", by_class: bool = False, resamples: int = 9999, seed: int = 0,
            jitter: dict[str, float] | None = None, unit: str = "recording", view_b: str | None = None) -> dict:
    """The comparison (see the module docstring) as a dict, one entry per group ("all", classes
    with ``by_class``, bins of the observed-track jitter with ``jitter`` from ``dataset_jitter``);
    ``unit``: what the bootstrap resamples, ``recording`` or ``track`` (a recording's track);
    ``view_b``: B's view when it differs from A's (two replays of one recording on other branches)."""
    if unit not in UNITS:
        raise ValueError(f"unknown bootstrap unit {unit!r}; choose from {UNITS}")
    h = -1 if horizon == FINAL else [horizon_label(t) for t in HORIZONS_S].index(horizon)
    ra = load_rows(a_json, method_a, block_a, metric, view)
    rb = load_rows(b_json, method_b, block_b, metric, view_b or view)
    common, ia, ib = np.intersect1d(ra["keys"], rb["keys"], return_indices=True)
    if common.size == 0:
        raise ValueError("the two evaluations share no (recording, stamp, track) rows: not the same targets")
    va, vb = ra["values"][ia], rb["values"][ib]
    va, vb = (va[:, h], vb[:, h]) if va.ndim == 2 else (va, vb)
    rec, cls = ra["recording"][ia], ra["class_id"][ia]
    if unit == "track":
        rec = np.char.add(np.char.add(rec, "|"), ra["track_id"][ia].astype(str))
    groups = {"all": np.ones(len(common), bool)}
    if by_class:
        groups.update({c: cls == i for i, c in enumerate(AGENT_CLASSES) if (cls == i).any()})
    if jitter is not None:
        labels = jitter_bin_labels(np.array([jitter.get(k, np.nan) for k in common]))
        groups.update({f"jitter {b} m": labels == b for b in bin_names() if (labels == b).any()})
    out = {"a": {"json": str(a_json), "method": method_a, "block": block_a},
           "b": {"json": str(b_json), "method": method_b, "block": block_b},
           "metric": metric, "horizon": horizon, "view": view, "view_b": view_b or view, "paired_agents": len(common),
           "unpaired": {"a": int(len(ra["keys"]) - len(common)), "b": int(len(rb["keys"]) - len(common))},
           "bootstrap": {"unit": unit, "method": "BCa", "resamples": resamples, "seed": seed}, "groups": {}}
    for g, m in groups.items():
        out["groups"][g] = paired_difference(va[m], vb[m], rec[m], resamples, seed)
    return out


def _files_text(json_paths: str) -> str:
    files = evaluation_files(json_paths)
    return str(files[0]) if len(files) == 1 else f"{len(files)} files, {files[0]} ... {files[-1].name}"


def to_markdown(result: dict) -> str:
    a, b = result["a"], result["b"]
    la, lb = f"{a['method']} {a['block']}", f"{b['method']} {b['block']}"
    units = {"recording": "recordings", "track": "tracks"}[result["bootstrap"]["unit"]]
    views = result["view"] if result.get("view_b", result["view"]) == result["view"] else f"{result['view']} / {result['view_b']}"
    lines = [(f"{result['metric']}@{result['horizon']} ({views}), A = {la} ({_files_text(a['json'])}), "
              f"B = {lb} ({_files_text(b['json'])}); 95 % interval: bootstrap over {units}"), "",
             f"| agents | A | B | A - B | 95 % interval | {units} | paired agents |", "|---|---|---|---|---|---|---|"]

    def f(v, d=3):
        return "-" if v is None else f"{v:.{d}f}"

    for g, r in result["groups"].items():
        ci = f"[{f(r['ci_low'])}, {f(r['ci_high'])}]" if r["ci_low"] is not None else "-"
        lines.append(f"| {g} | {f(r['mean_a'])} | {f(r['mean_b'])} | {f(r['difference'])} | {ci} | "
                     f"{r['recordings']} | {r['agents']} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crossmodal-compare", description=__doc__.splitlines()[0])
    p.add_argument("a_json", help="A's evaluation JSON (several joined by commas: read as one)")
    p.add_argument("b_json", help="B's, the same way")
    p.add_argument("--metric", default="minFDE", choices=["minADE", "minFDE", "MR", "brier_minFDE"])
    p.add_argument("--horizon", default="4s", choices=[horizon_label(t) for t in HORIZONS_S] + [FINAL],
                   help="final = the last horizon stored (ETH/UCY: its 4.8 s)")
    p.add_argument("--by", default=None, choices=["class", "jitter"],
                   help="also per class, or per bin of the observed tracks' jitter (needs --data)")
    p.add_argument("--data", default=None, help="the dataset both evaluations ran on (for --by jitter)")
    p.add_argument("--method-a", default=None, help="default: A's first non-baseline method")
    p.add_argument("--method-b", default=None, help="default: the same name in B, or constant_velocity within one file")
    p.add_argument("--block-a", default=None, help="N=<n> or K=6 (default N=1; K=6 for MR/brier)")
    p.add_argument("--block-b", default=None)
    p.add_argument("--view", default="bev", help="the view (crossmodal-predict-bag: the branch) whose rows are compared")
    p.add_argument("--view-b", default=None, help="B's view, where it differs (default: --view)")
    p.add_argument("--unit", default="recording", choices=UNITS,
                   help="what the bootstrap resamples: whole recordings (default) or whole tracks (one real log)")
    p.add_argument("--resamples", type=int, default=9999)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None, help="write the comparison JSON here")
    p.add_argument("--markdown", default=None, help="write the Markdown here")
    args = p.parse_args(argv)
    try:
        in_a = methods_in(args.a_json)
        method_a = args.method_a or next((m for m in in_a if m not in BASELINE_NAMES), in_a[0])
        same_file = Path(args.a_json).resolve() == Path(args.b_json).resolve()
        method_b = args.method_b or ("constant_velocity" if same_file else method_a)
        default_block = "K=6" if args.metric in K_ONLY else "N=1"
        if args.by == "jitter" and not args.data:
            raise ValueError("--by jitter needs --data (the dataset the evaluations ran on)")
        result = compare(args.a_json, args.b_json, method_a, method_b, args.metric, args.horizon,
                         args.block_a or default_block, args.block_b or default_block, args.view, args.by == "class",
                         args.resamples, args.seed, dataset_jitter(args.data) if args.by == "jitter" else None,
                         args.unit, args.view_b)
    except (FileNotFoundError, KeyError, ValueError) as err:
        print(f"crossmodal-compare: {err}", file=sys.stderr)
        return 2
    md = to_markdown(result)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    if args.markdown:
        Path(args.markdown).write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
