"""The shared cross-modal trajectory predictor (paper §3) and its trajectory-only variant.

``SharedCrossModalModel`` holds one branch per modality ("bev": LiDAR top-down view in
metres, "frontal": camera view in pixels). A branch turns a batch of windows into the
social-behaviour condition ``c_m`` (external CNNs + node encoders + GNN) and owns the
modality's CVAE encoder ``q_m`` and decoder ``p_m``; all branches share one latent space.

Batches are dicts of tensors keyed by the :class:`~crossmodal_ros.core.model_inputs.ModelInputs`
field names with a leading batch dimension B and K padded across the batch (optional
``agent_mask`` (B, K) bool marks real agents; otherwise an agent is real when any past step
is valid). The dataset extra ``frontal_future_in_front`` (B, K, T_pred), when present, masks
frontal target steps whose pixel position is meaningless; frontal steps far outside the
image (:data:`crossmodal_ros.core.frontal.FRONTAL_TARGET_MARGIN`) are not targets either.
Every agent with a valid past is a target; all targets of all windows go through one batched
pass.

Output parameterisation: the decoder predicts, per future step, the offset from the
target's last observed (valid) position, divided by the modality scale
(``bev_scale_m`` metres, ``frontal_scale_px`` pixels); with ``cv_residual`` (default) it
predicts that offset minus a kinematic prior's offset (``ModelConfig.prior``: constant
velocity, or a least-squares line through the last observations). With ``agent_frame`` the
top-down branch works in each target's own frame (x along its prior velocity): its past,
its neighbours' relative positions and its future are rotated before they enter the
networks, and decoded offsets are rotated back (:class:`AgentFrame`).
:meth:`SharedCrossModalModel.predict` returns absolute positions in the modality's frame and units.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from crossmodal_ros.core.frontal import frontal_target_in_range
from crossmodal_ros.core.handoff import Handoff, kinematic_handoff, moved_top_modes
from crossmodal_ros.core.helper_thread import beside
from crossmodal_ros.core.kalman_cv import kalman_cv_prior
from crossmodal_ros.core.model_inputs import (METRIC_MODALITIES, InputsConfig, ModelInputs, tracked_mask,
                                              view_mask)
from crossmodal_ros.core.modes import centres_around, select_modes
from crossmodal_ros.networks.cvae import ModeScorer, PosteriorEncoder, TrajectoryDecoder
from crossmodal_ros.networks.encoders import ExternalEncoder, bev_metres_to_raster_px, frontal_px_to_raster_px
from crossmodal_ros.networks.gnn import GraphTargetGNN
from crossmodal_ros.networks.node_encoders import (
    NeighbourNodeEncoder,
    TargetNodeEncoder,
    relative_step_features,
    target_step_features,
)
from crossmodal_ros.networks.variants import VariantSpec
from crossmodal_ros.networks.config import ModelConfig

LOG = logging.getLogger(__name__)

#: Batch keys per modality: past positions, static map, flow, future positions. ``frontal_m``
#: (the camera branch in metres) reads the camera's rasters at each agent's pixel position
#: (``frontal_past_px``) and predicts the top-down view's metres.
MODALITY_KEYS: dict[str, tuple[str, str, str, str]] = {
    "bev": ("bev_past_m", "bev_static", "bev_flow", "bev_future_m"),
    "frontal": ("frontal_past_px", "frontal_static", "frontal_flow", "frontal_future_px"),
    "frontal_m": ("bev_past_m", "frontal_static", "frontal_flow", "bev_future_m"),
}


def fill_invalid_steps(past: torch.Tensor, valid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Replace invalid past steps by the previous valid one (leading invalid steps by the first
    valid one). ``past`` (B, K, T, 2), ``valid`` (B, K, T) -> (filled past, last valid position
    (B, K, 2)). Agents with no valid step keep their (meaningless) values."""
    t = past.shape[-2]
    steps = torch.arange(t, device=past.device).expand_as(valid)
    forward_idx = torch.cummax(torch.where(valid, steps, torch.full_like(steps, -1)), dim=-1).values
    first_idx = torch.argmax(valid.to(torch.int8), dim=-1, keepdim=True).expand_as(steps)
    idx = torch.where(forward_idx >= 0, forward_idx, first_idx)
    filled = torch.gather(past, -2, idx.unsqueeze(-1).expand_as(past))
    return filled, filled[..., -1, :]


def last_valid_index(valid: torch.Tensor) -> torch.Tensor:
    """(..., T) bool -> (...) index of the last valid step (-1 when none)."""
    steps = torch.arange(valid.shape[-1], device=valid.device).expand_as(valid)
    return torch.where(valid, steps, torch.full_like(steps, -1)).max(-1).values


