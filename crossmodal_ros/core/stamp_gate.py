"""``StampGate``: plausibility of header stamps across inputs (bag loops, clock jumps, lone bad stamps)."""

from __future__ import annotations

from crossmodal_ros.core.stamps import NS_PER_S as NS

#: Messages held while a jump of the stamps waits for confirmation (``StampGate``).
MAX_HELD_MESSAGES = 32


class StampGate:
    """Plausibility of header stamps against ``ref_ns``, the newest stamp accepted from any input.

    A stamp of zero is rejected. A stamp more than ``far_past_s`` behind or ``far_future_s``
    ahead of ``ref_ns`` is *held*: it is a lone bad stamp unless a message from another input
    agrees with it (within the same tolerances), which confirms that the clock jumped (a bag
    loop, ``/clock`` going backwards, a restart after a long pause). A held message is
    dismissed as a bad stamp when its own input goes on with plausible stamps (other inputs
    do not dismiss it: DDS does not order messages across topics, so at a bag loop the old
    epoch's last messages can arrive after the new epoch's first). After a confirmed jump,
    stamps near the previous epoch are stragglers and dropped quietly (``stragglers``).
    ``check`` returns ``"accept"``, ``"zero"``, ``"hold"``, ``"straggler"`` or ``"jump"``
    (confirmed: the caller resets and re-dispatches ``take_held()``). Dismissed messages are
    handed out once by ``take_dismissed()`` so the caller can report them.
    """

    def __init__(self, far_past_s: float, far_future_s: float):
        self.far_past_ns, self.far_future_ns = int(far_past_s * NS), int(far_future_s * NS)
        self.ref_ns: int | None = None
        self.previous_ref_ns: int | None = None
        self.stragglers = 0
        self._held: list[tuple[str, int, object, object]] = []  # (input, stamp, handler, msg)
        self._dismissed: list[tuple[str, int]] = []

    def _near(self, stamp_ns: int, ref_ns: int) -> bool:
        return ref_ns - self.far_past_ns <= stamp_ns <= ref_ns + self.far_future_ns

    def check(self, name: str, stamp_ns: int, handler=None, msg=None) -> str:
        if stamp_ns == 0:
            return "zero"
        if self.ref_ns is None or self._near(stamp_ns, self.ref_ns):
            self._dismiss(name)
            self.ref_ns = stamp_ns if self.ref_ns is None else max(self.ref_ns, stamp_ns)
            return "accept"
        if self.previous_ref_ns is not None and self._near(stamp_ns, self.previous_ref_ns):
            self.stragglers += 1
            return "straggler"
        if self._held and self._near(stamp_ns, self._held[0][1]):
            if any(h[0] != name for h in self._held):
                return "jump"
        else:
            self._dismiss()
        self._held.append((name, stamp_ns, handler, msg))
        if len(self._held) > MAX_HELD_MESSAGES:
            self._dismissed.append(self._held.pop(0)[:2])
        return "hold"

    def _dismiss(self, name: str | None = None) -> None:
        """Dismiss the held messages (of input ``name`` only, when given)."""
        keep = []
        for h in self._held:
            if name is not None and h[0] != name:
                keep.append(h)
            else:
                self._dismissed.append(h[:2])
        self._held = keep

    def take_held(self) -> list[tuple[str, int, object, object]]:
        held, self._held = self._held, []
        return held

    def take_dismissed(self) -> list[tuple[str, int]]:
        out, self._dismissed = self._dismissed, []
        return out

    def restart(self, ref_ns: int | None) -> None:
        """A new epoch at ``ref_ns`` (the clock jumped); the old one's stragglers are dropped."""
        if self.ref_ns is not None and ref_ns is not None and not self._near(ref_ns, self.ref_ns):
            self.previous_ref_ns = self.ref_ns
        self.ref_ns = ref_ns
        self._held.clear()
