"""Research: per agent on a split, the published top mode (handoff on), the kalman_cv_adaptive path, the truth."""

import sys
import numpy as np
import torch
from torch.utils.data import DataLoader

from crossmodal_ros.data.dataset import TrajectoryDataset, collate_samples
from crossmodal_ros.inference.checkpoint import load_checkpoint, model_from_checkpoint, resolve_inference
from crossmodal_ros.metrics.evaluation import eval_mask
from crossmodal_ros.tools.evaluate import IndexedDataset
from crossmodal_ros.core.handoff import track_noise, adaptive_paths

torch.set_num_threads(1)

ck_path, data_dir, out = sys.argv[1], sys.argv[2], sys.argv[3]
ck = load_checkpoint(ck_path)
model = model_from_checkpoint(ck)
settings, _ = resolve_inference(ck, 0.0, 0.0, 0)
data = TrajectoryDataset(data_dir)
dt, steps = data.inputs_config.dt_s, data.inputs_config.predicted_steps
meas_std, psd = model.branches["bev"].kalman_noise
g = torch.Generator().manual_seed(0)
rows = {k: [] for k in ("rec", "cls", "top", "kcv", "gt", "handed", "valid_f", "modes", "probs", "z0")}
for batch in DataLoader(IndexedDataset(data), batch_size=8, shuffle=False, collate_fn=collate_samples):
    batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
    mask = eval_mask(batch, "bev", data.inputs_config).numpy()
    if not mask.any():
        continue
    with torch.inference_mode():
        drawn, modes_raw, probs = model.predict_modes(
            batch, "bev", 20, 6, g, settings["latent_scale"], int(settings["mode_samples"])
        )
    modes, handed = model.apply_handoff(batch, "bev", modes_raw)
    past = batch["bev_past_m"][mask].double().numpy()
    valid = batch["past_valid"][mask].numpy()
    cls = batch["class_ids"][mask].numpy()
    est, short = track_noise(past, valid, cls, dt, meas_std, psd)
    kcv = adaptive_paths(past, valid, cls, dt, steps, est, psd)
    idx = batch["sample_index"].numpy()[np.nonzero(mask)[0]]
    rows["rec"].append(np.array([str(data.samples[int(i)]["bag"]) for i in idx]))
    rows["cls"].append(cls)
    rows["top"].append(modes[mask][:, 0])
    rows["kcv"].append(kcv)
    rows["gt"].append(batch["bev_future_m"][mask].numpy())
    rows["handed"].append(handed[mask])
    rows["modes"].append(modes[mask])
    rows["probs"].append(np.asarray(probs)[mask])
    rows["z0"].append(drawn[mask][:, 0])
    fv = batch.get("future_valid")
    rows["valid_f"].append(fv[mask].numpy() if fv is not None else np.ones(kcv.shape[:2], bool))
np.savez(out, **{k: np.concatenate(v) for k, v in rows.items()})
print(out, sum(len(c) for c in rows["cls"]))
