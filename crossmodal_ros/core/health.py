"""Per-input health: OK, DEGRADED (usable, but messages are being lost), STALE (nothing within
its timeout), INVALID (failed a sanity check), or STARTING (no first message yet, within the
start-up grace).

Time is message-stamp time (the cycle's tracks stamp, or the node clock in timer mode), so a
bag replay and a live run judge health the same way. Each input also keeps the stamps of its
last ``stats_window_s`` of messages, for the receive rate, the largest gap and the loss
estimated against the observed period (``ReceiveStats``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.types import CameraImage, CameraIntrinsics, PointCloud

OK, DEGRADED, STALE, INVALID, STARTING = "OK", "DEGRADED", "STALE", "INVALID", "STARTING"
#: States in which an input can serve its branch.
USABLE = (OK, DEGRADED, STARTING)
#: Estimated loss above which a usable input is reported DEGRADED (and judged by its degraded
#: timeout): three sweeps of a 10 Hz LiDAR in 5 s. A healthy sensor loses none.
DEGRADED_LOSS_FRACTION = 0.05
#: Messages in the stats window below which an input's loss is not known yet (its first second
#: at 10 Hz, or just after a long gap): a gap is then judged with its degraded timeout, since a
#: sensor that loses messages cannot yet be told from one that has stopped.
MIN_MESSAGES_FOR_LOSS = 10


@dataclass(frozen=True)
class ReceiveStats:
    """Reception of one input over the stats window ending at the evaluation time.

    ``rate_hz``: messages per second of stamp time; ``largest_gap_s``: the longest interval
    without a message, including the one up to now; ``period_s``: the observed period (the
    median of the stamp differences below 1.5x their 10th percentile, so neither lost messages
    nor stamp jitter change it); ``loss``: the share of messages missing between the received
    ones at that period, each interval rounded to whole periods (0 when fewer than 3 messages)."""

    received: int = 0
    rate_hz: float = 0.0
    largest_gap_s: float = 0.0
    period_s: float = 0.0
    loss: float = 0.0


def receive_stats(stamps_ns, now_ns: int, window_s: float) -> ReceiveStats:
    """``ReceiveStats`` of the sorted stamps (ns) in (now - window, now]; ``stamps_ns`` is any sized
    iterable (the monitor passes its deque)."""
    lo = now_ns - int(window_s * NS)
    t = np.fromiter(stamps_ns, dtype=np.int64, count=len(stamps_ns))
    t = t[(t > lo) & (t <= now_ns)]
    n = len(t)
    if n == 0:
        return ReceiveStats()
    steps = np.diff(t)
    largest = max(int(steps.max()) if n > 1 else 0, now_ns - int(t[-1])) / NS
    if n < 3:
        return ReceiveStats(n, n / window_s, largest)
    diffs = np.sort(steps[steps > 0] / NS)
    period = 0.0
    if len(diffs):
        # the median of the one-period intervals: robust to loss (p10) and to jitter (median). On
        # the sorted differences both are index look-ups (np.percentile and np.median cost ten
        # times the rest of this function, and it runs for every input every cycle).
        p10 = sorted_percentile(diffs, 10.0)
        m = int(np.searchsorted(diffs, 1.5 * p10, side="left"))  # diffs < 1.5 p10: a prefix
        period = sorted_median(diffs[:m]) if m else p10
    span = (int(t[-1]) - int(t[0])) / NS
    # messages missing inside each interval, rounded: stamp jitter within half a period is no loss
    missed = float(np.maximum(np.rint(diffs / period) - 1.0, 0.0).sum()) if period > 0 else 0.0
    return ReceiveStats(n, (n - 1) / span if span > 0 else 0.0, largest, period, missed / (n + missed))


def sorted_percentile(values: np.ndarray, q: float) -> float:
    """``np.percentile(values, q)`` (linear interpolation) of an ascending, non-empty array."""
    pos = (len(values) - 1) * q / 100.0
    i = int(pos)
    j = min(i + 1, len(values) - 1)
    a, b = float(values[i]), float(values[j])
    return a + (b - a) * (pos - i)


def sorted_median(values: np.ndarray) -> float:
    """``np.median(values)`` of an ascending, non-empty array."""
    m = len(values)
    return float(values[m // 2]) if m % 2 else (float(values[m // 2 - 1]) + float(values[m // 2])) / 2.0


@dataclass
class InputState:
    """The monitor's view of one input. ``reason`` is empty when OK. ``degraded_timeout_s``: the
    timeout while the input is losing messages (DEGRADED), when longer than ``timeout_s``."""

    name: str
    timeout_s: float
    degraded_timeout_s: float = 0.0
    state: str = STALE
    reason: str = "no message yet"
    last_stamp_ns: int | None = None
    last_ok_stamp_ns: int | None = None
    received: int = 0
    invalid: int = 0
    age_s: float | None = None
    #: What the last message said, OK or INVALID (with ``verdict_reason``); None before any.
    verdict: str | None = None
    verdict_reason: str = ""
    verdict_stamp_ns: int | None = None
    stats: ReceiveStats = field(default_factory=ReceiveStats)
    recent_stamps_ns: deque = field(default_factory=lambda: deque(maxlen=512), repr=False)
    #: Stamps of every message that arrived, good or bad: the receive statistics are about delivery
    #: (a burst of bad clouds is INVALID, not lost).
    delivered_stamps_ns: deque = field(default_factory=lambda: deque(maxlen=512), repr=False)
    #: (stamp, reason) of recent messages that failed a check, for judging a cycle by stamps.
    recent_invalid: deque = field(default_factory=lambda: deque(maxlen=128), repr=False)

    @property
    def usable(self) -> bool:
        return self.state in USABLE


class HealthMonitor:
    """Tracks each named input; ``evaluate(now_ns)`` applies the staleness timeouts.

    ``startup_grace_s``: from the first ``start(stamp_ns)`` (the node calls it at the first
    tracks message, and again after a reset), an input that has not delivered its first message
    yet is STARTING, not STALE, for this long. ``stats_window_s``: window of ``ReceiveStats``.
    ``degraded_timeouts_s``: per input, a longer timeout that applies while the input loses more
    than ``DEGRADED_LOSS_FRACTION`` of its messages: a gap is then expected, and the input is
    STALE only when the model can no longer use it (docs/reliability.md, issue 15)."""

    def __init__(self, timeouts_s: dict[str, float], startup_grace_s: float = 0.0, stats_window_s: float = 5.0,
                 degraded_timeouts_s: dict[str, float] | None = None):
        self.inputs = {name: InputState(name, float(t)) for name, t in timeouts_s.items()}
        self.set_timeouts({}, degraded_timeouts_s=degraded_timeouts_s)
        self.startup_grace_ns = int(startup_grace_s * NS)
        self.stats_window_s = float(stats_window_s)
        self.start_ns: int | None = None

    def set_timeouts(self, timeouts_s: dict[str, float], startup_grace_s: float | None = None,
                     degraded_timeouts_s: dict[str, float] | None = None) -> None:
        """New timeouts (a runtime parameter change); the message history is kept."""
        for name, t in timeouts_s.items():
            if name in self.inputs:
                self.inputs[name].timeout_s = float(t)
        for name, t in (degraded_timeouts_s or {}).items():
            if name in self.inputs:
                self.inputs[name].degraded_timeout_s = float(t)
        if startup_grace_s is not None:
            self.startup_grace_ns = int(startup_grace_s * NS)

    def start(self, stamp_ns: int) -> None:
        """The start-up grace runs from the first call (after construction or ``reset``)."""
        if self.start_ns is None:
            self.start_ns = stamp_ns

    def reset(self) -> None:
        """Forget everything (clock jumped): every input is STALE until it speaks, after a new grace."""
        for name, s in self.inputs.items():
            self.inputs[name] = InputState(name, s.timeout_s, s.degraded_timeout_s, received=s.received,
                                           invalid=s.invalid)
        self.start_ns = None

    def message_ok(self, name: str, stamp_ns: int) -> None:
        """Record a message that passed its sanity checks (stamps going backwards fail here)."""
        s = self.inputs[name]
        s.received += 1
        if s.last_stamp_ns is not None and stamp_ns < s.last_stamp_ns:
            # judged at the newest stamp: the input is INVALID from there on, until a good message
            self._invalid(s, s.last_stamp_ns, f"stamp went backwards by {(s.last_stamp_ns - stamp_ns) / 1e6:.1f} ms")
            return
        if s.last_stamp_ns is None or stamp_ns > s.last_stamp_ns:
            s.recent_stamps_ns.append(stamp_ns)
            s.delivered_stamps_ns.append(stamp_ns)
        s.last_stamp_ns = stamp_ns
        s.last_ok_stamp_ns = stamp_ns
        s.state, s.reason = OK, ""
        s.verdict, s.verdict_reason = OK, ""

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
            s.delivered_stamps_ns.append(stamp_ns)
        s.state, s.reason = INVALID, reason
        s.verdict, s.verdict_reason = INVALID, reason
        s.verdict_stamp_ns = stamp_ns
        if stamp_ns is not None:
            s.recent_invalid.append((stamp_ns, reason))

    def evaluate(self, now_ns: int) -> dict[str, InputState]:
        """Apply timeouts at ``now_ns``: an input with no message within its timeout is STALE
        (an INVALID input stays INVALID while bad messages keep arriving); an OK input that
        loses more than ``DEGRADED_LOSS_FRACTION`` of its messages is DEGRADED (still usable) and
        is judged by its ``degraded_timeout_s``, as is one with fewer than ``MIN_MESSAGES_FOR_LOSS``
        messages in the stats window; an input without a first message is STARTING during the
        start-up grace. The loss is estimated from the stamps up to the newest
        message, so the current gap itself never makes a healthy input DEGRADED."""
        in_grace = self.start_ns is not None and now_ns - self.start_ns <= self.startup_grace_ns
        for s in self.inputs.values():
            # Judge by stamps, not arrival: messages stamped after ``now_ns`` that have already
            # arrived (the tracks of a loaded node lag its sensors) say nothing about ``now_ns``.
            ok_last = s.last_ok_stamp_ns
            if ok_last is not None and ok_last > now_ns:
                ok_last = next((t for t in reversed(s.recent_stamps_ns) if t <= now_ns), None)
            bad = next(((t, r) for t, r in reversed(s.recent_invalid) if t <= now_ns), None)
            if bad is not None and ok_last is not None and bad[0] < ok_last:
                bad = None  # a good message came after it
            if s.verdict == INVALID and s.verdict_stamp_ns is None:  # the latest message had no stamp
                bad = (ok_last if ok_last is not None else now_ns, s.verdict_reason)
            last = max(t for t in (ok_last, bad[0] if bad else None) if t is not None) \
                if (ok_last is not None or bad is not None) else None
            s.stats = receive_stats(s.delivered_stamps_ns, now_ns, self.stats_window_s)
            if last is None:
                s.age_s = None
                if in_grace:
                    s.state = STARTING
                    s.reason = f"no message yet (start-up grace {self.startup_grace_ns / NS:.2f} s)"
                else:
                    s.state, s.reason = STALE, "no message yet"
                continue
            s.age_s = (now_ns - last) / NS
            lossy = s.stats.loss > DEGRADED_LOSS_FRACTION
            unknown = s.stats.received < MIN_MESSAGES_FOR_LOSS
            timeout_s = max(s.timeout_s, s.degraded_timeout_s) if lossy or unknown else s.timeout_s
            if s.age_s > timeout_s:
                s.state = STALE
                why = (f" while losing {100 * s.stats.loss:.0f}% of messages" if lossy else
                       f", {s.stats.received} messages too few to know its loss" if unknown and timeout_s > s.timeout_s
                       else "")
                s.reason = f"no message for {s.age_s:.2f} s (timeout {timeout_s:.2f} s{why})"
            elif bad is not None:
                s.state, s.reason = INVALID, bad[1]
            elif lossy:
                s.state = DEGRADED
                s.reason = (f"{100 * s.stats.loss:.0f}% of messages lost in the last {self.stats_window_s:g} s, "
                            f"largest gap {s.stats.largest_gap_s:.2f} s (still usable)")
            else:
                s.state, s.reason = OK, ""
        return self.inputs

    def is_ok(self, name: str) -> bool:
        """True when the input is usable (OK or DEGRADED; STARTING has no message to use)."""
        return self.inputs[name].state in (OK, DEGRADED)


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
