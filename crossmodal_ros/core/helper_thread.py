"""One helper thread for the parts of a prediction cycle that do not depend on each other.

Two pairs, each a part that needs the tracks only beside one that needs the rasters:
- ``core.inputs`` draws the BEV flow O (box rasters and OpenCV's DIS flow) beside the static raster
  S (the LiDAR sweep): about 1 ms of 5 at 32 agents and a 100 000-point sweep;
- ``networks.model`` runs the neighbour encoder beside the map CNNs and the target encoder: about
  3 ms of 17 at 32 agents, N = 20.
Both sides are OpenCV calls on large arrays or torch kernels, which release the GIL
(``docs/performance.md``, sessions 22 and 23). The outputs do not change: each part runs the
same operations on the same data.

Not paired, measured: the kinematic handoff's filter beside the network, and the Kalman prior
beside the rasters (numpy on small arrays holds the GIL; both got slower or tied).

Process-wide, like torch's intra-op thread count: the node turns it on from
``cycle.helper_thread`` (``crossmodal-bench`` likewise) and everything else runs its parts in order,
on the calling thread (training, the offline evaluations, the tests).
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Callable, TypeVar

M = TypeVar("M")
S = TypeVar("S")

_pool: ThreadPoolExecutor | None = None
_THREAD_NAME = "crossmodal_helper"


def set_helper_thread(enabled: bool) -> None:
    """Start (``True``) or stop (``False``) the process's helper thread."""
    global _pool
    if enabled and _pool is None:
        _pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=_THREAD_NAME)
    elif not enabled and _pool is not None:
        _pool.shutdown(wait=True)
        _pool = None


def helper_thread_enabled() -> bool:
    """Whether :func:`beside` runs its side part on the helper thread."""
    return _pool is not None


def beside(main: Callable[[], M], side: Callable[[], S]) -> tuple[M, S]:
    """``(main(), side())``: ``side`` on the helper thread while ``main`` runs on this one; both in
    order on this thread when the helper is off or this is the helper thread. While the helper
    is busy with an earlier ``side``, this one waits its turn. ``side`` has finished when this
    returns, also when ``main`` raises; an exception from either is raised here. ``side`` must
    not depend on thread-local state (e.g. torch's grad mode: set it inside ``side``)."""
    pool = _pool
    if pool is None or threading.current_thread().name.startswith(_THREAD_NAME):
        return main(), side()
    future = pool.submit(side)
    try:
        result = main()
    except BaseException:
        wait([future])
        raise
    return result, future.result()
