"""Synthetic recordings generated once and reused from a cache folder (demo, benchmark, soak).

A cached recording is reused when its ``scenario.json`` (written by ``generate_recording`` after
the bag is closed) exists and names the current ``SIM_VERSION``; an incomplete folder (an
interrupted run) or one from another simulator version is generated again.
"""

from __future__ import annotations

import json
import logging
import shutil
from pathlib import Path

from crossmodal_ros.sim.recording import SIM_VERSION, generate_recording

logger = logging.getLogger(__name__)

#: The demo's scene: outside the train/val/test suite seeds, so the shipped model has not seen it.
DEMO_SEED = 9_000_007
#: The scene the benchmark and soak figures in ``docs/`` were measured on.
BENCH_SEED = 7
#: Length of the cached recordings, seconds.
CACHED_DURATION_S = 30.0


def cached_recording_dir(cache_dir: Path, seed: int, duration_s: float) -> Path:
    """``cache_dir/demo_seed<seed>_<duration>s``: where ``cached_recording`` keeps this recording."""
    return Path(cache_dir) / f"demo_seed{seed}_{duration_s:g}s"


def recording_version(out_dir: Path) -> str | None:
    """The simulator version a recording folder was written with (None: no complete recording)."""
    try:
        return json.loads((Path(out_dir) / "scenario.json").read_text()).get("version")
    except (OSError, ValueError):
        return None


def cached_recording(cache_dir: Path, seed: int, duration_s: float = CACHED_DURATION_S) -> tuple[Path, Path]:
    """(recording folder, its rosbag2 folder) of the synthetic recording of ``seed`` and
    ``duration_s``, generated into ``cache_dir`` unless a complete one is already there."""
    out = cached_recording_dir(cache_dir, seed, duration_s)
    if recording_version(out) == SIM_VERSION:
        logger.info("reusing the recording in %s", out)
    else:
        logger.info("generating a %.0f s synthetic recording (seed %d) in %s", duration_s, seed, out)
        if out.exists():
            shutil.rmtree(out)
        generate_recording(out, seed=seed, duration_s=duration_s)
    bag = next(p.parent for p in out.rglob("metadata.yaml"))
    return out, bag
