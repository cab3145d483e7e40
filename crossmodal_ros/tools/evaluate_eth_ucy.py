"""Best-of-N ADE/FDE on ETH/UCY (per scene + average), model beside the kinematic baselines.

    python -m crossmodal_ros.tools.evaluate_eth_ucy --checkpoint C.pt --split val --json out.json
    python -m crossmodal_ros.tools.evaluate_eth_ucy --checkpoint C.pt --split-dir DIR --json out.json
    python -m crossmodal_ros.tools.evaluate_eth_ucy --checkpoint models/eth_ucy_8_12_{scene}.pt --split heldout ...

``--split heldout`` scores each fold on its own held-out scene: that scene's recordings, which
only the *other* folds' ``train``/``val`` folders hold (``data.eth_ucy.heldout_files``).

``--checkpoint`` may contain ``{scene}`` (one model per leave-one-out fold: each scene's folder,
or each ``--split-dir NAME=DIR``, is scored by the checkpoint of its name, e.g.
``--checkpoint models/eth_ucy_8_12_{scene}.pt --split-dir eth=/data/eth/test``) or be one file for
every scene; without a checkpoint only the baselines are scored (then give ``--obs/--pred``).
The observed/predicted steps come from the checkpoint's ``inputs_config`` (8/12 or 5/10).
Baselines on the same targets: ``constant_velocity``, ``kalman_cv``, ``kalman_ctrv`` (no lane graph
here, so no lane following). The Kalman noise comes from ``--kalman-noise`` (may contain
``{scene}``; default ``config/kalman_noise_eth_ucy_{scene}.yaml``: fitted by ``tools/fit_kalman.py``
on each leave-one-out fold's training files, ``crossmodal-import eth-ucy --scene S --split
train``, never on the scene scored; where missing, the synthetic corpus'
``config/kalman_noise.yaml``, and ``_meta.kalman_noise`` says which file each scene used). Per-agent errors (scene,
frame, pedestrian id, class, per method) go beside the JSON (``.npz``) for ``crossmodal-compare``.

Metrics (the usual protocol): targets are pedestrians present at all ``obs + pred`` frames;
ADE = mean L2 over all predicted steps, FDE = L2 at the last one; min over the N samples taken
per agent for ADE and FDE independently (Social-GAN / Trajectron++ convention); averages are the
mean over agents of a scene, and ``average`` is the unweighted mean of the scenes.

JSON layout as ``crossmodal-eval``: ``results[method]["N=<n>"]["bev"][scene | "average"] =
{"minADE": {"<T>s": ..}, "minFDE": {"<T>s": ..}, "count": ..}`` with T the full horizon (4.8 s
for 12 steps, 4 s for 10); published rows (8/12 averages only) under their method names.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)

#: Published best-of-20 averages (ADE, FDE) over the five scenes, 8 obs / 12 pred.
PUBLISHED_8_12 = {
    "social_gan (published)": (0.58, 1.18),
    "social_stgcnn (published)": (0.44, 0.75),
    "trajectron++_fixed (published)": (0.32, 0.55),
}
CV = "constant_velocity"


def per_agent_errors(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """pred (A, N, T, 2), gt (A, T, 2) -> (minADE (A,), minFDE (A,)), min over N independently."""
    err = np.linalg.norm(pred - gt[:, None], axis=-1)  # (A, N, T)
    return err.mean(-1).min(-1), err[..., -1].min(-1)


def score_windows(windows, model, num_samples: int, pred_steps: int, batch_windows: int = 32, seed: int = 0,
                  num_neighbors: int = 8, baselines: dict | None = None, rows: dict | None = None
                  ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """method -> (minADE per target, minFDE per target) over the windows; ``baselines``: name ->
    forecast ``(past, valid, class_ids, dt_s, steps)`` (default: constant velocity only).
    ``rows``, when given, receives the targets' ``recording`` (scene file), ``stamp_ns`` (frame),
    ``track_id`` (pedestrian id) and ``class_id`` in the same order."""
    from crossmodal_ros.core.predictor import constant_velocity_baseline
    from crossmodal_ros.data.eth_ucy import DT_S, target_mask
    from crossmodal_ros.data.eth_ucy import batch_windows as make_batch

    baselines = baselines or {CV: constant_velocity_baseline}
    out: dict[str, list] = {name: ([], []) for name in baselines}
    meta: dict[str, list] = {"recording": [], "stamp_ns": [], "track_id": [], "class_id": []}
    gen = None
    if model is not None:
        import torch

        gen = torch.Generator().manual_seed(seed)
        out["model"] = ([], [])
    for i in range(0, len(windows), batch_windows):
        chunk = windows[i:i + batch_windows]
        batch = make_batch(chunk, num_neighbors)
        mask = target_mask(batch["past_valid"].numpy(), batch["future_valid"].numpy()) & batch["agent_mask"].numpy()
        if not mask.any():
            continue
        gt = batch["bev_future_m"].numpy()[mask]
        b_idx = np.nonzero(mask)[0]
        meta["recording"].append(np.array([chunk[b].source for b in b_idx]))
        meta["stamp_ns"].append(batch["stamp_ns"].numpy()[b_idx])
        meta["track_id"].append(batch["track_ids"].numpy()[mask])
        meta["class_id"].append(batch["class_ids"].numpy()[mask])
        for name, forecast in baselines.items():
            traj = forecast(batch["bev_past_m"].numpy()[mask], batch["past_valid"].numpy()[mask],
                            batch["class_ids"].numpy()[mask], DT_S, pred_steps)
            a, f = per_agent_errors(traj, gt)
            out[name][0].append(a)
            out[name][1].append(f)
        if model is not None:
            import torch

            with torch.no_grad():
                pos, _ = model.predict(batch, "bev", num_samples, generator=gen)
            a, f = per_agent_errors(pos.numpy()[mask], gt)
            out["model"][0].append(a)
            out["model"][1].append(f)
    if rows is not None:
        rows.update({k: np.concatenate(v) if v else np.zeros(0) for k, v in meta.items()})
    return {k: (np.concatenate(v[0]) if v[0] else np.zeros(0), np.concatenate(v[1]) if v[1] else np.zeros(0))
            for k, v in out.items()}


def cell(ade: np.ndarray | float, fde: np.ndarray | float, horizon: str, count: int | None = None) -> dict:
    a = float(np.mean(ade)) if np.size(ade) else None
    f = float(np.mean(fde)) if np.size(fde) else None
    return {"minADE": {horizon: a}, "minFDE": {horizon: f}, "count": int(count if count is not None else np.size(ade))}


def evaluate_sets(sets: dict[str, list[Path]], checkpoint: str | None, obs: int, pred: int, samples: list[int],
                  seed: int = 0, baselines=None, per_agent: dict | None = None) -> dict:
    """sets: name -> files. ``baselines``: name -> forecast, or a function of the set name giving
    them (one noise file per leave-one-out fold). Returns the results dict (see module docstring); ``per_agent``, when
    given, receives the npz arrays (``bev/<meta>``, ``bev/<method>/N=<n>/minADE|minFDE``)."""
    from crossmodal_ros.data.eth_ucy import DT_S, load_windows

    horizon = f"{pred * DT_S:g}s"
    results: dict = {}
    per_scene: dict[tuple[str, int], dict[str, dict]] = {}
    models: dict[str, object] = {}
    method_name = "model"
    for name, files in sets.items():
        model = None
        if checkpoint:
            path = checkpoint.format(scene=name)
            if path not in models:
                from crossmodal_ros.inference.checkpoint import (
                    load_checkpoint,
                    model_from_checkpoint,
                )

                ckpt = load_checkpoint(path)
                ic = ckpt["inputs_config"]
                if (ic["observed_steps"], ic["predicted_steps"]) != (obs, pred):
                    raise ValueError(f"{path}: trained for {ic['observed_steps']}/{ic['predicted_steps']}, not {obs}/{pred}")
                models[path] = model_from_checkpoint(ckpt)
                method_name = ckpt.get("variant", "model")
            model = models[path]
            num_neighbors = model.inputs_cfg.num_neighbors
        else:
            num_neighbors = 8
        windows = load_windows(files, obs, pred)
        for n in samples:
            rows: dict = {}
            errs = score_windows(windows, model, n, pred, seed=seed, num_neighbors=num_neighbors,
                                 baselines=baselines(name) if callable(baselines) else baselines, rows=rows)
            if per_agent is not None:
                for k, v in rows.items():
                    if n == samples[0]:
                        per_agent.setdefault(f"bev/{k}", []).append(v)
            for key, (a, f) in errs.items():
                method = method_name if key == "model" else key
                per_scene.setdefault((method, n), {})[name] = cell(a, f, horizon)
                if per_agent is not None:  # one value per agent: the full horizon
                    per_agent.setdefault(f"bev/{method}/N={n}/minADE", []).append(a)
                    per_agent.setdefault(f"bev/{method}/N={n}/minFDE", []).append(f)
                LOG.info("%s N=%d %s: minADE %.3f minFDE %.3f (%d agents)", method, n, name,
                         np.mean(a), np.mean(f), a.size)
    for (method, n), scenes in per_scene.items():
        avg_a = float(np.mean([c["minADE"][horizon] for c in scenes.values()]))
        avg_f = float(np.mean([c["minFDE"][horizon] for c in scenes.values()]))
        scenes = dict(scenes)
        scenes["average"] = cell(avg_a, avg_f, horizon, sum(c["count"] for c in scenes.values()))
        results.setdefault(method, {})[f"N={n}"] = {"bev": scenes}
    if (obs, pred) == (8, 12):
        for method, (a, f) in PUBLISHED_8_12.items():
            results[method] = {"N=20": {"bev": {"average": {"minADE": {horizon: a}, "minFDE": {horizon: f},
                                                            "count": None}}}}
    return results


def markdown_table(results: dict, n: int = 20) -> str:
    """One row per method, one column pair per scene + average (ADE/FDE)."""
    scenes: list[str] = []
    for by_n in results.values():
        for name in by_n.get(f"N={n}", {}).get("bev", {}):
            if name not in scenes and name != "average":
                scenes.append(name)
    scenes.append("average")
    head = "| method | " + " | ".join(scenes) + " |"
    sep = "|---|" + "---|" * len(scenes)
    rows = [head, sep]
    for method, by_n in results.items():
        cells = by_n.get(f"N={n}", by_n.get("N=1", {})).get("bev", {})
        vals = []
        for s in scenes:
            c = cells.get(s)
            if c is None:
                vals.append("–")
            else:
                h = next(iter(c["minADE"]))
                vals.append(f"{c['minADE'][h]:.2f} / {c['minFDE'][h]:.2f}")
        rows.append(f"| {method} | " + " | ".join(vals) + " |")
    return "\n".join(rows)


def plot_window(checkpoint: str, files: list[Path], out_png: str, obs: int, pred: int, samples: int = 20,
                seed: int = 0, window_index: int | None = None) -> None:
    """Past (black), ground-truth future (green), N samples (blue), constant velocity (red dashed)
    of one window's targets, world metres."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
    from crossmodal_ros.data.eth_ucy import DT_S, load_windows
    from crossmodal_ros.data.eth_ucy import batch_windows as make_batch
    from crossmodal_ros.inference.checkpoint import model_from_checkpoint

    windows = load_windows(files, obs, pred)
    if window_index is None:  # a busy window with some non-straight motion
        score = [int(w.targets.sum()) for w in windows]
        window_index = int(np.argsort(score)[len(score) * 3 // 4])
    w = windows[window_index]
    model = model_from_checkpoint(checkpoint)
    batch = make_batch([w], model.inputs_cfg.num_neighbors)
    with torch.no_grad():
        pos, _ = model.predict(batch, "bev", samples, generator=torch.Generator().manual_seed(seed))
    pos = pos.numpy()[0]
    m = w.targets
    cv = constant_velocity_forecast(w.past, w.past_valid, DT_S, pred)[:, 0]
    fig, ax = plt.subplots(figsize=(6, 6), dpi=80)
    for k in np.flatnonzero(m):
        for s in range(pos.shape[1]):
            ax.plot(pos[k, s, :, 0], pos[k, s, :, 1], color="tab:blue", alpha=0.25, lw=0.8)
        ax.plot(w.past[k, :, 0], w.past[k, :, 1], "k.-", lw=1.5, ms=3)
        ax.plot(np.r_[w.past[k, -1, 0], w.future[k, :, 0]], np.r_[w.past[k, -1, 1], w.future[k, :, 1]],
                color="tab:green", lw=2)
        ax.plot(cv[k, :, 0], cv[k, :, 1], "r--", lw=1)
    ax.set_aspect("equal")
    ax.set_title(f"{w.source} frame {w.frame:g}: {obs} obs / {pred} pred, {samples} samples\n"
                 "black past, green truth, blue samples, red dashed CV", fontsize=9)
    ax.set_xlabel("x (m, window origin)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(out_png)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from crossmodal_ros.data.eth_ucy import (
        HELDOUT_SPLIT,
        SCENES,
        default_data_root,
        folder_files,
        heldout_files,
        split_files,
    )

    p = argparse.ArgumentParser(prog="python -m crossmodal_ros.tools.evaluate_eth_ucy",
                                description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", help="checkpoint (may contain {scene}); none = constant velocity only")
    p.add_argument("--data-root", default=None, help="ETH/UCY root (default $CROSSMODAL_DATA_DIR/eth_ucy)")
    p.add_argument("--split", default="val", help="split folder of every scene (default val); 'heldout' = each fold's own scene, "
                                                      "from the other folds' folders (its whole recordings)")
    p.add_argument("--scenes", nargs="*", default=list(SCENES))
    p.add_argument("--split-dir", action="append", default=[],
                   help="score this folder of *.txt files instead (repeatable; name = folder name, or NAME=DIR)")
    p.add_argument("--obs", type=int, default=None)
    p.add_argument("--pred", type=int, default=None)
    p.add_argument("--samples", type=int, nargs="+", default=[20])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", required=True)
    p.add_argument("--markdown", default=None)
    p.add_argument("--plot", default=None, help="PNG of one window's predictions (first set)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--kalman-noise", default=None,
                   help="Kalman noise YAML, may contain {scene} (default: config/kalman_noise_eth_ucy_{scene}.yaml)")
    args = p.parse_args(argv)
    logging.basicConfig(level="INFO", format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    import torch

    torch.set_num_threads(args.threads)
    obs, pred = args.obs, args.pred
    if args.split_dir:
        sets = {}
        for item in args.split_dir:
            name, _, d = item.rpartition("=") if "=" in item else (Path(item).name, "", item)
            sets[name or Path(d).name] = folder_files(d)
    else:
        root = Path(args.data_root) if args.data_root else default_data_root()
        sets = {s: heldout_files(root, s) if args.split == HELDOUT_SPLIT else split_files(root, s, args.split)
                for s in args.scenes}
    checkpoints: dict[str, str] = {}
    if args.checkpoint:
        from crossmodal_ros.inference.checkpoint import load_checkpoint

        # {scene} takes each set's name: a --split-dir is scored by the model of the fold it names
        checkpoints = {name: args.checkpoint.format(scene=name) for name in sets}
        missing = {n: c for n, c in checkpoints.items() if not Path(c).is_file()}
        if missing:
            raise SystemExit(f"checkpoint not found for {missing}; with {{scene}} in --checkpoint name each "
                             "--split-dir NAME=DIR after its fold's scene (e.g. eth=/data/eth/test)")
        ic = load_checkpoint(next(iter(checkpoints.values())))["inputs_config"]
        obs, pred = ic["observed_steps"], ic["predicted_steps"]
    if obs is None or pred is None:
        raise SystemExit("without --checkpoint give --obs and --pred")
    from crossmodal_ros.core.kalman_noise import DEFAULT_NOISE_FILE, load_kalman_noise
    from crossmodal_ros.core.predictor import baseline_forecasts

    template = args.kalman_noise or str(DEFAULT_NOISE_FILE.with_name("kalman_noise_eth_ucy_{scene}.yaml"))
    noise_files = {}
    for name in sets:
        path = Path(template.format(scene=name))
        if not path.is_file():
            if args.kalman_noise:
                raise SystemExit(f"--kalman-noise: {path} does not exist")
            LOG.warning("no %s: the Kalman baselines on %s use the synthetic corpus' noise (%s)", path, name,
                        DEFAULT_NOISE_FILE)
            path = DEFAULT_NOISE_FILE
        noise_files[name] = path

    def baselines(name: str) -> dict:
        path = noise_files[name]
        return baseline_forecasts(load_kalman_noise(path) if path.is_file() else None)

    per_agent: dict = {}
    results = evaluate_sets(sets, args.checkpoint, obs, pred, args.samples, args.seed, baselines, per_agent)
    results["_meta"] = {"obs": obs, "pred": pred, "sets": {k: [str(f) for f in v] for k, v in sets.items()},
                        "checkpoint": args.checkpoint, "checkpoints": checkpoints, "samples": args.samples,
                        "kalman_noise": {k: str(v) if v.is_file() else "defaults (untuned)" for k, v in noise_files.items()}}
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(results, indent=2))
    np.savez_compressed(Path(args.json).with_suffix(".npz"), **{k: np.concatenate(v) for k, v in per_agent.items()})
    table = markdown_table({k: v for k, v in results.items() if k != "_meta"}, max(args.samples))
    print(table)
    if args.markdown:
        Path(args.markdown).write_text(table + "\n")
    if args.plot and args.checkpoint:
        name, files = next(iter(sets.items()))
        plot_window(args.checkpoint.format(scene=name), files, args.plot, obs, pred, max(args.samples), args.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
