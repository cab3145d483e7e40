"""The one latency summary format of the project: ``{"p50_ms", "p99_ms", "max_ms", "n"}``.

Used by the run summaries (predict-bag, the demo), ``crossmodal-bench`` (cycles and stages), the
DDS bench, the soak and the inputs bench, so every latency figure reads the same way.
"""

from __future__ import annotations

import numpy as np


def latency_summary_ms(values_ms, digits: int = 3) -> dict[str, float | int | None]:
    """Median, 99th percentile (numpy's linear interpolation) and maximum of ``values_ms``
    (milliseconds), rounded to ``digits``, and their count; ``None`` values and ``n`` 0 when empty.
    Non-finite values are left out."""
    v = np.asarray(list(values_ms) if not isinstance(values_ms, np.ndarray) else values_ms, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"p50_ms": None, "p99_ms": None, "max_ms": None, "n": 0}
    return {"p50_ms": round(float(np.percentile(v, 50)), digits), "p99_ms": round(float(np.percentile(v, 99)), digits),
            "max_ms": round(float(v.max()), digits), "n": int(v.size)}
