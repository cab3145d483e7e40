"""Diagnostic statuses for ``/diagnostics``, independent of message libraries.

Names: ``<node>: branch``, ``<node>: input <name>``, ``<node>: problems``, where ``<node>``
is the node's own name (``crossmodal_predictor`` unless renamed). Levels follow
diagnostic_msgs/DiagnosticStatus. The ``problems`` status lists the problems seen within the
last ``problem_window_s`` of stamp time (with their counts since start).
"""

from __future__ import annotations

from dataclasses import dataclass

from crossmodal_ros.core.health import DEGRADED, INVALID, OK, STALE, STARTING
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.core.types import BRANCH_LIDAR, BRANCH_RGB

LEVEL_OK, LEVEL_WARN, LEVEL_ERROR, LEVEL_STALE = 0, 1, 2, 3
PREFIX = "crossmodal_predictor"
#: The ``problems`` status reports problems seen within this many seconds (stamp time).
PROBLEM_WINDOW_S = 10.0
#: The standard ROS diagnostics topic (absolute: not remapped under the node's namespace).
DIAGNOSTICS_TOPIC = "/diagnostics"


@dataclass(frozen=True)
class Status:
    name: str
    level: int
    message: str
    values: dict[str, str]


def _input_level(name: str, state: str) -> int:
    if state in (OK, STARTING):
        return LEVEL_OK
    if name == "tracks" or state == INVALID:
        return LEVEL_ERROR
    return LEVEL_WARN if state in (STALE, DEGRADED) else LEVEL_ERROR


def _marked_agents(result, field: str) -> int:
    """Agents of the cycle whose ``Predictions.<field>`` mask is set: ``kinematic`` = not served by
    the model (beyond ``predict.max_agents``, a switched-off class, or seen once with a tracker
    velocity; ``core.every_object``), ``handed_off`` = top mode from the kinematic handoff
    (``core.handoff``), ``moved_toward_filter`` = top mode moved part of the way to its path, ``motion_only`` = on rgb, out of the camera branch's reach and given the
    ``motion_only`` predictor's forecast."""
    mask = getattr(getattr(result, "predictions", None), field, None)
    return int(sum(bool(x) for x in mask)) if mask is not None else 0


def cycle_statuses(result, problems: dict, cycles: int, overruns: int, model_name: str, prefix: str = PREFIX,
                   problem_window_s: float = PROBLEM_WINDOW_S) -> list[Status]:
    """Statuses for one cycle: the branch (with backend and latency), every input (state, age,
    receive rate, largest gap, estimated loss), and the recent problems."""
    d = result.decision
    level = LEVEL_OK if d.branch == BRANCH_LIDAR else LEVEL_WARN if d.branch == BRANCH_RGB else LEVEL_ERROR
    out = [Status(
        name=f"{prefix}: branch", level=level, message=f"branch {d.branch}: {d.reason}",
        values={
            "branch": d.branch, "reason": d.reason, "backend": result.backend, "model": model_name,
            "switched": str(d.changed).lower(), "cycle_latency_ms": f"{result.latency_ms:.2f}",
            # a status-only result (tracks overdue) repeats the last cycle's branch at a sensor stamp
            "status_only": str(result.note == "no tracks: status only").lower(),
            "agents": str(result.num_agents), "cycles": str(cycles), "overruns": str(overruns),
            "kinematic_agents": str(_marked_agents(result, "kinematic")),
            "handed_off_agents": str(_marked_agents(result, "handed_off")),
            "moved_toward_filter_agents": str(_marked_agents(result, "moved_toward_filter")),
            "motion_only_agents": str(_marked_agents(result, "motion_only")),
            **{f"stage_{k}_ms": f"{v:.2f}" for k, v in result.stage_ms.items()},
        },
    )]
    for name, s in result.health.items():
        stats = getattr(s, "stats", None)
        age = getattr(s, "age_s", None)
        values = {"state": s.state, "reason": s.reason, "received": str(s.received), "invalid": str(s.invalid),
                  "last_stamp_ns": str(s.last_stamp_ns) if s.last_stamp_ns is not None else "",
                  "age_s": f"{age:.3f}" if age is not None else ""}
        if stats is not None:
            values.update({"rate_hz": f"{stats.rate_hz:.2f}", "largest_gap_s": f"{stats.largest_gap_s:.3f}",
                           "estimated_loss_pct": f"{100 * stats.loss:.1f}", "period_s": f"{stats.period_s:.3f}"})
        out.append(Status(name=f"{prefix}: input {name}", level=_input_level(name, s.state),
                          message=s.state if not s.reason else f"{s.state}: {s.reason}", values=values))
    lo = result.stamp_ns - int(problem_window_s * NS_PER_S)
    recent = {c: p for c, p in problems.items()
              if getattr(p, "seen_ns", None) is None or p.seen_ns >= lo}
    total = sum(p.count for p in problems.values())
    if recent:
        out.append(Status(
            name=f"{prefix}: problems", level=LEVEL_WARN,
            message=f"{len(recent)} kind(s) of bad input or failure in the last {problem_window_s:g} s "
                    f"({total} occurrence(s) since start)",
            values={p.code: f"{p.count}x, latest: {p.text}" for p in recent.values()},
        ))
    else:
        message = "none" if not problems else f"none in the last {problem_window_s:g} s ({total} since start)"
        out.append(Status(name=f"{prefix}: problems", level=LEVEL_OK, message=message, values={}))
    return out
