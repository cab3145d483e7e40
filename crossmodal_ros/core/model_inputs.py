"""The tensor contract between input building (core), datasets (data) and the networks.

One ``ModelInputs`` per window. K agents, T_obs = 5 observed steps, T_pred = 10 future steps,
both at dt = 0.4 s. Top-down ("bev") quantities are metres in the window frame (ego frame at
the first observed step); frontal quantities are pixels in the first step's camera image at
the frontal resolution (414 x 125 by default).

Arrays (numpy; float32 unless stated):
- ``bev_static``      (C_bev, H_bev, W_bev)   static map S from the point cloud (+ labels)
- ``bev_flow``        (T_obs-1, 2, H_bev, W_bev) optical flow between consecutive box rasters, px
- ``bev_past_m``      (K, T_obs, 2)
- ``frontal_static``  (C_fr, H_fr, W_fr)      static map S: label one-hot / image, no LiDAR
- ``frontal_flow``    (T_obs-1, 2, H_fr, W_fr) px
- ``frontal_past_px`` (K, T_obs, 2)
- ``frontal_valid``   (K,) bool  agent visible in the first step's image over the whole past
- ``past_valid``      (K, T_obs) bool
- ``class_ids``       (K,) int64, ``track_ids`` (K,) int64
- ``neighbor_idx``    (K, M) int64, -1 padded
- ``bev_future_m``    (K, T_pred, 2), ``frontal_future_px`` (K, T_pred, 2), ``future_valid``
  (K, T_pred) bool: training/evaluation targets; ``None`` online.
Fields of a modality that was not built are ``None`` (the LiDAR branch online builds only bev,
the RGB branch only frontal).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

#: Model views whose positions and futures are metres in the window frame: the top-down view and
#: ``frontal_m``, the camera branch that predicts metres from the frontal view's rasters.
METRIC_MODALITIES: tuple[str, ...] = ("bev", "frontal_m")
#: Model views that see only the agents the camera sees (``frontal_valid``): the paper's frontal
#: view (pixels) and ``frontal_m``.
CAMERA_MODALITIES: tuple[str, ...] = ("frontal", "frontal_m")


def tracked_mask(batch: dict):
    """(B, K) bool, the window's tracked agents: a valid past step, and in ``agent_mask`` where the
    batch has one. ``batch``: ``ModelInputs`` fields with a leading batch dimension, torch or numpy."""
    mask = batch["past_valid"].any(-1)
    return mask & batch["agent_mask"] if "agent_mask" in batch else mask


def view_mask(batch: dict, view: str):
    """(B, K) bool, the tracked agents ``view`` sees: :func:`tracked_mask`, and for the camera views
    (:data:`CAMERA_MODALITIES`) only those the camera sees (``frontal_valid``, where the batch has it)."""
    mask = tracked_mask(batch)
    return mask & batch["frontal_valid"] if view in CAMERA_MODALITIES and "frontal_valid" in batch else mask


@dataclass(frozen=True)
class BevConfig:
    """Top-down raster: ``size_px`` x ``size_px`` cells of ``resolution_m``; row 0 is the far
    front (x = x_max), column 0 is the left edge (y = +y_extent). ``x_min_m`` is the rear edge
    in the window frame (default -40: centred on the ego, 80 m longitudinal, +-40 m lateral)."""

    resolution_m: float = 0.5
    size_px: int = 160
    x_min_m: float = -40.0
    max_height_m: float = 4.0
    ground_z_tolerance_m: float = 0.25
    semantic_channels: bool = True


@dataclass(frozen=True)
class FrontalConfig:
    """Frontal view at ``width_px`` x ``height_px`` (paper: 414 x 125, a third of KITTI)."""

    width_px: int = 414
    height_px: int = 125
    static_source: str = "labels"  # "labels" (semantic topic) or "image" (learned static stream on RGB)


@dataclass(frozen=True)
class InputsConfig:
    """Everything that decides what the model's inputs look like; checkpoints carry it."""

    dt_s: float = 0.4
    observed_steps: int = 5
    predicted_steps: int = 10
    max_agents: int = 64
    num_neighbors: int = 8
    flow_method: str = "dis"  # "dis" (DIS ultrafast/fast) or "tvl1" (opencv-contrib only)
    bev: BevConfig = field(default_factory=BevConfig)
    frontal: FrontalConfig = field(default_factory=FrontalConfig)


@dataclass
class ModelInputs:
    """See the module docstring for shapes, units and frames."""

    past_valid: np.ndarray
    class_ids: np.ndarray
    track_ids: np.ndarray
    neighbor_idx: np.ndarray
    bev_past_m: np.ndarray | None = None
    bev_static: np.ndarray | None = None
    bev_flow: np.ndarray | None = None
    frontal_past_px: np.ndarray | None = None
    frontal_valid: np.ndarray | None = None
    frontal_static: np.ndarray | None = None
    frontal_flow: np.ndarray | None = None
    bev_future_m: np.ndarray | None = None
    frontal_future_px: np.ndarray | None = None
    future_valid: np.ndarray | None = None

    def as_dict(self) -> dict[str, np.ndarray]:
        """The non-None fields, for saving and collation."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
