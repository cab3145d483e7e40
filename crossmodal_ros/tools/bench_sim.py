"""Benchmark: seconds to generate a recording (``python -m crossmodal_ros.tools.bench_sim``)."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from crossmodal_ros.sim.recording import generate_recording


def run_bench(duration_s: float = 20.0, seed: int = 0, storage: str = "mcap", layout: str | None = "four_way",
              beams: int = 32, camera: bool = True) -> dict:
    """Wall-clock and process CPU seconds of one recording into a temporary directory."""
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        generate_recording(Path(tmp) / "rec", seed=seed, duration_s=duration_s, storage=storage, layout=layout,
                           beams=beams, camera=camera)
        return {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0, "duration_s": duration_s}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--layout", default="four_way")
    ap.add_argument("--beams", type=int, default=32)
    ap.add_argument("--storage", default="mcap")
    a = ap.parse_args(argv)
    r = run_bench(a.duration_s, a.seed, a.storage, a.layout, a.beams)
    print(f"sim bench: {a.duration_s:.0f} s recording ({a.layout}, {a.beams} beams, camera) "
          f"wall {r['wall_s']:.1f} s, cpu {r['cpu_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
