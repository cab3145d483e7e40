"""Train, score and compare ablation arms over several seeds: ``crossmodal-ablations --plan config/ablations/table1.yaml``.

    crossmodal-ablations --plan PLAN [--stage train eval report] [--workers 2] [--arms A ...]

A plan (YAML, :class:`AblationPlan`, unknown keys rejected) names a base training config, the
arms (each a list of ``section.key=value`` overrides of that config), the seeds, the steps, the
test split and the comparisons. Every stage is resumable: what is finished is skipped.

- ``train``: every (seed, arm), seed-major so that a cut-short run leaves whole seeds:
  ``crossmodal-train --config <base> <common_overrides> <arm> train.seed=S train.max_steps=STEPS
  train.out_dir=<out_dir>/<arm>/s<S>``; its log is ``<run>/train.log``; ``<run>/done.json`` marks a
  clean exit (an interrupted run resumes from its ``last.pt``).
- ``eval``: ``crossmodal-eval`` of every finished run's ``best.pt`` on the test split, top-down view
  -> ``<run>/test.json`` (+ ``.npz``); the plan's baselines once -> ``<out_dir>/baselines.json``.
- ``report``: ``<out_dir>/ablations.{md,json,png}``: per arm the seed mean and the per-seed values of
  minADE / minFDE at 4 s for N = 1 and N = 20; per comparison (A, B) the mean of A - B over the
  seed-averaged per-agent errors with a 95 % recording-level BCa bootstrap interval
  (:func:`crossmodal_ros.tools.compare.paired_difference`) and the range of the per-seed differences.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from crossmodal_ros.core.config_loading import config_from_dict
from crossmodal_ros.metrics.displacement import HORIZONS_S, horizon_label
from crossmodal_ros.tools.compare import load_rows, paired_difference

LOG = logging.getLogger("crossmodal_ros.tools.ablations")

# (block, metric) pairs reported at 4 s; the first is the headline.
REPORTED = (("N=1", "minFDE"), ("N=20", "minFDE"), ("N=1", "minADE"), ("N=20", "minADE"))
HORIZON_INDEX = [horizon_label(t) for t in HORIZONS_S].index("4s")  # the column of 4 s in the per-agent rows


@dataclass(frozen=True)
class AblationPlan:
    """What to train and how to compare it (see the module docstring)."""

    base_config: str
    arms: dict = field(default_factory=dict)  # name -> list of overrides
    out_dir: str = "runs/ablations"
    test_data: str = "datasets/corpus_v2/test"
    steps: int = 700
    seeds: tuple[int, ...] = (0, 1, 2)
    samples: tuple[int, ...] = (1, 20)
    common_overrides: tuple[str, ...] = ()
    comparisons: tuple = ()  # (A, B) pairs: A - B
    baselines: tuple[str, ...] = ("constant_velocity", "kalman_cv")

    def __post_init__(self):
        if not self.arms:
            raise ValueError("an ablation plan needs at least one arm")
        for pair in self.comparisons:
            if len(pair) != 2 or any(a not in self.arms for a in pair):
                raise ValueError(f"comparison {pair!r}: needs two arm names out of {sorted(self.arms)}")


def load_plan(path: str | Path) -> AblationPlan:
    """The plan in YAML file ``path``."""
    return config_from_dict(AblationPlan, yaml.safe_load(Path(path).read_text()), where=str(path))


def run_dir(plan: AblationPlan, arm: str, seed: int) -> Path:
    return Path(plan.out_dir) / arm / f"s{seed}"


def method_name(arm: str, seed: int) -> str:
    return f"{arm}_s{seed}"


def train_command(plan: AblationPlan, arm: str, seed: int) -> list[str]:
    """The ``crossmodal-train`` command line of one run (later overrides win)."""
    return [sys.executable, "-m", "crossmodal_ros.tools.train", "--config", plan.base_config,
            *plan.common_overrides, *plan.arms[arm], f"train.seed={seed}", f"train.max_steps={plan.steps}",
            "train.max_minutes=0", f"train.out_dir={run_dir(plan, arm, seed)}"]


def eval_command(plan: AblationPlan, arm: str, seed: int) -> list[str]:
    """The ``crossmodal-eval`` command line scoring one finished run's ``best.pt`` (no baselines).

    Samples are drawn from the paper's prior z ~ N(0, I) (``--latent-scale 1``), not with the
    node's val-fitted truncation: the arms compare training recipes, not a post-hoc setting."""
    run = run_dir(plan, arm, seed)
    return [sys.executable, "-m", "crossmodal_ros.tools.evaluate", "--checkpoint", str(run / "best.pt"),
            "--name", method_name(arm, seed), "--data", plan.test_data, "--views", "bev",
            "--samples", *map(str, plan.samples), "--latent-scale", "1", "--mode-temperature", "1",
            "--baselines", "--threads", "1", "--json", str(run / "test.json")]


