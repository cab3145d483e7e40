"""Topic muting windows for failover tests: ``TOPIC[@START-END]`` in seconds from bag start."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MuteWindow:
    """``topic`` is muted for bag-relative times in [start_s, end_s); ``end_s`` None = to the end."""

    topic: str
    start_s: float = 0.0
    end_s: float | None = None

    def covers(self, topic: str, t_rel_s: float) -> bool:
        return topic == self.topic and t_rel_s >= self.start_s and (self.end_s is None or t_rel_s < self.end_s)


def parse_mute(spec: str) -> MuteWindow:
    """Parse ``/topic``, ``/topic@8-14`` or ``/topic@8-`` (open end). Raises ValueError."""
    topic, _, span = spec.partition("@")
    if not topic:
        raise ValueError(f"mute spec {spec!r} has no topic")
    if not span:
        return MuteWindow(topic)
    start, sep, end = span.partition("-")
    if not sep:
        raise ValueError(f"mute spec {spec!r}: expected TOPIC@START-END (seconds; END may be empty)")
    start_s = float(start) if start else 0.0
    end_s = float(end) if end else None
    if start_s < 0 or (end_s is not None and end_s <= start_s):
        raise ValueError(f"mute spec {spec!r}: need 0 <= START < END")
    return MuteWindow(topic, start_s, end_s)


def is_muted(windows: list[MuteWindow], topic: str, t_rel_s: float) -> bool:
    """True when any window mutes ``topic`` at bag-relative time ``t_rel_s``."""
    return any(w.covers(topic, t_rel_s) for w in windows)
