"""Keep Python's full garbage collections out of the prediction cycle.

A process holding torch, rclpy and a model tracks ~190 000 container objects; a generation-2
collection walks all of them and took 280-480 ms on the 2-core development VM under load (the one
100 ms overrun per DDS benchmark run, docs/performance.md). Almost all of those objects are
created at start-up and live until exit, so after start-up (model loaded and warmed up) they
are moved to the permanent generation with :func:`gc.freeze`; later collections only walk
objects created since, and the cycle's garbage is still collected as before.
"""

from __future__ import annotations

import gc
import time


def freeze_startup_objects() -> tuple[int, float]:
    """Collect once, then freeze every surviving object. Returns (objects frozen, ms taken)."""
    t0 = time.perf_counter()
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count(), (time.perf_counter() - t0) * 1e3
