"""Per-input health: OK, STALE (nothing within its timeout) or INVALID (failed a sanity check).

Time is message-stamp time (the cycle's tracks stamp, or the node clock in timer mode), so a
bag replay and a live run judge health the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import CameraImage, CameraIntrinsics, PointCloud

OK, STALE, INVALID = "OK", "STALE", "INVALID"


@dataclass
class InputState:
    """The monitor's view of one input. ``reason`` is empty when OK."""

    name: str
    timeout_s: float
    state: str = STALE
    reason: str = "no message yet"
    last_stamp_ns: int | None = None
    last_ok_stamp_ns: int | None = None
    received: int = 0
    invalid: int = 0


class HealthMonitor:
    """Tracks each named input; ``evaluate(now_ns)`` applies the staleness timeouts."""

    def __init__(self, timeouts_s: dict[str, float]):
        self.inputs = {name: InputState(name, float(t)) for name, t in timeouts_s.items()}

    def reset(self) -> None:
        """Forget everything (clock jumped back): every input becomes STALE until it speaks."""
        for name, s in self.inputs.items():
            self.inputs[name] = InputState(name, s.timeout_s, received=s.received, invalid=s.invalid)

    def message_ok(self, name: str, stamp_ns: int) -> None:
        """Record a message that passed its sanity checks (stamps going backwards fail here)."""
        s = self.inputs[name]
        s.received += 1
        if s.last_stamp_ns is not None and stamp_ns < s.last_stamp_ns:
            self._invalid(s, stamp_ns, f"stamp went backwards by {(s.last_stamp_ns - stamp_ns) / 1e6:.1f} ms")
            return
        s.last_stamp_ns = stamp_ns
        s.last_ok_stamp_ns = stamp_ns
        s.state, s.reason = OK, ""

    def message_invalid(self, name: str, stamp_ns: int | None, reason: str) -> None:
        """Record a message that failed a check; the input stays INVALID until a good one."""
        s = self.inputs[name]
        s.received += 1
        self._invalid(s, stamp_ns, reason)

    @staticmethod
    def _invalid(s: InputState, stamp_ns: int | None, reason: str) -> None:
        s.invalid += 1
        if stamp_ns is not None and (s.last_stamp_ns is None or stamp_ns > s.last_stamp_ns):
            s.last_stamp_ns = stamp_ns
        s.state, s.reason = INVALID, reason

    def evaluate(self, now_ns: int) -> dict[str, InputState]:
        """Apply timeouts at ``now_ns``: an input with no message within its timeout is STALE
        (an INVALID input stays INVALID while bad messages keep arriving)."""
        for s in self.inputs.values():
            last = s.last_stamp_ns
            if last is None:
                s.state, s.reason = STALE, "no message yet"
                continue
            age_s = (now_ns - last) / NS_PER_S
            if age_s > s.timeout_s:
                s.state = STALE
                s.reason = f"no message for {age_s:.2f} s (timeout {s.timeout_s:.2f} s)"
        return self.inputs

    def is_ok(self, name: str) -> bool:
        return self.inputs[name].state == OK


def cloud_problem(cloud: PointCloud, min_points: int, max_nonfinite_fraction: float) -> tuple[str, str] | None:
    """(code, reason) when the cloud is unusable, else None. Codes: ``cloud_empty``,
    ``cloud_nonfinite`` (too many NaN/Inf rows), ``cloud_too_few_points``."""
    n = cloud.num_points
    if n == 0:
        return "cloud_empty", "cloud has no points"
    finite = np.isfinite(cloud.points_in_lidar)  # (N, 3) strided view into the message buffer
    # column-wise AND: 2-4x faster than .all(axis=1) on 100k strided rows (docs/performance.md)
    n_finite = int(np.count_nonzero(finite[:, 0] & finite[:, 1] & finite[:, 2]))
    bad_fraction = 1.0 - n_finite / n
    if bad_fraction > max_nonfinite_fraction:
        return "cloud_nonfinite", (f"{100 * bad_fraction:.0f}% of points are NaN/Inf "
                                   f"(limit {100 * max_nonfinite_fraction:.0f}%)")
    if n_finite < min_points:
        return "cloud_too_few_points", f"only {n_finite} finite points (minimum {min_points})"
    return None


def check_cloud(cloud: PointCloud, min_points: int, max_nonfinite_fraction: float) -> str | None:
    """Reason the cloud is unusable, or None: too few finite points or too many NaN/Inf rows."""
    problem = cloud_problem(cloud, min_points, max_nonfinite_fraction)
    return problem[1] if problem else None


def check_image(image: CameraImage, info: CameraIntrinsics | None) -> str | None:
    """Reason the image is unusable with the current CameraInfo, or None."""
    if info is not None and (image.width != info.width or image.height != info.height):
        return f"image is {image.width}x{image.height} but CameraInfo says {info.width}x{info.height}"
    return None
