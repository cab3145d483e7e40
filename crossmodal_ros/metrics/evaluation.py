"""Evaluate a model (and constant velocity on the same agents) over batches of windows.

An agent is evaluated in a view when its past is valid in that view (frontal: visible) and
all ``T_pred`` future steps are valid. Results follow :mod:`crossmodal_ros.metrics.tables`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Iterable

import numpy as np
import torch

from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.types import AGENT_CLASSES
from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.core.frontal import frontal_target_in_range
from crossmodal_ros.metrics.displacement import best_of_n, displacement_errors
from crossmodal_ros.metrics.success_rate import success_rate_curve
from crossmodal_ros.metrics.tables import summarize

LOG = logging.getLogger(__name__)

CONSTANT_VELOCITY = "constant_velocity"
VIEW_KEYS = {"bev": ("bev_past_m", "bev_future_m"), "frontal": ("frontal_past_px", "frontal_future_px")}


@dataclass
class ViewErrors:
    """Per-agent best-of-N errors of one method, N and view (accumulated over batches)."""

    min_ade: list[np.ndarray] = field(default_factory=list)  # (K, H) chunks
    min_fde: list[np.ndarray] = field(default_factory=list)
    class_ids: list[np.ndarray] = field(default_factory=list)

    def add(self, ade: np.ndarray, fde: np.ndarray, class_ids: np.ndarray) -> None:
        a, f, _ = best_of_n(ade, fde)
        self.min_ade.append(a)
        self.min_fde.append(f)
        self.class_ids.append(class_ids)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.min_ade:
            return np.zeros((0, 4)), np.zeros((0, 4)), np.zeros(0, np.int64)
        return np.concatenate(self.min_ade), np.concatenate(self.min_fde), np.concatenate(self.class_ids)


def eval_mask(batch: dict[str, torch.Tensor], view: str, inputs_cfg: InputsConfig | None = None) -> torch.Tensor:
    """(B, K) agents evaluated in ``view``: valid past, complete future; frontal: visible, in
    front of the camera and within the image margin (``FRONTAL_TARGET_MARGIN``) at every step."""
    mask = batch["past_valid"].any(-1) & batch["future_valid"].all(-1)
    if "agent_mask" in batch:
        mask = mask & batch["agent_mask"]
    if view == "frontal" and "frontal_valid" in batch:
        mask = mask & batch["frontal_valid"]
    if view == "frontal" and "frontal_future_in_front" in batch:
        mask = mask & batch["frontal_future_in_front"].all(-1)
    if view == "frontal" and inputs_cfg is not None and "frontal_future_px" in batch:
        fr = inputs_cfg.frontal
        mask = mask & frontal_target_in_range(batch["frontal_future_px"], fr.width_px, fr.height_px).all(-1)
    return mask


@torch.no_grad()
def evaluate(model: torch.nn.Module | None, batches: Iterable[dict[str, torch.Tensor]], views: tuple[str, ...],
             samples: tuple[int, ...], dt_s: float, method: str, seed: int = 0,
             with_constant_velocity: bool = True, inputs_cfg: InputsConfig | None = None
             ) -> dict[tuple[str, int, str], ViewErrors]:
    """Errors keyed (method, N, view); constant velocity (N = 1 only, it is deterministic) is
    reported under every requested N so that tables line up."""
    generator = torch.Generator().manual_seed(seed)
    acc: dict[tuple[str, int, str], ViewErrors] = {}
    for batch in batches:
        batch = {k: v for k, v in batch.items() if isinstance(v, torch.Tensor)}
        for view in views:
            past_key, future_key = VIEW_KEYS[view]
            if future_key not in batch:
                continue
            mask = eval_mask(batch, view, inputs_cfg if inputs_cfg is not None else getattr(model, "inputs_cfg", None))
            if not bool(mask.any()):
                continue
            gt = batch[future_key][mask].numpy()
            cls = batch["class_ids"][mask].numpy()
            if model is not None:
                for n in samples:
                    pos, _ = model.predict(batch, view, n, generator=generator)
                    ade, fde = displacement_errors(pos[mask].numpy(), gt, dt_s)
                    acc.setdefault((method, n, view), ViewErrors()).add(ade, fde, cls)
            if with_constant_velocity:
                cv = constant_velocity_forecast(batch[past_key][mask].numpy(), batch["past_valid"][mask].numpy(),
                                                dt_s, gt.shape[1])
                ade, fde = displacement_errors(cv, gt, dt_s)
                for n in samples:
                    acc.setdefault((CONSTANT_VELOCITY, n, view), ViewErrors()).add(ade, fde, cls)
    return acc


def results_from_errors(errors: dict[tuple[str, int, str], ViewErrors], per_class: bool = True) -> dict:
    """-> ``results[method]["N=<n>"][view]`` (see tables.py)."""
    results: dict = {}
    for (method, n, view), acc in sorted(errors.items()):
        a, f, cls = acc.arrays()
        cell = summarize(a, f, view)
        if per_class:
            cell["per_class"] = {AGENT_CLASSES[c] if 0 <= c < len(AGENT_CLASSES) else str(c): summarize(a[cls == c], f[cls == c], view)
                                 for c in np.unique(cls)}
        results.setdefault(method, {}).setdefault(f"N={n}", {})[view] = cell
    return results


def success_curves(errors: dict[tuple[str, int, str], ViewErrors], view: str, eps_max: float
                   ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """label "<method> N=<n>" -> SR curve over FDE@4s, for one view."""
    curves = {}
    for (method, n, v), acc in sorted(errors.items()):
        if v != view or (method == CONSTANT_VELOCITY and n != min(k[1] for k in errors if k[0] == method)):
            continue
        _, f, _ = acc.arrays()
        label = CONSTANT_VELOCITY if method == CONSTANT_VELOCITY else f"{method} N={n}"
        curves[label] = success_rate_curve(f[:, -1], eps_max)
    return curves
