"""Branch selection: ``lidar`` -> ``rgb`` -> ``motion_only`` with hysteresis on the way up."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import (
    BRANCH_LIDAR,
    BRANCH_MOTION_ONLY,
    BRANCH_RGB,
    BRANCHES,
)


@dataclass(frozen=True)
class BranchDecision:
    branch: str
    reason: str
    changed: bool


class BranchSelector:
    """Chooses the branch from input health at each cycle.

    Down-switches happen at the first cycle that sees the fault (the branch's window can no
    longer be built). An up-switch (to a branch ranked higher than the current one) happens only
    after that branch's inputs have been usable continuously for ``hysteresis_s`` and at least
    ``min_dwell_s`` after the previous switch, so a flaky input cannot make the predictions jump
    between two models faster than that. If time goes backwards the hysteresis and dwell clocks
    restart from the new time (the current branch is kept unless it became unavailable).
    """

    RANK: ClassVar[dict[str, int]] = {b: i for i, b in enumerate(BRANCHES)}

    def __init__(self, hysteresis_s: float, initial: str = BRANCH_MOTION_ONLY, min_dwell_s: float = 0.0):
        if hysteresis_s < 0 or min_dwell_s < 0:
            raise ValueError("hysteresis_s and min_dwell_s must be >= 0")
        self.hysteresis_ns = int(hysteresis_s * NS_PER_S)
        self.min_dwell_ns = int(min_dwell_s * NS_PER_S)
        self._switched_at: int | None = None
        self.branch = initial
        self._available_since: dict[str, int | None] = {b: None for b in BRANCHES}
        self._last_now: int | None = None
        self._first = True

    def update(self, now_ns: int, lidar_ok: bool, camera_ok: bool, reason: str = "") -> BranchDecision:
        """Decide the branch at ``now_ns``; ``reason`` explains why inputs are not OK."""
        if self._last_now is not None and now_ns < self._last_now:
            self._available_since = {b: None for b in BRANCHES}
            self._switched_at = None
        self._last_now = now_ns
        available = {BRANCH_LIDAR: lidar_ok, BRANCH_RGB: camera_ok, BRANCH_MOTION_ONLY: True}
        for b, ok in available.items():
            if not ok:
                self._available_since[b] = None
            elif self._available_since[b] is None:
                self._available_since[b] = now_ns
        best = next(b for b in BRANCHES if available[b])
        previous = self.branch
        if self._first:  # the very first cycle takes the best available branch directly
            self._first = False
            self.branch = best
        elif self.RANK[best] > self.RANK[self.branch] or not available[self.branch]:
            self.branch = best  # down at once
        elif self.RANK[best] < self.RANK[self.branch] and (
                self._switched_at is None or now_ns - self._switched_at >= self.min_dwell_ns):
            # up only to the highest branch whose inputs have been OK for the hysteresis
            for b in BRANCHES[: self.RANK[self.branch]]:
                since = self._available_since[b]
                if since is not None and now_ns - since >= self.hysteresis_ns:
                    self.branch = b
                    break
        if self.branch != previous:
            self._switched_at = now_ns
        why = reason if self.branch != BRANCH_LIDAR else "lidar healthy"
        return BranchDecision(self.branch, why, self.branch != previous)
