"""Random batches with the shapes of the model-inputs contract, for tests and timing.

Not data: agents move with random constant velocities plus noise so that a model can fit
them, rasters are random. Keys and shapes as :mod:`crossmodal_ros.core.model_inputs` with a
leading batch dimension.
"""

from __future__ import annotations

import torch

from crossmodal_ros.core.model_inputs import InputsConfig


def synthetic_batch(inputs_cfg: InputsConfig, batch_size: int = 2, num_agents: int = 6,
                    bev_channels: int = 11, frontal_channels: int = 8, seed: int = 0,
                    modalities: tuple[str, ...] = ("bev", "frontal"), with_targets: bool = True,
                    with_rasters: bool = True, accel_mps2: float = 0.0) -> dict[str, torch.Tensor]:
    """A dict of tensors: B = ``batch_size`` windows of K = ``num_agents`` agents. Agents move
    with random velocities and, with ``accel_mps2`` > 0, random constant accelerations up to
    that magnitude per axis (so constant velocity does not explain them)."""
    g = torch.Generator().manual_seed(seed)
    b, k = batch_size, num_agents
    t_obs, t_pred, dt = inputs_cfg.observed_steps, inputs_cfg.predicted_steps, inputs_cfg.dt_s
    m = min(inputs_cfg.num_neighbors, max(k - 1, 0))
    start = (torch.rand(b, k, 2, generator=g) - 0.5) * 40.0
    vel = (torch.rand(b, k, 2, generator=g) - 0.5) * 10.0
    t = torch.arange(t_obs + t_pred, dtype=torch.float32) * dt
    accel = (torch.rand(b, k, 2, generator=g) * 2 - 1) * accel_mps2
    tt = t.reshape(1, 1, -1, 1)
    traj = start.unsqueeze(-2) + vel.unsqueeze(-2) * tt + 0.5 * accel.unsqueeze(-2) * tt**2
    traj = traj + 0.05 * torch.randn(traj.shape, generator=g)
    past, future = traj[..., :t_obs, :], traj[..., t_obs:, :]
    # neighbours: the m nearest others at the last observed step, -1 padded
    d = torch.cdist(past[..., -1, :], past[..., -1, :]) + torch.eye(k) * 1e9
    neighbor_idx = torch.argsort(d, dim=-1)[..., :m] if m > 0 else torch.zeros(b, k, 0, dtype=torch.long)
    past_valid = torch.ones(b, k, t_obs, dtype=torch.bool)
    past_valid[:, -1, 0] = False  # one agent with a missing first step
    batch: dict[str, torch.Tensor] = {
        "past_valid": past_valid,
        "class_ids": torch.randint(0, 5, (b, k), generator=g),
        "track_ids": torch.arange(k).expand(b, k).clone(),
        "neighbor_idx": neighbor_idx,
    }
    fr = inputs_cfg.frontal
    su, sv = 4.0 * fr.width_px / 414.0, fr.height_px / 125.0  # px per metre, scaled with the image size

    def to_px(xy: torch.Tensor) -> torch.Tensor:
        return torch.stack([fr.width_px / 2 - xy[..., 1] * su, fr.height_px / 2 + xy[..., 0] * sv], -1)
    if "bev" in modalities:
        batch["bev_past_m"] = past
        if with_rasters:
            s = inputs_cfg.bev.size_px
            batch["bev_static"] = torch.rand(b, bev_channels, s, s, generator=g)
            batch["bev_flow"] = torch.randn(b, t_obs - 1, 2, s, s, generator=g)
        if with_targets:
            batch["bev_future_m"] = future
    if "frontal" in modalities:
        batch["frontal_past_px"] = to_px(past)
        batch["frontal_valid"] = torch.ones(b, k, dtype=torch.bool)
        batch["frontal_valid"][:, 0] = False
        if with_rasters:
            batch["frontal_static"] = torch.rand(b, frontal_channels, fr.height_px, fr.width_px, generator=g)
            batch["frontal_flow"] = torch.randn(b, t_obs - 1, 2, fr.height_px, fr.width_px, generator=g)
        if with_targets:
            batch["frontal_future_px"] = to_px(future)
    if with_targets:
        fv = torch.ones(b, k, t_pred, dtype=torch.bool)
        fv[:, 1, -2:] = False
        batch["future_valid"] = fv
    return batch
