"""The learning-rate schedule of a budgeted training run.

A run has a budget in steps (``train.max_steps``), in training minutes (``train.max_minutes``,
counted across resumes), or both; its progress is the larger used fraction. ``constant`` keeps
``train.lr``; ``cosine`` decays it from ``train.lr`` to ``train.lr * train.lr_final_fraction``
along half a cosine over that progress, so a run cut by its wall-clock budget still ends at the
small rate (a from-scratch run then does not need a second, lower-rate stage).
"""

from __future__ import annotations

import math

LR_SCHEDULES = ("constant", "cosine")


def _check_name(schedule: str) -> None:
    if schedule not in LR_SCHEDULES:
        raise ValueError(f"train.lr_schedule must be one of {LR_SCHEDULES}, got {schedule!r}")


def check_schedule(schedule: str, max_steps: int, max_minutes: float) -> None:
    """Raise ``ValueError`` for an unknown schedule, or for one that decays without a budget."""
    _check_name(schedule)
    if schedule != "constant" and not (max_steps > 0 or max_minutes > 0):
        raise ValueError(f"train.lr_schedule {schedule!r} needs a budget: train.max_steps or train.max_minutes")


def budget_progress(step: int, minutes: float, max_steps: int, max_minutes: float) -> float:
    """Used fraction of the run's budget in [0, 1]: max(step / max_steps, minutes / max_minutes)
    over the budgets that are set (> 0); 0 without a budget."""
    used = [0.0]
    if max_steps > 0:
        used.append(step / max_steps)
    if max_minutes > 0:
        used.append(minutes / max_minutes)
    return min(max(used), 1.0)


def lr_factor(schedule: str, progress: float, final_fraction: float) -> float:
    """Multiplier of the base learning rate at ``progress`` in [0, 1]."""
    _check_name(schedule)
    if schedule == "constant":
        return 1.0
    return final_fraction + (1.0 - final_fraction) * 0.5 * (1.0 + math.cos(math.pi * min(max(progress, 0.0), 1.0)))
