"""The learned shared cross-modal model behind the ``Predictor`` interface.

``lidar`` runs the top-down (bev) encoder and decoder only; ``rgb`` runs the camera branch: in a
checkpoint with one, ``frontal_m``, which predicts the window frame's metres from the tracks and
the camera's rasters; otherwise the paper's frontal branch, whose pixel trajectories are
back-projected to the ground plane of the window frame. Agents the camera does not serve (out of
view, or with a pixel mode above the horizon) get the ``motion_only`` predictor's forecast
(constant velocity without one); ``motion_only`` is served by the
``motion_only`` predictor (a tracks-only model or the best kinematic baseline; constant velocity
when none is given). A tracks-only (``trajectory_only``)
checkpoint serves every branch from the tracks alone. One batched forward pass per window.

Modes: with a mode-probability head the model publishes z = 0 and scored cluster centres
(``SharedCrossModalModel.predict_modes``); without one the samples are clustered and the
probabilities are the cluster masses (``core.modes.select_modes``).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import torch

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.frontal import frontal_camera, frontal_xy_from_px
from crossmodal_ros.core.inputs import build_model_inputs
from crossmodal_ros.core.model_inputs import CAMERA_MODALITIES, METRIC_MODALITIES, InputsConfig
from crossmodal_ros.core.modes import DEFAULT_NUM_MODES, mode_means, published_modes
from crossmodal_ros.core.predictor import CONSTANT_VELOCITY, Predictor, current_positions, to_output_frame
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import BRANCH_LIDAR, BRANCH_MOTION_ONLY, BRANCH_RGB, Predictions, Window
from crossmodal_ros.networks.tracing import recorded_inputs, trace_parts

LOG = logging.getLogger(__name__)
MODALITY_OF_BRANCH = {BRANCH_LIDAR: "bev", BRANCH_RGB: "frontal"}
#: The camera branch in metres, which serves ``rgb`` in place of "frontal" where a checkpoint has it.
CAMERA_IN_METRES = "frontal_m"


class LearnedPredictor:
    """``model`` is a ``SharedCrossModalModel`` in eval mode; ``name`` is reported in diagnostics;
    ``motion_only`` serves the ``motion_only`` branch (default: constant velocity);
    ``mode_samples``: latent draws the modes are built from (0 = the ``num_samples`` samples)."""

    def __init__(self, model, inputs: InputsConfig, name: str, num_samples: int, seed: int = 0,
                 num_modes: int = DEFAULT_NUM_MODES, mode_temperature: float = 1.0,
                 motion_only: Predictor | None = None, latent_scale: float = 1.0, mode_samples: int = 0):
        self.model, self.inputs, self.name, self.num_samples = model, inputs, name, num_samples
        self.num_modes, self.mode_temperature, self.latent_scale = num_modes, mode_temperature, latent_scale
        self.mode_samples = int(mode_samples)
        self.generator = torch.Generator().manual_seed(seed)
        self.tracks_only = bool(getattr(getattr(model, "spec", None), "trajectory_only", False))
        self.motion_only = motion_only
        self.traced_networks: tuple[str, ...] = ()  # "<modality>.<network>" run as TorchScript traces

    @property
    def handoff_text(self) -> str:
        """The model's kinematic handoff in words (``core.handoff``), "none" without one."""
        handoff = getattr(self.model, "handoff", None)
        return handoff.describe() if handoff is not None else "none"

    @property
    def mode_draws(self) -> int:
        """Latent draws the modes are built from (``mode_samples``, or the samples when it is 0)."""
        return self.mode_samples or self.num_samples

    def modality(self, branch: str) -> str | None:
        """The model view that serves ``branch`` (None: the motion-only predictor serves it)."""
        if self.tracks_only:
            return "bev"
        if branch == BRANCH_RGB and CAMERA_IN_METRES in self.model.branches:
            return CAMERA_IN_METRES
        if branch == BRANCH_MOTION_ONLY or MODALITY_OF_BRANCH[branch] not in self.model.branches:
            return None
        return MODALITY_OF_BRANCH[branch]

    def backend_name(self, branch: str) -> str:
        modality = self.modality(branch)
        if modality is None:
            return self.motion_only.backend_name(branch) if self.motion_only is not None else CONSTANT_VELOCITY
        return f"{self.name}:{'tracks' if self.tracks_only else modality}"

    def step(self, window: Window, branch: str) -> Predictions:
        a = window.agents
        modality = self.modality(branch)
        if modality in CAMERA_MODALITIES and window.camera is None:
            modality = None
        if modality is None and self.motion_only is not None:
            return self.motion_only.step(window, branch)
        stage: dict[str, float] = {}
        handed_off = moved_toward = None  # (A,) bool: top mode the filter's path / moved part of the way
        cv = constant_velocity_forecast(a.past_xy_m, a.past_valid, window.dt_s, self.inputs.predicted_steps)
        backend = self.backend_name(branch) if modality is not None else CONSTANT_VELOCITY
        frontal_px = None
        scored = None  # (modes, probabilities) from the model's mode-probability head
        handoff_paths = None  # (K, T, 2): the handoff's top paths where the head could not score
        unserved = None  # rgb: (A,) bool, the agents the camera branch could not serve
        if modality is None or a.num_agents == 0:
            traj_window = cv
            backend = CONSTANT_VELOCITY if modality is None else backend
        else:
            # the fusion variant conditions every view on both views' inputs: build them all
            needed = tuple(self.model.modalities) if getattr(getattr(self.model, "spec", None), "fusion", False) \
                else (modality,)
            rasters = not self.tracks_only
            if modality == CAMERA_IN_METRES:  # the tracks in metres and the camera's rasters
                needed, rasters = ("bev", "frontal"), False
            inputs = build_model_inputs(window, self.inputs, modalities=needed, timings=stage, rasters=rasters)
            t0 = time.perf_counter()
            if self.model.has_mode_scorer(modality):
                out, mode_out, mode_probs, toward = self.model.predict_window_modes(
                    inputs, modality, self.num_samples, self.num_modes, self.generator, self.latent_scale,
                    self.mode_samples)
                handed_off, moved_toward = toward >= 1.0, (toward > 0) & (toward < 1.0)
            else:
                out = self.model.predict_window(inputs, modality, self.num_samples, self.generator, self.latent_scale)
                mode_out = mode_probs = None
            stage["network"] = (time.perf_counter() - t0) * 1e3
            if modality in METRIC_MODALITIES:
                traj_window = out
                if modality == CAMERA_IN_METRES:  # the agents the camera does not see: motion_only
                    unserved = ~inputs.frontal_valid.astype(bool)
                if mode_probs is not None:
                    scored = (mode_out, mode_probs)
                else:  # too few samples to score: the modes are clustered from the raw samples below,
                    # and a handed-off agent's top mode is still the filter's path (mode_out's first)
                    handoff_paths = None if mode_out is None else mode_out[:, 0]
            else:
                cam = frontal_camera(window.camera, self.inputs.frontal)
                xy, ok = frontal_xy_from_px(out, cam)
                # agents the camera does not see, or modes above the horizon: constant velocity
                usable = ok.all(axis=(1, 2)) & inputs.frontal_valid.astype(bool)
                fallback = np.broadcast_to(cv, out.shape)
                traj_window = np.where(usable[:, None, None, None], xy, fallback).astype(np.float32)
                frontal_px = np.where(usable[:, None, None, None], out, np.nan).astype(np.float32)
                if mode_probs is not None:
                    mode_xy, mode_ok = frontal_xy_from_px(mode_out, cam)
                    usable = usable & mode_ok.all(axis=(1, 2))
                    k = mode_out.shape[1]
                    mode_xy = np.where(usable[:, None, None, None], mode_xy,
                                       np.broadcast_to(cv[:, :1], mode_out.shape)).astype(np.float32)
                    # agents served by the fallback: one constant-velocity mode with probability 1
                    probs = np.where(usable[:, None], mode_probs, np.eye(1, k, dtype=np.float32))
                    scored = (mode_xy, probs)
                    frontal_px = np.where(usable[:, None, None, None], mode_out, np.nan).astype(np.float32)
                unserved = ~usable
        t0 = time.perf_counter()
        moved = None if handed_off is None else handed_off | moved_toward
        modes = published_modes(traj_window, self.num_modes, self.mode_temperature, scored, moved, handoff_paths)
        if scored is None and frontal_px is not None:  # the pixel modes: the same clusters, averaged in the image
            frontal_px = mode_means(frontal_px, modes.assignment, modes.num_modes)
        stage["modes"] = (time.perf_counter() - t0) * 1e3
        samples = to_output_frame(traj_window, window) if traj_window.shape[1] > 1 else None
        trajectories, probabilities = to_output_frame(modes.trajectories, window), modes.probabilities
        served_by_motion_only = None
        if unserved is not None and unserved.any() and self.motion_only is not None:
            served_by_motion_only = unserved
            t0 = time.perf_counter()
            # the whole window, so that the tracks model sees every neighbour
            other = self.motion_only.step(window, BRANCH_MOTION_ONLY)
            trajectories, probabilities, samples = rows_from(other, unserved, trajectories, probabilities, samples)
            handed_off = rows_from_mask(handed_off, other.handed_off, unserved)
            moved_toward = rows_from_mask(moved_toward, other.moved_toward_filter, unserved)
            stage["motion_only"] = (time.perf_counter() - t0) * 1e3
        return Predictions(
            stamp_ns=window.stamp_ns, frame_id=window.odom_frame_id, track_ids=a.track_ids, class_ids=a.class_ids,
            trajectories=trajectories, scores=probabilities, branch=branch,
            backend=backend, dt_s=window.dt_s, frontal_px=frontal_px, current_xy=current_positions(window),
            stage_ms=stage, probabilities=probabilities, samples=samples,
            handed_off=handed_off if handed_off is not None and handed_off.any() else None,
            moved_toward_filter=moved_toward if moved_toward is not None and moved_toward.any() else None,
            motion_only=served_by_motion_only,
        )


