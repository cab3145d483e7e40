"""Benchmark the simulator (``python -m crossmodal_ros.tools.bench_sim``).

    python -m crossmodal_ros.tools.bench_sim [--duration-s 20] [--seed 0] [--layout four_way]
    python -m crossmodal_ros.tools.bench_sim --components   # CPU ms per frame: traffic, tracker, LiDAR, camera
    python -m crossmodal_ros.tools.bench_sim --compare      # bag + extract_bag vs crossmodal-dataset generate

Times are process CPU seconds (what the cores do; wall time on a shared machine says more about
the neighbours) and wall seconds.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from crossmodal_ros.sim.recording import Scenario, generate_recording


def run_bench(duration_s: float = 20.0, seed: int = 0, storage: str = "mcap", layout: str | None = "four_way",
              beams: int = 32, camera: bool = True) -> dict:
    """Wall-clock and process CPU seconds of one recording into a temporary directory."""
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        generate_recording(Path(tmp) / "rec", seed=seed, duration_s=duration_s, storage=storage, layout=layout,
                           beams=beams, camera=camera)
        return {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0, "duration_s": duration_s}


def profile_components(duration_s: float = 20.0, seed: int = 0, layout: str | None = "four_way") -> dict:
    """Mean CPU ms per frame of the traffic step, the observation (agent states, boxes, tracker
    with occlusion), the LiDAR sweep and the camera render (both rendered on every frame)."""
    sc = Scenario(seed, layout=layout)
    n = max(1, int(round(duration_s / 0.1)))
    ms = {"traffic_step": 0.0, "observe_tracker": 0.0, "lidar": 0.0, "camera": 0.0}
    for _ in range(n):
        c0 = time.process_time()
        fs = sc.observe()
        c1 = time.process_time()
        T = fs.T_odom_from_base
        sc.lidar.scan(T @ sc.rig.T_ego_from_lidar, fs.boxes, sc.world.raster, sc.frame_rng("lidar", fs.frame))
        c2 = time.process_time()
        sc.camera.render(T @ sc.rig.T_ego_from_camera, fs.boxes, sc.world.raster, sc.frame_rng("camera", fs.frame),
                         fs.brightness)
        c3 = time.process_time()
        sc.advance()
        c4 = time.process_time()
        for key, dt in (("observe_tracker", c1 - c0), ("lidar", c2 - c1), ("camera", c3 - c2), ("traffic_step", c4 - c3)):
            ms[key] += 1e3 * dt / n
    return ms


def compare_paths(duration_s: float = 20.0, seed: int = 0) -> dict:
    """CPU s and bytes: a bag + ``extract_bag`` against ``generate_recording_samples`` (same seed)."""
    from crossmodal_ros.data.dataset import extract_bag
    from crossmodal_ros.sim.generation import GenerationConfig, generate_recording_samples

    with tempfile.TemporaryDirectory() as tmp:
        c0 = time.process_time()
        rec = generate_recording(Path(tmp) / "rec", seed=seed, duration_s=duration_s)
        c1 = time.process_time()
        st = extract_bag(rec.bag_path, Path(tmp) / "from_bag")
        c2 = time.process_time()
        bag_bytes = sum(p.stat().st_size for p in rec.bag_path.rglob("*") if p.is_file())
        gen = generate_recording_samples(seed, Path(tmp) / "generated", GenerationConfig(duration_s=duration_s))
    return {"bag_cpu_s": c1 - c0, "extract_cpu_s": c2 - c1, "bag_bytes": bag_bytes, "samples": st.samples_written,
            "generate_cpu_s": gen["cpu_s"], "generate_samples": gen["samples_written"],
            "bytes_per_sample": gen["bytes_written"] / max(gen["samples_written"], 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--layout", default="four_way")
    ap.add_argument("--beams", type=int, default=32)
    ap.add_argument("--storage", default="mcap")
    ap.add_argument("--components", action="store_true", help="CPU ms per frame of each simulator stage")
    ap.add_argument("--compare", action="store_true", help="bag + extraction against direct generation")
    a = ap.parse_args(argv)
    if a.components:
        ms = profile_components(a.duration_s, a.seed, a.layout)
        print("sim components (CPU ms per frame): " + ", ".join(f"{k} {v:.1f}" for k, v in ms.items()))
        return 0
    if a.compare:
        r = compare_paths(a.duration_s, a.seed)
        sim_s = a.duration_s
        print(f"bag path: {r['bag_cpu_s'] + r['extract_cpu_s']:.1f} CPU s (sim+bag {r['bag_cpu_s']:.1f}, extract "
              f"{r['extract_cpu_s']:.1f}), {sim_s / (r['bag_cpu_s'] + r['extract_cpu_s']):.2f} sim s per CPU s, "
              f"bag {r['bag_bytes'] / 1e6:.0f} MB, {r['samples']} samples")
        print(f"generate: {r['generate_cpu_s']:.1f} CPU s, {sim_s / r['generate_cpu_s']:.2f} sim s per CPU s, "
              f"{r['generate_samples']} samples, {r['bytes_per_sample'] / 1e3:.1f} kB/sample")
        return 0
    r = run_bench(a.duration_s, a.seed, a.storage, a.layout, a.beams)
    print(f"sim bench: {a.duration_s:.0f} s recording ({a.layout}, {a.beams} beams, camera) "
          f"wall {r['wall_s']:.1f} s, cpu {r['cpu_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
