"""Dense optical flow between consecutive rendered box images (the dynamic stream's O).

Methods (``InputsConfig.flow_method``):
- ``"dis"``: OpenCV DIS (``cv2.DISOpticalFlow``), preset ``DIS_PRESET`` (ultrafast: real time
  on a CPU, ~0.1 ms at 160x160 and ~0.4 ms at 414x125 on the project's 2-core machine);
- ``"tvl1"``: TV-L1 as in the paper (Zach et al. 2007); only when ``cv2.optflow`` exists, i.e.
  the opencv-contrib build is installed. Requesting it without contrib raises
  ``FlowMethodUnavailable`` (a dataset or checkpoint built with one method must not silently be
  fed the other);
- ``"auto"``: ``tvl1`` when available, else ``dis``.

Flow is forward flow from image t to image t+1, in pixels of the image: channel 0 is the
displacement along u (columns, to the right), channel 1 along v (rows, down). Flow is kept only
where a box is drawn in either image of the pair and set to 0 elsewhere (DIS propagates flow
into the textureless background; the paper's flow images are of boxes only). Pairs of
all-zero images (no agent drawn) give exact zeros without running the solver.
"""

from __future__ import annotations

import logging
import threading

import cv2
import numpy as np

LOG = logging.getLogger(__name__)

DIS_PRESET = "ultrafast"
_DIS_PRESETS = {
    "ultrafast": cv2.DISOpticalFlow_PRESET_ULTRAFAST,
    "fast": cv2.DISOpticalFlow_PRESET_FAST,
    "medium": cv2.DISOpticalFlow_PRESET_MEDIUM,
}
FLOW_METHODS: tuple[str, ...] = ("dis", "tvl1", "auto")


class FlowMethodUnavailable(RuntimeError):
    """The requested optical-flow method is not in this OpenCV build."""


def tvl1_available() -> bool:
    """True when the opencv-contrib TV-L1 implementation can be created."""
    optflow = getattr(cv2, "optflow", None)
    return optflow is not None and hasattr(optflow, "DualTVL1OpticalFlow_create")


def resolve_flow_method(requested: str) -> str:
    """The concrete method name (``"dis"`` or ``"tvl1"``) for a configured ``flow_method``."""
    if requested not in FLOW_METHODS:
        raise ValueError(f"flow_method {requested!r} is not one of {FLOW_METHODS}")
    if requested == "auto":
        return "tvl1" if tvl1_available() else "dis"
    if requested == "tvl1" and not tvl1_available():
        raise FlowMethodUnavailable(
            "flow_method 'tvl1' needs opencv-contrib (cv2.optflow), which is not installed; "
            "use flow_method 'dis' (and a dataset/checkpoint built with DIS)")
    return requested


def flow_method_label(requested: str) -> str:
    """What gets recorded with datasets/checkpoints, e.g. ``"dis:ultrafast"`` or ``"tvl1"``."""
    method = resolve_flow_method(requested)
    return f"dis:{DIS_PRESET}" if method == "dis" else method


class FlowEstimator:
    """Holds one OpenCV flow object (creation is not free); one per thread and image size."""

    def __init__(self, method: str = "dis"):
        self.method = resolve_flow_method(method)
        self.label = flow_method_label(method)
        if self.method == "dis":
            self._impl = cv2.DISOpticalFlow.create(_DIS_PRESETS[DIS_PRESET])
        else:
            self._impl = cv2.optflow.DualTVL1OpticalFlow_create()

    def pair(self, prev_u8: np.ndarray, next_u8: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Flow (2, H, W) float32 px from ``prev_u8`` to ``next_u8`` (both (H, W) uint8), written
        into ``out`` (2, H, W) when given."""
        if out is None:
            out = np.zeros((2,) + prev_u8.shape, np.float32)
        else:
            out[...] = 0.0
        support = (prev_u8 > 0) | (next_u8 > 0)
        if not support.any():
            return out
        flow = self._impl.calc(np.ascontiguousarray(prev_u8), np.ascontiguousarray(next_u8), None)
        # the solvers smear flow into the textureless background: keep it on drawn boxes only
        np.copyto(out, flow.transpose(2, 0, 1), where=support[None])
        return out

    def sequence(self, images_u8: np.ndarray) -> np.ndarray:
        """Flow between consecutive images of a (T, H, W) uint8 stack -> (T-1, 2, H, W) float32."""
        images = np.asarray(images_u8)
        t, h, w = images.shape
        out = np.zeros((max(t - 1, 0), 2, h, w), np.float32)
        for i in range(t - 1):
            self.pair(images[i], images[i + 1], out[i])
        return out


_LOCAL = threading.local()


def flow_estimator(method: str = "dis", image_hw: tuple[int, int] = (0, 0)) -> FlowEstimator:
    """A cached ``FlowEstimator`` for the calling thread and images of ``image_hw`` pixels.

    One per size because OpenCV's DIS is not stateless across sizes: after images smaller in
    both sides (64 x 64, 80 x 80), one instance's flow of 160 x 160 images differs from a fresh
    instance's (``test_flow``). Kept to one size, an instance gives the same flow whatever it
    computed before, on whichever thread."""
    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    key = (method, tuple(int(v) for v in image_hw))
    est = cache.get(key)
    if est is None:
        est = cache[key] = FlowEstimator(method)
    return est


def flow_sequence(images_u8: np.ndarray, method: str = "dis") -> tuple[np.ndarray, str]:
    """(T-1, 2, H, W) float32 px flow of a (T, H, W) uint8 stack, and the method label used."""
    est = flow_estimator(method, np.shape(images_u8)[1:3])
    return est.sequence(images_u8), est.label
