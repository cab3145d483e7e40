"""``crossmodal-sim``: write synthetic rosbag2 recordings (see ``crossmodal_ros.sim.recording``).

Examples::

    crossmodal-sim --seed 1 --duration-s 20 --out /tmp/rec
    crossmodal-sim --suite 50 --split train --duration-s 20 --out data/sim
    crossmodal-sim --seed 1 --out /tmp/prev --preview
    crossmodal-sim --bench
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

SPLIT_SEED_BASE = {"train": 0, "val": 1_000_000, "test": 2_000_000}


def suite_seed(split: str, index: int) -> int:
    """Seed of recording ``index`` of ``split``; seeds of different splits never overlap."""
    return SPLIT_SEED_BASE[split] + int(index)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="crossmodal-sim", description="Synthetic driving world -> rosbag2")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    ap.add_argument("--layout", choices=("straight", "curved", "four_way", "t_junction"), default=None)
    ap.add_argument("--agents", type=int, default=None, help="number of agents (default: random 24-40)")
    ap.add_argument("--beams", type=int, choices=(32, 64), default=32)
    ap.add_argument("--no-camera", action="store_true", help="skip the camera topics")
    ap.add_argument("--parked-agents", action="store_true", help="publish the parked cars as tracked agents too")
    ap.add_argument("--kerb-parking", action="store_true", help="park the parked cars in a parking lane at the kerb")
    ap.add_argument("--suite", type=int, default=None, help="write N recordings into OUT/<split>/<NNN>/")
    ap.add_argument("--split", choices=tuple(SPLIT_SEED_BASE), default="train")
    ap.add_argument("--preview", action="store_true", help="write preview PNGs of the scenario into OUT")
    ap.add_argument("--bench", action="store_true", help="time a recording and print seconds")
    ap.add_argument("-v", "--verbose", action="store_true")
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")

    if a.bench:
        from crossmodal_ros.tools.bench_sim import run_bench
        r = run_bench(a.duration_s, a.seed, a.storage, a.layout or "four_way", a.beams, not a.no_camera)
        print(f"sim bench: {a.duration_s:.0f} s recording, wall {r['wall_s']:.1f} s, cpu {r['cpu_s']:.1f} s")
        return 0
    if a.out is None:
        ap.error("--out is required")
    if a.preview:
        from crossmodal_ros.sim.preview import write_previews
        from crossmodal_ros.sim.recording import Scenario
        sc = Scenario(a.seed, layout=a.layout, num_agents=a.agents, beams=a.beams, camera=not a.no_camera,
                      parked_agents=a.parked_agents, kerb_parking=a.kerb_parking)
        for p in write_previews(sc, a.out):
            print(p)
        return 0
    from crossmodal_ros.sim.recording import generate_recording
    if a.suite is not None:
        from tqdm import tqdm
        for i in tqdm(range(a.suite), desc=f"sim {a.split}"):
            generate_recording(a.out / a.split / f"{i:03d}", seed=suite_seed(a.split, i), duration_s=a.duration_s,
                               storage=a.storage, layout=a.layout, num_agents=a.agents, beams=a.beams,
                               camera=not a.no_camera, parked_agents=a.parked_agents, kerb_parking=a.kerb_parking)
        print(a.out / a.split)
        return 0
    paths = generate_recording(a.out, seed=a.seed, duration_s=a.duration_s, storage=a.storage, layout=a.layout,
                               num_agents=a.agents, beams=a.beams, camera=not a.no_camera,
                               parked_agents=a.parked_agents, kerb_parking=a.kerb_parking)
    print(paths.bag_path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
