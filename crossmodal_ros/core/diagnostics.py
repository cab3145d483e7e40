"""Diagnostic statuses for ``/diagnostics``, independent of message libraries.

Names: ``crossmodal_predictor: branch``, ``crossmodal_predictor: input <name>``,
``crossmodal_predictor: problems``. Levels follow diagnostic_msgs/DiagnosticStatus.
"""

from __future__ import annotations

from dataclasses import dataclass

from crossmodal_ros.core.health import INVALID, OK, STALE
from crossmodal_ros.core.types import BRANCH_LIDAR, BRANCH_RGB

LEVEL_OK, LEVEL_WARN, LEVEL_ERROR, LEVEL_STALE = 0, 1, 2, 3
PREFIX = "crossmodal_predictor"
#: The standard ROS diagnostics topic (absolute: not remapped under the node's namespace).
DIAGNOSTICS_TOPIC = "/diagnostics"


@dataclass(frozen=True)
class Status:
    name: str
    level: int
    message: str
    values: dict[str, str]


def _kinematic_agents(result) -> int:
    """Agents of the cycle the model did not serve (beyond ``predict.max_agents``, a switched-off
    class, or seen once with a tracker velocity): ``core.every_object``."""
    pred = getattr(result, "predictions", None)
    mask = getattr(pred, "kinematic", None)
    return int(sum(bool(x) for x in mask)) if mask is not None else 0


def cycle_statuses(result, problems: dict, cycles: int, overruns: int, model_name: str) -> list[Status]:
    """Statuses for one cycle: the branch (with backend and latency), every input, problems."""
    d = result.decision
    level = LEVEL_OK if d.branch == BRANCH_LIDAR else LEVEL_WARN if d.branch == BRANCH_RGB else LEVEL_ERROR
    out = [Status(
        name=f"{PREFIX}: branch", level=level, message=f"branch {d.branch}: {d.reason}",
        values={
            "branch": d.branch, "reason": d.reason, "backend": result.backend, "model": model_name,
            "switched": str(d.changed).lower(), "cycle_latency_ms": f"{result.latency_ms:.2f}",
            "agents": str(result.num_agents), "cycles": str(cycles), "overruns": str(overruns),
            "kinematic_agents": str(_kinematic_agents(result)),
            **{f"stage_{k}_ms": f"{v:.2f}" for k, v in result.stage_ms.items()},
        },
    )]
    for name, s in result.health.items():
        if s.state == OK:
            lvl = LEVEL_OK
        elif name == "tracks" or s.state == INVALID:
            lvl = LEVEL_ERROR
        else:
            lvl = LEVEL_WARN if s.state == STALE else LEVEL_ERROR
        out.append(Status(
            name=f"{PREFIX}: input {name}", level=lvl, message=s.state if not s.reason else f"{s.state}: {s.reason}",
            values={"state": s.state, "reason": s.reason, "received": str(s.received), "invalid": str(s.invalid),
                    "last_stamp_ns": str(s.last_stamp_ns) if s.last_stamp_ns is not None else ""},
        ))
    if problems:
        out.append(Status(
            name=f"{PREFIX}: problems", level=LEVEL_WARN,
            message=f"{sum(p.count for p in problems.values())} bad input(s) or failure(s) so far",
            values={p.code: f"{p.count}x, latest: {p.text}" for p in problems.values()},
        ))
    else:
        out.append(Status(name=f"{PREFIX}: problems", level=LEVEL_OK, message="none", values={}))
    return out