def least_squares_line(past: torch.Tensor, valid: torch.Tensor, fit_steps: int
                       ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Least-squares line ``p(t) = p_mean + v (t - t_mean)`` through the last ``fit_steps`` valid
    observations. ``past`` (B, K, T, 2), ``valid`` (B, K, T) -> (p_mean (B, K, 2), t_mean (B, K)
    in steps, v (B, K, 2) per step; zero with fewer than two valid observations)."""
    dtype = past.dtype
    from_end = torch.flip(torch.cumsum(torch.flip(valid.to(torch.int64), [-1]), -1), [-1])
    w = (valid & (from_end <= fit_steps)).to(dtype)
    steps = torch.arange(past.shape[-2], device=past.device, dtype=dtype)
    sw = w.sum(-1).clamp(min=1e-6)
    t_mean = (w * steps).sum(-1) / sw
    p_mean = (w.unsqueeze(-1) * past).sum(-2) / sw.unsqueeze(-1)
    dt = (steps - t_mean.unsqueeze(-1)) * w
    sxx = (dt * dt).sum(-1)
    sxy = (dt.unsqueeze(-1) * (past - p_mean.unsqueeze(-2))).sum(-2)
    v = torch.where((sxx > 1e-6).unsqueeze(-1), sxy / sxx.clamp(min=1e-6).unsqueeze(-1), torch.zeros_like(sxy))
    return p_mean, t_mean, v


@dataclass
class AgentFrame:
    """Per-target kinematic prior and frame of one modality for one batch.

    ``prior_n`` (B, K, T_pred, 2): the prior's future offsets from the last observed position,
    normalised, in the window (modality) frame. ``rot`` (B, K, 2, 2) or ``None`` (identity): its
    columns are the target frame's x and y axes in the window frame."""

    prior_n: torch.Tensor
    rot: torch.Tensor | None = None

    def to_agent(self, v: torch.Tensor) -> torch.Tensor:
        """Window-frame vectors (B, K, ..., 2) -> target-frame components."""
        if self.rot is None:
            return v
        return torch.einsum("bk...i,bkij->bk...j", v, self.rot)

    def to_window(self, v: torch.Tensor) -> torch.Tensor:
        """Target-frame vectors (B, K, ..., 2) -> window-frame components."""
        if self.rot is None:
            return v
        return torch.einsum("bk...j,bkij->bk...i", v, self.rot)


def in_inference_mode(fn, inference: bool):
    """``fn`` to run on another thread under this thread's inference mode (``inference``) and
    without gradients: torch's grad and inference modes are per thread."""
    def run():
        with torch.inference_mode(inference), torch.no_grad():
            return fn()
    return run


class ModalityBranch(nn.Module):
    """Condition ``c_m`` and CVAE of one modality."""

    def __init__(self, modality: str, cfg: ModelConfig, inputs_cfg: InputsConfig, spec: VariantSpec,
                 static_channels: int):
        super().__init__()
        if modality not in MODALITY_KEYS:
            raise ValueError(f"unknown modality {modality!r}; known: {sorted(MODALITY_KEYS)}")
        self.modality = modality
        self.metric = modality in METRIC_MODALITIES
        self.use_env = spec.use_env
        self.use_soc = spec.use_soc
        self.cv_residual = bool(cfg.cv_residual)
        # the Kalman noise is in metres: the frontal (pixel) view keeps a least-squares line
        self.prior = "least_squares" if cfg.prior == "kalman_cv" and not self.metric else cfg.prior
        self.prior_fit_steps = int(cfg.prior_fit_steps)
        self.kalman_noise = (np.asarray(cfg.prior_kalman_meas_std_m, np.float64),
                             np.asarray(cfg.prior_kalman_accel_psd_m2ps3, np.float64))
        self.kalman_adaptive_floor_m = float(cfg.prior_kalman_adaptive_floor_m)
        self.agent_frame_on = bool(cfg.agent_frame) and self.metric
        self.agent_frame_min_step = float(cfg.agent_frame_min_speed_mps) * inputs_cfg.dt_s  # metres per step
        self.inputs_cfg = inputs_cfg
        self.scale = float(cfg.bev_scale_m if self.metric else cfg.frontal_scale_px)
        if modality == "bev":
            self.raster_hw = (inputs_cfg.bev.size_px, inputs_cfg.bev.size_px)
        else:
            self.raster_hw = (inputs_cfg.frontal.height_px, inputs_cfg.frontal.width_px)
        d = cfg.node_dim
        if self.use_env:
            if cfg.cnn_channels[-1] != d:
                raise ValueError(f"cnn_channels[-1] (d_E={cfg.cnn_channels[-1]}) must equal node_dim ({d}): the GNN adds h + f")
            self.external = ExternalEncoder(static_channels, inputs_cfg.observed_steps - 1, tuple(cfg.cnn_channels),
                                            tuple(cfg.cnn_strides), cfg.cnn_kernel, cfg.flow_scale_px,
                                            cfg.cnn_input_pool)
            omega_channels = cfg.cnn_channels[2]
        else:
            self.external = None
            omega_channels = 0
        self.target_encoder = TargetNodeEncoder(d, cfg.node_mlp_layers, omega_channels)
        self.neighbour_encoder = NeighbourNodeEncoder(d, cfg.node_mlp_layers) if self.use_soc else None
        self.gnn = GraphTargetGNN(d, cfg.gnn_dim, cfg.gnn_mlp_layers, cfg.gnn_rounds, cfg.cond_dim)
        steps = inputs_cfg.predicted_steps
        self.encoder = PosteriorEncoder(steps, cfg.cond_dim, tuple(cfg.encoder_hidden), cfg.latent_dim)
        self.decoder = TrajectoryDecoder(steps, cfg.cond_dim, tuple(cfg.decoder_hidden), cfg.latent_dim,
                                         cfg.decoder_basis, cfg.decoder_poly_degree)
        self.scorer = ModeScorer(steps, cfg.cond_dim) if cfg.mode_scorer else None

    # -- geometry ---------------------------------------------------------------------------
    def raster_px(self, batch: dict[str, torch.Tensor], past: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Raster (row, col) pixels of the past positions: ``past`` (filled, the modality's units)
        for "bev" and "frontal"; for "frontal_m" the agents' frontal pixels (``frontal_past_px``)."""
        if self.modality == "bev":
            return bev_metres_to_raster_px(past, self.inputs_cfg.bev)
        if self.modality == "frontal_m":
            past = fill_invalid_steps(batch["frontal_past_px"], batch["past_valid"])[0]
        return frontal_px_to_raster_px(past)

    def agent_mask(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B, K) agents usable as targets/nodes in this modality (``core.model_inputs.view_mask``)."""
        return view_mask(batch, self.modality)

    def neighbour_mask(self, batch: dict[str, torch.Tensor], mask: torch.Tensor) -> torch.Tensor:
        """(B, K) agents that may be neighbours: ``mask`` (the targets, :meth:`agent_mask`), except
        for "frontal_m", whose positions are metres for every tracked agent, seen by the camera
        or not (the tracks-only model's neighbours)."""
        return tracked_mask(batch) if self.modality == "frontal_m" else mask

    # -- condition --------------------------------------------------------------------------
    def condition(self, batch: dict[str, torch.Tensor], frame: AgentFrame | None = None
                  ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """-> ``c`` (B, K, cond_dim), last observed position (B, K, 2) in the modality's
        units, agent mask (B, K). ``frame``: :meth:`agent_frame` of ``batch`` when the caller
        already has it."""
        if frame is None:
            frame = self.agent_frame(batch)
        past_key, static_key, flow_key, _ = MODALITY_KEYS[self.modality]
        valid = batch["past_valid"]
        past, last = fill_invalid_steps(batch[past_key], valid)
        mask = self.agent_mask(batch)
        row, col = self.raster_px(batch, past)
        if self.use_env:
            abs_n = torch.stack([row / self.raster_hw[0] * 2 - 1, col / self.raster_hw[1] * 2 - 1], dim=-1)
        else:  # no Env: no absolute position either (translation-invariant; world-frame pedestrian data)
            abs_n = torch.zeros_like(past)
        past_n = past / self.scale
        last_n = last / self.scale
        neighbor_idx = batch["neighbor_idx"]
        neighbours = self.neighbour_encoder is not None and neighbor_idx.shape[-1] > 0

        def target() -> tuple[torch.Tensor, torch.Tensor]:  # the map CNNs and the target encoder
            if self.external is not None:
                f, omega = self.external(batch[static_key], batch[flow_key], row[..., -1], col[..., -1])
                if self.modality == "frontal_m":  # no camera features where the camera does not see the agent
                    seen = mask.unsqueeze(-1).to(f.dtype)
                    f, omega = f * seen, omega * seen
            else:
                f = omega = None
            past_rel_n = frame.to_agent(past_n - last_n.unsqueeze(-2))
            h_k = self.target_encoder(target_step_features(past_rel_n, torch.zeros_like(last_n), abs_n, valid), omega)
            return (torch.zeros_like(h_k) if f is None else f), h_k  # no map: F = 0 (h^k has F's size)

        def neighbour_states() -> torch.Tensor | None:  # h^j: needs the tracks only
            if not neighbours:
                return None
            rel = relative_step_features(past_n, valid, neighbor_idx)
            if frame.rot is not None:  # x^k - x^j and its step change in target k's frame
                rel = torch.cat([frame.to_agent(rel[..., 0:2]), frame.to_agent(rel[..., 2:4]), rel[..., 4:]], dim=-1)
            return self.neighbour_encoder(rel)

        if torch.is_grad_enabled():  # training: in order (autograd's mode is per thread)
            (f, h_k), h_j = target(), neighbour_states()
        else:  # inference: the neighbour encoder beside the map CNNs (core.helper_thread); same values
            (f, h_k), h_j = beside(target, in_inference_mode(neighbour_states, torch.is_inference_mode_enabled()))
        if neighbours:
            b, k, m = neighbor_idx.shape
            idx = neighbor_idx.clamp(min=0)
            nodes = self.neighbour_mask(batch, mask)
            nb_mask = (neighbor_idx >= 0) & torch.gather(nodes.unsqueeze(1).expand(b, k, k), 2, idx) & mask.unsqueeze(-1)
            f_j = torch.gather(f.unsqueeze(1).expand(b, k, k, f.shape[-1]), 2,
                               idx.unsqueeze(-1).expand(b, k, m, f.shape[-1]))
        else:
            b, k = mask.shape
            nb_mask = torch.zeros(b, k, 0, dtype=torch.bool, device=past.device)
            h_j = f_j = h_k.new_zeros(b, k, 0, h_k.shape[-1])
        c = self.gnn(h_k, f, h_j, f_j, nb_mask)
        return c, last, mask

    def agent_frame(self, batch: dict[str, torch.Tensor]) -> AgentFrame:
        """The kinematic prior (``ModelConfig.prior``) and, with ``agent_frame``, each target's
        frame (x along the prior's velocity; identity below the minimum speed)."""
        past = batch[MODALITY_KEYS[self.modality][0]]
        valid = batch["past_valid"]
        b, k, t, _ = past.shape
        steps_pred = self.inputs_cfg.predicted_steps
        rot = None
        if self.prior == "kalman_cv" and (self.cv_residual or self.agent_frame_on):
            prior_n, vel_per_step = self._kalman_offsets(past, valid, batch["class_ids"])
        elif self.prior == "least_squares" and (self.cv_residual or self.agent_frame_on):
            p_mean, t_mean, vel_per_step = least_squares_line(past, valid, self.prior_fit_steps)
            ahead = (t - 1) + torch.arange(1, steps_pred + 1, device=past.device, dtype=past.dtype)
            fit = p_mean.unsqueeze(-2) + vel_per_step.unsqueeze(-2) * (ahead - t_mean.unsqueeze(-1)).unsqueeze(-1)
            _, last = fill_invalid_steps(past, valid)
            prior_n = (fit - last.unsqueeze(-2)) / self.scale
        else:
            prior_n, vel_per_step = self._constant_velocity_offsets(past, valid)
        if not self.cv_residual:
            prior_n = past.new_zeros(b, k, steps_pred, 2)
        if self.agent_frame_on:
            speed = vel_per_step.norm(dim=-1, keepdim=True)
            moving = speed > self.agent_frame_min_step
            e_x = torch.where(moving, vel_per_step / speed.clamp(min=1e-9), past.new_tensor([1.0, 0.0]))
            e_y = torch.stack([-e_x[..., 1], e_x[..., 0]], dim=-1)
            rot = torch.stack([e_x, e_y], dim=-1)
        return AgentFrame(prior_n, rot)

    def _kalman_offsets(self, past: torch.Tensor, valid: torch.Tensor, class_ids: torch.Tensor
                        ) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised Kalman CV offsets (B, K, T_pred, 2) from the last observed position (the
        window's last step, invalid steps filled) and the filtered velocity (B, K, 2) per step,
        metres; zeros for agents without a valid step. Not differentiated (a fixed prior). With
        ``prior_kalman_adaptive_floor_m`` each agent's measurement noise comes from its history."""
        b, k, t, _ = past.shape
        dt_s = self.inputs_cfg.dt_s
        meas_std, accel_psd = self.kalman_noise
        fut, vel = kalman_cv_prior(past.detach().reshape(b * k, t, 2).cpu().double().numpy(),
                                   valid.reshape(b * k, t).cpu().numpy(), class_ids.reshape(b * k).cpu().numpy(),
                                   dt_s, self.inputs_cfg.predicted_steps, meas_std, accel_psd,
                                   self.kalman_adaptive_floor_m)
        _, last = fill_invalid_steps(past, valid)
        fut_t = torch.from_numpy(fut).to(past).reshape(b, k, -1, 2)
        vel_t = torch.from_numpy(vel * dt_s).to(past).reshape(b, k, 2)
        return (fut_t - last.detach().unsqueeze(-2)) / self.scale, vel_t

    def _constant_velocity_offsets(self, past: torch.Tensor, valid: torch.Tensor
                                   ) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised constant-velocity offsets (B, K, T_pred, 2) from the last valid observed
        position (velocity from the last two valid observations, as
        :func:`crossmodal_ros.core.constant_velocity.constant_velocity_forecast`) and that
        velocity (B, K, 2) per step, in the modality's units."""
        b, k, t, _ = past.shape
        steps_pred = self.inputs_cfg.predicted_steps
        steps = torch.arange(t, device=past.device).expand_as(valid)
        neg = torch.full_like(steps, -1)
        li = last_valid_index(valid)
        pi = torch.where(valid & (steps < li.unsqueeze(-1)), steps, neg).max(-1).values
        x_last = torch.gather(past, 2, li.clamp(min=0).reshape(b, k, 1, 1).expand(b, k, 1, 2)).squeeze(2)
        x_prev = torch.gather(past, 2, pi.clamp(min=0).reshape(b, k, 1, 1).expand(b, k, 1, 2)).squeeze(2)
        gap = (li - pi).clamp(min=1).to(past.dtype).unsqueeze(-1)
        vel_per_step = torch.where((pi >= 0).unsqueeze(-1), (x_last - x_prev) / gap, torch.zeros_like(x_last))
        lead = (t - 1 - li).clamp(min=0).to(past.dtype)  # steps from the last valid one to the window's end
        ahead = lead.unsqueeze(-1) + torch.arange(1, steps_pred + 1, device=past.device, dtype=past.dtype)
        return vel_per_step.unsqueeze(-2) * ahead.unsqueeze(-1) / self.scale, vel_per_step

    def baseline_offsets(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The prior's normalised offsets (B, K, T_pred, 2) in the window frame (zeros when
        ``cv_residual`` is off); the decoder predicts the residual on top of it."""
        return self.agent_frame(batch).prior_n

    def target(self, batch: dict[str, torch.Tensor], last: torch.Tensor, frame: AgentFrame) -> torch.Tensor:
        """What the decoder reconstructs: normalised future offsets from the last observed
        position minus the prior's, in the target's frame, (B, K, T_pred, 2)."""
        future = batch[MODALITY_KEYS[self.modality][3]]
        return frame.to_agent((future - last.unsqueeze(-2)) / self.scale - frame.prior_n)

    def positions(self, decoded: torch.Tensor, last: torch.Tensor, frame: AgentFrame) -> torch.Tensor:
        """Decoder output (B, K, N, T_pred, 2) -> absolute positions in the modality's frame and units."""
        offsets = frame.to_window(decoded) + frame.prior_n.unsqueeze(2)
        return offsets * self.scale + last.unsqueeze(2).unsqueeze(2)

    def decoded(self, positions: torch.Tensor, last: torch.Tensor, frame: AgentFrame) -> torch.Tensor:
        """Inverse of :meth:`positions`: absolute positions (B, K, M, T_pred, 2) -> decoder space."""
        offsets = (positions - last.unsqueeze(2).unsqueeze(2)) / self.scale - frame.prior_n.unsqueeze(2)
        return frame.to_agent(offsets)


class SharedCrossModalModel(nn.Module):
    """Paper §3: per-modality branches sharing one latent space N(0, I)."""

    def __init__(self, cfg: ModelConfig, inputs_cfg: InputsConfig, spec: VariantSpec,
                 static_channels: dict[str, int]):
        super().__init__()
        self.cfg = cfg
        self.inputs_cfg = inputs_cfg
        self.spec = spec
        self.modalities = tuple(cfg.modalities)
        self.branches = nn.ModuleDict({m: ModalityBranch(m, cfg, inputs_cfg, spec, static_channels.get(m, 0))
                                       for m in self.modalities})
        if spec.fusion:
            if len(self.modalities) < 2:
                raise ValueError("the fusion variant needs two modalities")
            self.fuse = nn.Linear(cfg.cond_dim * len(self.modalities), cfg.cond_dim)
        else:
            self.fuse = None
        #: The kinematic handoff (``core.handoff``) :meth:`apply_handoff` applies to the published
        #: modes; ``None``: off. Set from a checkpoint by ``model_from_checkpoint``; test time only.
        self.handoff: Handoff | None = None

    @property
    def latent_dim(self) -> int:
        return self.cfg.latent_dim

    # -- conditions -------------------------------------------------------------------------
    def conditions(self, batch: dict[str, torch.Tensor], modalities: tuple[str, ...]
                   ) -> dict[str, tuple[torch.Tensor, torch.Tensor, torch.Tensor, AgentFrame]]:
        """``{m: (c_m, last_m, mask_m, frame_m)}`` for the requested output modalities. With
        fusion, every c_m is the fusion of all branches' conditions (a modality's part is zero
        for agents it does not see) and every modality's inputs are required."""
        needed = modalities if self.fuse is None else self.modalities
        frames = {m: self.branches[m].agent_frame(batch) for m in needed}
        raw = {m: (*self.branches[m].condition(batch, frames[m]), frames[m]) for m in needed}
        if self.fuse is None:
            return raw
        parts = [raw[m][0] * raw[m][2].unsqueeze(-1).to(raw[m][0].dtype) for m in self.modalities]
        fused = self.fuse(torch.cat(parts, dim=-1))
        return {m: (fused, *raw[m][1:]) for m in modalities}

    # -- training ---------------------------------------------------------------------------
    def forward(self, batch: dict[str, torch.Tensor], num_samples: int = 1, cross_terms: bool | None = None,
                generator: torch.Generator | None = None, zero_z: bool = False, mode_candidates: int = 0) -> dict:
        """Training pass. Returns ``{"views": {m: view}, "cross": {"<dec>|<enc>": view}}`` where a
        view has ``pred`` (B, K, N, T, 2) decoded from N posterior samples and ``target``
        (B, K, T, 2), both normalised offsets from the last observed position minus the
        constant-velocity baseline (differences are those of the trajectories, in normalised units), ``step_mask`` (B, K, T) bool, ``agent_mask`` (B, K) bool, and for
        "views" also ``mu``/``logvar`` (B, K, latent) and, with ``zero_z``, ``pred_zero``
        (B, K, 1, T, 2) decoded from z = 0 (the N = 1 prediction), and with a mode scorer and
        ``mode_candidates`` M > 1 ``mode_candidates`` (B, K, M, T, 2) decoded (without gradient)
        from z = 0 and M - 1 prior draws with their ``mode_logits`` (B, K, M). Cross entries decode modality ``dec``'s
        future from z ~ q_enc (only agents seen in both)."""
        if cross_terms is None:
            cross_terms = self.spec.cross_terms
        conds = self.conditions(batch, self.modalities)
        views, posteriors = {}, {}
        for m in self.modalities:
            branch = self.branches[m]
            c, last, mask, frame = conds[m]
            target, step_mask = self.targets(batch, m, last, mask, frame)
            mu, logvar = branch.encoder(target, step_mask, c)
            eps = torch.randn(*mu.shape[:-1], num_samples, mu.shape[-1], generator=generator, device=mu.device)
            z = mu.unsqueeze(-2) + torch.exp(0.5 * logvar).unsqueeze(-2) * eps
            posteriors[m] = z
            views[m] = {"pred": branch.decoder(z, c), "target": target, "step_mask": step_mask,
                        "agent_mask": mask & step_mask.any(-1), "mu": mu, "logvar": logvar}
            if zero_z:
                views[m]["pred_zero"] = branch.decoder(z.new_zeros(*mu.shape[:-1], 1, mu.shape[-1]), c)
            if branch.scorer is not None and mode_candidates > 1:
                # the scorer learns from what test time offers it: z = 0 and prior draws
                with torch.no_grad():
                    zc = torch.randn(*mu.shape[:-1], mode_candidates, mu.shape[-1], generator=generator, device=mu.device)
                    zc[..., 0, :] = 0
                    candidates = branch.decoder(zc, c)
                views[m]["mode_candidates"] = candidates
                views[m]["mode_logits"] = branch.scorer(candidates, c.detach())
        cross = {}
        if cross_terms:
            for m in self.modalities:
                for other in self.modalities:
                    if other == m:
                        continue
                    c = conds[m][0]
                    both = views[m]["agent_mask"] & views[other]["agent_mask"]
                    cross[f"{m}|{other}"] = {"pred": self.branches[m].decoder(posteriors[other], c),
                                             "target": views[m]["target"],
                                             "step_mask": views[m]["step_mask"] & both.unsqueeze(-1),
                                             "agent_mask": both}
        return {"views": views, "cross": cross}

    def targets(self, batch: dict[str, torch.Tensor], modality: str, last: torch.Tensor, mask: torch.Tensor,
                frame: AgentFrame) -> tuple[torch.Tensor, torch.Tensor]:
        """What a branch learns to reconstruct, from its ``conditions`` entry: (target (B, K,
        T_pred, 2) in the decoder's space, step_mask (B, K, T_pred) bool: the steps that are
        targets; frontal: only where the pixel position is meaningful)."""
        step_mask = batch["future_valid"] & mask.unsqueeze(-1)
        if modality == "frontal":  # "frontal_m" predicts metres: every future step is a target
            if "frontal_future_in_front" in batch:
                step_mask = step_mask & batch["frontal_future_in_front"]  # pixel target meaningful
            fr = self.inputs_cfg.frontal
            step_mask = step_mask & frontal_target_in_range(batch["frontal_future_px"], fr.width_px, fr.height_px)
        return self.branches[modality].target(batch, last, frame), step_mask

    # -- inference --------------------------------------------------------------------------
    def supports_handoff(self, modality: str = "bev") -> bool:
        """Whether :meth:`apply_handoff` can run for ``modality``: a branch in metres ("bev",
        "frontal_m") with a mode scorer and a Kalman prior (whose per-class noise the filter path uses)."""
        branch = self.branches[modality] if modality in self.branches else None
        return (branch is not None and branch.metric and branch.scorer is not None
                and len(branch.kalman_noise[0]) > 0)

    def apply_handoff(self, inputs: dict[str, torch.Tensor], modality: str, modes: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
        """The kinematic handoff (``core.handoff``; branches in metres only) on :meth:`predict_modes`'
        modes (B, K, M, T, 2): each handed-off agent's first mode (the most probable) becomes its
        ``kalman_cv_adaptive`` path, and the others' first mode moves their class's
        ``toward_filter`` fraction of the way to it; the other modes, the samples and the mode
        probabilities stay the model's. Returns the modes and each agent's fraction of the way
        (B, K) float32: 1 handed off, 0 untouched (all 0 without ``handoff``)."""
        b, k = modes.shape[:2]
        none = np.zeros((b, k), np.float32)
        if self.handoff is None or k == 0 or not self.supports_handoff(modality):
            return modes, none
        past, valid = inputs[MODALITY_KEYS[modality][0]], inputs["past_valid"]
        t = past.shape[2]
        weight, future = kinematic_handoff(past.reshape(b * k, t, 2).cpu().double().numpy(),
                                           valid.reshape(b * k, t).cpu().numpy(),
                                           inputs["class_ids"].reshape(b * k).cpu().numpy(), self.inputs_cfg.dt_s,
                                           self.inputs_cfg.predicted_steps, *self.branches[modality].kalman_noise,
                                           self.handoff)
        moved = weight > 0
        if not moved.any():
            return modes, none
        out = modes.reshape(b * k, *modes.shape[2:]).copy()
        out[moved, 0] = moved_top_modes(out[moved, 0], future, weight[moved]).astype(out.dtype)
        return out.reshape(modes.shape), weight.astype(np.float32).reshape(b, k)

    @torch.inference_mode()
    def predict(self, inputs: dict[str, torch.Tensor], modality: str, num_samples: int = 1,
                generator: torch.Generator | None = None, latent_scale: float = 1.0
                ) -> tuple[torch.Tensor, torch.Tensor]:
        """Test time, one modality: ``c_m`` from that modality's inputs only (fusion: both), z = 0
        for ``num_samples == 1``, z ~ N(0, latent_scale^2 I) otherwise, decoder ``p_m``.

        ``inputs``: batched dict (see module docstring). Returns ``(positions, agent_mask)``:
        positions (B, K, N, T_pred, 2) absolute, in metres in the window frame for "bev" and
        pixels in the first step's image for "frontal"; agent_mask (B, K) bool (rows of other
        agents are meaningless). The raw model (no kinematic handoff, :meth:`apply_handoff`)."""
        if modality not in self.branches:
            raise ValueError(f"model has no {modality!r} branch; it has {list(self.branches)}")
        if inputs["past_valid"].shape[1] == 0:  # a window without agents
            b = inputs["past_valid"].shape[0]
            return (torch.zeros(b, 0, num_samples, self.inputs_cfg.predicted_steps, 2),
                    torch.zeros(b, 0, dtype=torch.bool))
        c, last, mask, frame = self.conditions(inputs, (modality,))[modality]
        b, k, _ = c.shape
        if num_samples == 1:
            z = c.new_zeros(b, k, 1, self.latent_dim)
        else:
            z = latent_scale * torch.randn(b, k, num_samples, self.latent_dim, generator=generator, device=c.device)
        branch = self.branches[modality]
        return branch.positions(branch.decoder(z, c), last, frame), mask

    def predict_window(self, inputs: ModelInputs, modality: str, num_samples: int = 1,
                       generator: torch.Generator | None = None, latent_scale: float = 1.0) -> np.ndarray:
        """One unbatched window -> (K, N, T_pred, 2) float32 numpy, units as :meth:`predict`."""
        batch = {k: torch.from_numpy(np.ascontiguousarray(v)).unsqueeze(0) for k, v in inputs.as_dict().items()}
        positions, _ = self.predict(batch, modality, num_samples, generator, latent_scale)
        return positions[0].numpy().astype(np.float32)

    def has_mode_scorer(self, modality: str) -> bool:
        """Whether ``modality``'s branch has a mode-probability head (:meth:`predict_modes`)."""
        return modality in self.branches and self.branches[modality].scorer is not None

    @torch.inference_mode()
    def predict_modes(self, inputs: dict[str, torch.Tensor], modality: str, num_samples: int, num_modes: int,
                      generator: torch.Generator | None = None, latent_scale: float = 1.0, mode_samples: int = 0
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Batched: (samples (B, K, N, T_pred, 2), modes (B, K, M, T_pred, 2), mode probabilities
        (B, K, M) or ``None``) as float32 numpy, units as :meth:`predict`.

        Sample 0 is z = 0 (the N = 1 prediction); the others are prior draws (times
        ``latent_scale``: below 1 draws closer to the prior's mode, "truncation"). With a mode
        scorer, the modes are z = 0 and ``num_modes - 1`` k-means centres of the other samples
        (``core.modes.select_modes``), ordered by the scorer's softmax, most probable first;
        without one, modes are the first samples and the probabilities ``None`` (the caller
        clusters the samples itself). ``mode_samples`` > 0: the modes come from that many draws
        (z = 0 first), of which the first ``num_samples`` are the returned samples; 0 = from the
        ``num_samples`` samples. The raw model: :meth:`apply_handoff` adds the kinematic handoff."""
        steps = self.inputs_cfg.predicted_steps
        b, k = inputs["past_valid"].shape[:2]
        branch = self.branches[modality]
        mode_samples = int(mode_samples) or num_samples
        has_scorer = branch.scorer is not None and mode_samples >= 2 and num_modes >= 2
        m_out = num_modes if has_scorer else 1
        if k == 0:
            return (np.zeros((b, 0, num_samples, steps, 2), np.float32), np.zeros((b, 0, m_out, steps, 2), np.float32),
                    np.zeros((b, 0, m_out), np.float32) if has_scorer else None)
        c, last, mask, frame = self.conditions(inputs, (modality,))[modality]
        samples, modes = self.mode_candidates(c, last, frame, modality, num_samples, num_modes if has_scorer else 1,
                                              generator, latent_scale, mode_samples)
        if not has_scorer:
            return samples, modes, None
        logits = branch.scorer(branch.decoded(torch.from_numpy(modes).to(c.device), last, frame), c)
        probs = torch.softmax(logits, dim=-1).cpu().numpy()
        order = np.argsort(-probs, axis=-1, kind="stable")
        modes = np.take_along_axis(modes, order[..., None, None], axis=2)
        return samples, modes, np.take_along_axis(probs, order, axis=-1).astype(np.float32)

    def mode_candidates(self, c: torch.Tensor, last: torch.Tensor, frame: AgentFrame, modality: str,
                        num_samples: int, num_modes: int, generator: torch.Generator | None = None,
                        latent_scale: float = 1.0, mode_samples: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """What the mode scorer ranks at test time, from a branch's condition (``conditions``):
        (samples (B, K, N, T_pred, 2), candidates (B, K, num_modes, T_pred, 2)) float32 numpy,
        absolute positions in the modality's frame and units. Sample 0 is z = 0, the others
        prior draws times ``latent_scale``; the candidates are z = 0 and ``num_modes - 1``
        k-means centres of the other draws (``mode_samples`` draws, 0 = ``num_samples``, of
        which the first ``num_samples`` are the samples; ``ModelConfig.mode_centres`` "around_z0":
        a k-means in which z = 0 is a fixed centre, ``core.modes.centres_around``); ``num_modes`` 1:
        z = 0 alone.
        The scorer's refit (``training/scorer_refit.py``) learns on exactly these."""
        b, k = c.shape[:2]
        steps = self.inputs_cfg.predicted_steps
        branch = self.branches[modality]
        mode_samples = int(mode_samples) or num_samples
        z = latent_scale * torch.randn(b, k, max(num_samples, mode_samples), self.latent_dim, generator=generator,
                                       device=c.device)
        z[..., 0, :] = 0
        drawn = branch.positions(branch.decoder(z, c), last, frame).cpu().numpy().astype(np.float32)
        samples = drawn[:, :, :num_samples]
        if num_modes < 2 or mode_samples < 2:
            return samples, drawn[:, :, :1]
        others = drawn[:, :, 1:mode_samples].reshape(b * k, mode_samples - 1, steps, 2)
        if self.cfg.mode_centres == "around_z0":
            centres = centres_around(others, drawn[:, :, 0].reshape(b * k, steps, 2), num_modes - 1)
        else:
            centres = select_modes(others, num_modes - 1).trajectories
        return samples, np.concatenate([drawn[:, :, :1], centres.reshape(b, k, -1, steps, 2)], axis=2)

    def predict_window_modes(self, inputs: ModelInputs, modality: str, num_samples: int, num_modes: int,
                             generator: torch.Generator | None = None, latent_scale: float = 1.0,
                             mode_samples: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
        """One unbatched window, as the node publishes it: :meth:`predict_modes` then
        :meth:`apply_handoff`, without the batch dimension; the last item is each agent's fraction of
        the way to the filter's path (K,) (1 = handed off)."""
        batch = {k: torch.from_numpy(np.ascontiguousarray(v)).unsqueeze(0) for k, v in inputs.as_dict().items()}
        samples, modes, probs = self.predict_modes(batch, modality, num_samples, num_modes, generator, latent_scale,
                                                   mode_samples)
        modes, toward = self.apply_handoff(batch, modality, modes)
        return samples[0], modes[0], None if probs is None else probs[0], toward[0]


class TrajectoryOnlyModel(SharedCrossModalModel):
    """No Env: past tracks only, top-down ("bev") positions in metres. For the node's
    ``motion_only`` branch and for pedestrian datasets (ETH/UCY) without rasters."""

    def __init__(self, cfg: ModelConfig, inputs_cfg: InputsConfig, spec: VariantSpec,
                 static_channels: dict[str, int] | None = None):
        if spec.use_env or spec.fusion:
            raise ValueError("the trajectory-only model has no Env and no fusion")
        if tuple(cfg.modalities) != ("bev",):
            raise ValueError(f"the trajectory-only model has the 'bev' modality only, got {cfg.modalities}")
        super().__init__(cfg, inputs_cfg, spec, {})