def baselines_command(plan: AblationPlan) -> list[str]:
    return [sys.executable, "-m", "crossmodal_ros.tools.evaluate", "--data", plan.test_data, "--views", "bev",
            "--samples", "1", "--baselines", *plan.baselines, "--json", str(Path(plan.out_dir) / "baselines.json")]


def _run_logged(cmd: list[str], log_path: Path) -> int:
    log_path.parent.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    with open(log_path, "a") as log:
        log.write(f"$ {' '.join(cmd)}\n")
        log.flush()
        return subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env).returncode


def _jobs(plan: AblationPlan, arms: list[str]) -> list[tuple[str, int]]:
    return [(arm, seed) for seed in plan.seeds for arm in arms]


@dataclass(frozen=True)
class _Job:
    name: str
    cmd: list[str]
    log: Path
    on_success: Callable[[], None] | None = None  # e.g. write the run's done.json


def _run_jobs(jobs: list[_Job], workers: int, desc: str) -> list[str]:
    """Run ``jobs`` ``workers`` at a time with a progress bar; returns the names of those that failed."""
    from tqdm import tqdm

    failed: list[str] = []

    def one(job: _Job) -> _Job:
        rc = _run_logged(job.cmd, job.log)
        if rc == 0:
            if job.on_success is not None:
                job.on_success()
        else:
            failed.append(job.name)
            LOG.error("%s %s failed (exit %d): see %s", desc, job.name, rc, job.log)
        return job

    with ThreadPoolExecutor(max_workers=workers) as pool, tqdm(total=len(jobs), desc=desc, unit="run") as bar:
        for job in pool.map(one, jobs):
            bar.set_postfix_str(job.name)
            bar.update()
    return failed


def train_all(plan: AblationPlan, arms: list[str], workers: int) -> list[str]:
    """Train every unfinished run; returns the names of runs that failed."""
    def done_marker(arm: str, seed: int) -> Callable[[], None]:
        path = run_dir(plan, arm, seed) / "done.json"
        return lambda: path.write_text(json.dumps({"arm": arm, "seed": seed, "steps": plan.steps}))

    jobs = [_Job(method_name(a, s), train_command(plan, a, s), run_dir(plan, a, s) / "train.log", done_marker(a, s))
            for a, s in _jobs(plan, arms) if not (run_dir(plan, a, s) / "done.json").is_file()]
    return _run_jobs(jobs, workers, "train")


def eval_all(plan: AblationPlan, arms: list[str], workers: int) -> list[str]:
    """Score every finished, unscored run (and the baselines once); returns the failures."""
    jobs: list[_Job] = []
    if plan.baselines and not (Path(plan.out_dir) / "baselines.json").is_file():
        jobs.append(_Job("baselines", baselines_command(plan), Path(plan.out_dir) / "baselines.log"))
    for arm, seed in _jobs(plan, arms):
        run = run_dir(plan, arm, seed)
        if (run / "done.json").is_file() and not (run / "test.json").is_file():
            jobs.append(_Job(method_name(arm, seed), eval_command(plan, arm, seed), run / "eval.log"))
    return _run_jobs(jobs, workers, "eval")


def seed_averaged(plan: AblationPlan, arm: str, block: str, metric: str) -> dict | None:
    """The arm's per-agent ``metric`` at 4 s averaged over its scored seeds: ``keys``, ``values``,
    ``recording`` (agents scored by every seed), ``per_seed`` ({seed: values on those keys}); None
    when no seed is scored."""
    rows = {}
    for seed in plan.seeds:
        path = run_dir(plan, arm, seed) / "test.json"
        if path.is_file():
            rows[seed] = load_rows(path, method_name(arm, seed), block, metric, "bev")
    if not rows:
        return None
    keys = None
    for r in rows.values():
        keys = r["keys"] if keys is None else np.intersect1d(keys, r["keys"])
    per_seed, recording = {}, None
    for seed, r in rows.items():
        order = np.argsort(r["keys"])
        idx = order[np.searchsorted(r["keys"], keys, sorter=order)]
        per_seed[seed] = r["values"][idx, HORIZON_INDEX]
        recording = r["recording"][idx]
    return {"keys": keys, "values": np.mean(list(per_seed.values()), axis=0), "recording": recording,
            "per_seed": per_seed}