def rows_from_mask(mine: np.ndarray | None, other: np.ndarray | None, rows: np.ndarray) -> np.ndarray:
    """A per-agent mask (A,) bool: ``other``'s value on ``rows`` (False where it has none), ``mine``
    elsewhere (False where there is none)."""
    out = np.zeros(len(rows), bool) if mine is None else mine.copy()
    out[rows] = False if other is None else other[rows]
    return out


def rows_from(other: Predictions, rows: np.ndarray, trajectories: np.ndarray, probabilities: np.ndarray,
              samples: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``trajectories`` (A, K, T, 2), ``probabilities`` (A, K) and ``samples`` (A, N, T, 2) or None,
    with the agents in ``rows`` (A,) bool taken from ``other`` (the same agents, the same frame).
    Its modes fill the first slots (renormalised if it has more than K); slots beyond its modes
    repeat its top path with probability 0; a sample count that differs from N gives its top path
    as every sample."""
    k = min(trajectories.shape[1], other.trajectories.shape[1])
    traj, prob = trajectories.copy(), probabilities.copy()
    traj[rows] = other.trajectories[rows, :1]
    traj[rows, :k] = other.trajectories[rows, :k]
    taken = other.probabilities[rows, :k]
    prob[rows] = 0.0
    prob[rows, :k] = taken / np.maximum(taken.sum(axis=1, keepdims=True), 1e-12)
    if samples is not None:
        samples = samples.copy()
        same = other.samples is not None and other.samples.shape[1] == samples.shape[1]
        samples[rows] = other.samples[rows] if same else other.trajectories[rows, :1]
    return traj, prob, samples


def warm_up_window(inputs: InputsConfig) -> Window:
    """A small synthetic window (two moving agents, no sensor data, a KITTI-like camera) used to
    run each branch once at start-up, so the first real cycle does not pay for lazy allocations."""
    from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
    from crossmodal_ros.core.types import AgentHistory

    T = inputs.observed_steps
    xy = np.stack([np.stack([np.linspace(5.0, 9.0, T), np.zeros(T)], axis=1),
                   np.stack([np.linspace(12.0, 12.0, T), np.linspace(3.0, 1.0, T)], axis=1)])
    agents = AgentHistory(track_ids=np.array([1, 2]), class_ids=np.array([0, 3]), past_xy_m=xy,
                          past_yaw_rad=np.zeros((2, T)), past_valid=np.ones((2, T), bool),
                          extent_m=np.array([[4.0, 1.8, 1.5], [0.6, 0.6, 1.7]]), z_m=np.array([0.75, 0.85]),
                          neighbor_idx=np.full((2, inputs.num_neighbors), -1, np.int64))
    camera = PinholeCamera(K=np.array([[360.8, 0.0, 304.8], [0.0, 360.8, 86.5], [0.0, 0.0, 1.0]]), width=621,
                           height=188, T_ego_from_camera=camera_extrinsics((1.6, 0.0, 1.5), (0.0, 0.0, 0.0)))
    steps = np.arange(T, dtype=np.int64) * int(round(inputs.dt_s * NS_PER_S))
    return Window(stamp_ns=int(steps[-1]), step_stamps_ns=steps, dt_s=inputs.dt_s, odom_frame_id="odom",
                  T_odom_from_window=np.eye(3), ego_xyyaw_in_window=np.zeros((T, 3)), agents=agents,
                  clouds=(None,) * T, images=(None,) * T, labels=(None,) * T, T_ego_from_lidar=np.eye(4),
                  camera=camera)


def load_learned_predictor(path: Path, num_samples: int, num_modes: int = DEFAULT_NUM_MODES,
                           mode_temperature: float = 0.0, latent_scale: float = 0.0, mode_samples: int = 0,
                           kinematic_handoff: bool = True, torchscript: bool = False
                           ) -> tuple[LearnedPredictor, str, InputsConfig]:
    """Load a checkpoint; raises ``PredictorLoadError`` with one line on any problem.
    ``mode_temperature`` / ``latent_scale`` / ``mode_samples``: > 0 overrides, 0 = the checkpoint's
    fitted value (``checkpoint.resolve_inference``). ``kinematic_handoff`` False drops the
    checkpoint's handoff (``core.handoff``). ``torchscript``: run the networks as traces recorded
    on the warm-up pass (``networks.tracing``; the same predictions)."""
    from crossmodal_ros.inference.predictor_loading import PredictorLoadError
    from crossmodal_ros.inference.checkpoint import (inputs_config_of, load_checkpoint, model_from_checkpoint,
                                                     resolve_inference)

    try:
        ckpt = load_checkpoint(path)
        inputs = inputs_config_of(ckpt)
        model = model_from_checkpoint(ckpt)
    except Exception as err:  # noqa: BLE001 - corrupt/incompatible files fail in many ways
        first_line = (str(err).strip().splitlines() or [""])[0]
        raise PredictorLoadError(f"cannot load model.checkpoint '{path}': {type(err).__name__}: {first_line}") from None
    if model.handoff is not None and (not kinematic_handoff or not model.supports_handoff()):
        if kinematic_handoff:
            LOG.warning("%s: its kinematic handoff needs a mode scorer and a Kalman prior: not applied",
                        Path(path).name)
        model.handoff = None
    name = str(ckpt.get("name") or ckpt.get("variant") or Path(path).stem)
    settings, source = resolve_inference(ckpt, latent_scale, mode_temperature, mode_samples)
    predictor = LearnedPredictor(model, inputs, name, num_samples, num_modes=num_modes,
                                 mode_temperature=settings["mode_temperature"], latent_scale=settings["latent_scale"],
                                 mode_samples=int(settings["mode_samples"]))
    LOG.info("%s: latent_scale %g (%s), mode_temperature %g (%s), mode_samples %d (%s), kinematic handoff: %s",
             Path(path).name, predictor.latent_scale, source["latent_scale"], predictor.mode_temperature,
             source["mode_temperature"], predictor.mode_draws, source["mode_samples"], predictor.handoff_text)
    window = warm_up_window(inputs)
    if torchscript:
        draws = predictor.generator.get_state()  # the recording pass must not shift the latent draws
        with recorded_inputs(model) as recorded:
            for branch in (BRANCH_LIDAR, BRANCH_RGB):
                predictor.step(window, branch)
        predictor.generator.set_state(draws)
        predictor.traced_networks = tuple(f"{m}.{p}" for m, p in sorted(trace_parts(model, recorded)))
    for branch in (BRANCH_LIDAR, BRANCH_RGB):  # first passes are several times slower than the rest
        predictor.step(window, branch)
    return predictor, name, inputs