def baseline_means(plan: AblationPlan) -> dict[str, dict[str, float]]:
    """``{baseline: {"N=1/minFDE": mean, ...}}`` at 4 s from ``<out_dir>/baselines.json``."""
    path = Path(plan.out_dir) / "baselines.json"
    out: dict[str, dict[str, float]] = {}
    if not path.is_file():
        return out
    for name in plan.baselines:
        try:
            r = load_rows(path, name, "N=1", "minFDE", "bev")
            a = load_rows(path, name, "N=1", "minADE", "bev")
        except KeyError:
            continue
        out[name] = {"N=1/minFDE": float(np.nanmean(r["values"][:, HORIZON_INDEX])),
                     "N=1/minADE": float(np.nanmean(a["values"][:, HORIZON_INDEX]))}
    return out


def report(plan: AblationPlan, resamples: int = 9999) -> dict:
    """The report (see the module docstring) as a dict; writes ``ablations.{json,md,png}``."""
    arms: dict[str, dict] = {}
    averaged: dict[tuple[str, str, str], dict] = {}
    for arm in plan.arms:
        entry = {"overrides": list(plan.arms[arm]), "seeds": [], "metrics": {}}
        for block, metric in REPORTED:
            avg = seed_averaged(plan, arm, block, metric)
            if avg is None:
                continue
            averaged[(arm, block, metric)] = avg
            entry["seeds"] = sorted(avg["per_seed"])
            entry["metrics"][f"{block}/{metric}"] = {
                "mean": float(np.nanmean(avg["values"])),
                "per_seed": {str(s): float(np.nanmean(v)) for s, v in avg["per_seed"].items()},
                "agents": int(len(avg["keys"]))}
        arms[arm] = entry
    comparisons = []
    for a, b in plan.comparisons:
        row = {"a": a, "b": b, "metrics": {}}
        for block, metric in REPORTED[:2]:
            ra, rb = averaged.get((a, block, metric)), averaged.get((b, block, metric))
            if ra is None or rb is None:
                continue
            common, ia, ib = np.intersect1d(ra["keys"], rb["keys"], return_indices=True)
            diff = paired_difference(ra["values"][ia], rb["values"][ib], ra["recording"][ia], resamples=resamples)
            seeds = sorted(set(ra["per_seed"]) & set(rb["per_seed"]))
            diff["per_seed_difference"] = {str(s): float(np.nanmean(ra["per_seed"][s][ia] - rb["per_seed"][s][ib]))
                                           for s in seeds}
            diff["out_of_noise"] = out_of_noise(diff)
            row["metrics"][f"{block}/{metric}"] = diff
        comparisons.append(row)
    result = {"plan": {"base_config": plan.base_config, "steps": plan.steps, "seeds": list(plan.seeds),
                       "test_data": plan.test_data, "horizon": "4s", "view": "bev"},
              "arms": arms, "baselines": baseline_means(plan), "comparisons": comparisons,
              "bootstrap": {"unit": "recording", "method": "BCa", "resamples": resamples,
                            "errors": "per agent, averaged over the seeds both arms have"}}
    out = Path(plan.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ablations.json").write_text(json.dumps(result, indent=2))
    (out / "ablations.md").write_text(report_markdown(result) + "\n")
    plot_report(result, out / "ablations.png")
    return result


def out_of_noise(diff: dict) -> bool:
    """Whether a comparison's difference stands out of both noises: its recording-level interval
    excludes 0 and every seed's own difference has the same sign as the interval."""
    low, high, per = diff.get("ci_low"), diff.get("ci_high"), list(diff.get("per_seed_difference", {}).values())
    if low is None or high is None or not per or low <= 0 <= high:
        return False
    return all(v > 0 for v in per) if low > 0 else all(v < 0 for v in per)


def report_markdown(result: dict) -> str:
    """The report's tables: arms (seed means, per-seed values) and comparisons (A - B, interval)."""
    plan = result["plan"]

    def f(v):
        return "-" if v is None else f"{v:.3f}"

    lines = [f"Ablations: {plan['steps']} steps per run from scratch ({plan['base_config']}), seeds {plan['seeds']}, "
             f"test split {plan['test_data']}, top-down view, errors at 4 s in metres.", "",
             "| arm | seeds | N=1 minFDE (per seed) | N=20 minFDE (per seed) | N=1 minADE | N=20 minADE |",
             "|---|---|---|---|---|---|"]
    for arm, e in result["arms"].items():
        m = e["metrics"]

        def cell(key, with_seeds=True):
            if key not in m:
                return "-"
            seeds = ", ".join(f"{v:.3f}" for v in m[key]["per_seed"].values())
            return f"{m[key]['mean']:.3f} ({seeds})" if with_seeds else f"{m[key]['mean']:.3f}"

        lines.append(f"| {arm} | {len(e['seeds'])} | {cell('N=1/minFDE')} | {cell('N=20/minFDE')} | "
                     f"{cell('N=1/minADE', False)} | {cell('N=20/minADE', False)} |")
    for name, m in result["baselines"].items():
        lines.append(f"| {name} (baseline) | - | {m['N=1/minFDE']:.3f} | - | {m['N=1/minADE']:.3f} | - |")
    lines += ["", "A - B over the seed-averaged per-agent errors (negative: A is better); 95 % interval: BCa "
              "bootstrap over recordings; seed range: the smallest and largest per-seed difference. A difference "
              "is called out of the noise only when the interval excludes 0 and every seed's difference has its "
              "sign (the interval covers the recordings, not the seeds).", "",
              "| A | B | metric | A - B | 95 % interval | seed range | out of the noise |", "|---|---|---|---|---|---|---|"]
    for row in result["comparisons"]:
        for key, d in row["metrics"].items():
            ci = f"[{f(d['ci_low'])}, {f(d['ci_high'])}]" if d["ci_low"] is not None else "-"
            per = list(d["per_seed_difference"].values())
            rng = f"[{min(per):.3f}, {max(per):.3f}]" if per else "-"
            lines.append(f"| {row['a']} | {row['b']} | {key} | {f(d['difference'])} | {ci} | {rng} | "
                         f"{'yes' if out_of_noise(d) else 'no'} |")
    return "\n".join(lines)


def plot_report(result: dict, path: Path) -> None:
    """Bars: seed-mean minFDE@4s (N = 1, N = 20) per arm, dots: each seed; lines: the baselines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arms = [a for a, e in result["arms"].items() if e["metrics"]]
    if not arms:
        return
    fig, ax = plt.subplots(figsize=(1.1 * len(arms) + 2.5, 4.0))
    x = np.arange(len(arms))
    for k, (key, color) in enumerate((("N=1/minFDE", "tab:blue"), ("N=20/minFDE", "tab:orange"))):
        means = [result["arms"][a]["metrics"].get(key, {}).get("mean", np.nan) for a in arms]
        ax.bar(x + (k - 0.5) * 0.38, means, 0.36, color=color, alpha=0.7, label=key.replace("/", " "))
        for i, a in enumerate(arms):
            seeds = list(result["arms"][a]["metrics"].get(key, {}).get("per_seed", {}).values())
            ax.plot([x[i] + (k - 0.5) * 0.38] * len(seeds), seeds, "k.", ms=4)
    for name, m in result["baselines"].items():
        ax.axhline(m["N=1/minFDE"], ls="--", lw=1, color="gray")
        ax.text(len(arms) - 0.5, m["N=1/minFDE"], f" {name}", va="bottom", ha="right", fontsize=7, color="gray")
    ax.set_xticks(x, arms, rotation=30, ha="right")
    ax.set_ylabel("minFDE @ 4 s (m)")
    ax.set_title(f"ablations: {result['plan']['steps']} steps, seeds {result['plan']['seeds']} (dots)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="crossmodal-ablations", description=__doc__.splitlines()[0])
    p.add_argument("--plan", required=True, help="config/ablations/<name>.yaml")
    p.add_argument("--stage", nargs="+", default=["train", "eval", "report"], choices=["train", "eval", "report"])
    p.add_argument("--workers", type=int, default=2, help="runs at a time (one core each)")
    p.add_argument("--arms", nargs="*", default=None, help="only these arms (default: all)")
    p.add_argument("--resamples", type=int, default=9999)
    p.add_argument("--log-level", default="INFO")
    args = p.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        plan = load_plan(args.plan)
    except (OSError, ValueError) as err:
        print(f"crossmodal-ablations: {err}", file=sys.stderr)
        return 2
    arms = args.arms or list(plan.arms)
    unknown = sorted(set(arms) - set(plan.arms))
    if unknown:
        print(f"crossmodal-ablations: unknown arm(s) {unknown}; the plan has {sorted(plan.arms)}", file=sys.stderr)
        return 2
    failed: list[str] = []
    if "train" in args.stage:
        failed += train_all(plan, arms, args.workers)
    if "eval" in args.stage:
        failed += eval_all(plan, arms, args.workers)
    if "report" in args.stage:
        result = report(plan, args.resamples)
        print(report_markdown(result))
    if failed:
        print(f"crossmodal-ablations: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
