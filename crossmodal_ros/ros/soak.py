"""``python -m crossmodal_ros.ros.soak``: a long run of the real node over loopback DDS.

Starts ``crossmodal_predictor`` in its own process, replays a recording in a loop (accelerated,
``--rate``) until ``--recording-minutes`` of recording time have been played, and records the
node's resident memory (``/proc/<pid>/status`` VmRSS) and the machine's load every
``--sample-s`` seconds, the cycle latency from ``/diagnostics`` (``cycle_latency_ms``), the
markers published, and every problem code the node reported. Writes a JSON report and prints
a one-screen summary. Exit code 0 when the node survived, published, had no unexpected
problem codes (``clock_jump_back`` at each loop is expected) and its memory stayed flat after
warm-up; 1 otherwise.

    python -m crossmodal_ros.ros.soak --recording-minutes 30 --rate 4 --out out/soak.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np

from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.percentiles import latency_summary_ms
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.sim.cached_recording import BENCH_SEED, CACHED_DURATION_S, cached_recording

REPO = Path(__file__).resolve().parents[2]
#: Problem codes that a looping replay causes by design.
EXPECTED_CODES = {"clock_jump_back"}


def rss_mib(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def memory_growth(samples: list[tuple[float, float]], warmup_fraction: float = 0.2) -> dict:
    """RSS after warm-up: median of the first and last quarter of the remaining samples, and a
    least-squares slope (MiB per hour of wall time)."""
    if len(samples) < 8:
        return {"samples": len(samples)}
    t = np.array([s[0] for s in samples])
    m = np.array([s[1] for s in samples])
    keep = t >= t[0] + warmup_fraction * (t[-1] - t[0])
    t, m = t[keep], m[keep]
    q = max(1, len(m) // 4)
    slope = float(np.polyfit(t, m, 1)[0]) * 3600.0 if len(t) > 2 else 0.0
    return {"samples": int(len(m)), "after_warmup_first_quarter_mib": float(np.median(m[:q])),
            "last_quarter_mib": float(np.median(m[-q:])), "max_mib": float(m.max()),
            "growth_mib": float(np.median(m[-q:]) - np.median(m[:q])), "slope_mib_per_hour": slope}


class Monitor:
    """Light subscriber: counts markers, keeps per-cycle latency and the problem codes."""

    def __init__(self, context):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from visualization_msgs.msg import MarkerArray

        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.node = Node("crossmodal_soak_monitor", context=context)
        self.lock = threading.Lock()
        self.markers = 0
        self.latency_ms: list[float] = []
        self.cycles = 0
        self.problems: dict[str, str] = {}
        self.branches: dict[str, int] = {}
        self.node.create_subscription(MarkerArray, "/crossmodal_predictor/markers", self._on_markers, qos, raw=True)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, qos)

    def _on_markers(self, _raw) -> None:
        with self.lock:
            self.markers += 1

    def _on_diag(self, msg) -> None:
        with self.lock:
            for s in msg.status:
                values = {kv.key: kv.value for kv in s.values}
                if s.name.endswith(": branch") and "cycle_latency_ms" in values:
                    self.latency_ms.append(float(values["cycle_latency_ms"]))
                    self.cycles = max(self.cycles, int(values.get("cycles", "0")))
                    self.branches[values["branch"]] = self.branches.get(values["branch"], 0) + 1
                elif s.name.endswith(": problems"):
                    self.problems.update(values)

    def wait_for_node(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.node.count_publishers("/crossmodal_predictor/markers") > 0 and \
                    self.node.count_publishers(DIAGNOSTICS_TOPIC) > 0:
                return True
            time.sleep(0.05)
        return False


def bag_duration_s(bag: Path) -> float:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return (reader.end_time - reader.start_time) / NS_PER_S + 0.1


def run_soak(bag: Path, recording_minutes: float, rate: float, sample_s: float, domain_id: int,
             params: list[str], log_path: Path) -> dict:
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from crossmodal_ros.ros.node_process import spin_in_background, start_predictor, stop_predictor
    from crossmodal_ros.ros.replay import replay

    duration = bag_duration_s(bag)
    loops = max(1, math.ceil(recording_minutes * 60.0 / duration))
    with open(log_path, "w") as log:
        node = start_predictor(domain_id, ["cycle.diagnostics_period_s:=0.0", *params], stdout=log)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    monitor = Monitor(ctx)
    executor = spin_in_background(monitor.node, ctx)
    rss: list[tuple[float, float]] = []
    load: list[float] = []
    stop = threading.Event()

    def sample() -> None:
        t0 = time.monotonic()
        while not stop.is_set():
            r = rss_mib(node.pid)
            if r is not None:
                rss.append((time.monotonic() - t0, r))
            load.append(os.getloadavg()[0])
            stop.wait(sample_s)

    sampler = threading.Thread(target=sample, daemon=True)
    t_start = time.monotonic()
    counts: dict = {}
    try:
        if not monitor.wait_for_node(90.0):
            raise RuntimeError(f"node did not come up; see {log_path}")
        sampler.start()
        counts = replay(bag, rate=rate, loop=True, max_loops=loops, wait_s=15.0,
                        node=Node("crossmodal_soak_replay", context=ctx))
        time.sleep(1.0)  # let the last cycles arrive (reliable QoS)
    finally:
        stop.set()
        wall_s = time.monotonic() - t_start
        alive = node.poll() is None
        stop_predictor(node)
        executor.shutdown()
        ctx.try_shutdown()
    log_text = log_path.read_text(errors="replace")
    with monitor.lock:
        problems = dict(monitor.problems)
        report = {
            "bag": str(bag), "bag_duration_s": round(duration, 2), "loops": counts.get("loops", 0),
            "recording_minutes": round(counts.get("loops", 0) * duration / 60.0, 2), "rate": rate,
            "wall_minutes": round(wall_s / 60.0, 2), "published": counts.get("published", 0),
            "node_alive_at_end": alive, "node_exit_code": node.returncode,
            "markers": monitor.markers, "cycles": monitor.cycles, "branches": dict(monitor.branches),
            "latency_ms": latency_summary_ms(monitor.latency_ms),
            "rss_mib": memory_growth(rss), "rss_first_mib": rss[0][1] if rss else None,
            "load_avg_1min": {"mean": float(np.mean(load)) if load else None,
                              "max": float(np.max(load)) if load else None, "cpus": os.cpu_count()},
            "problems": problems,
            "unexpected_problems": sorted(set(problems) - EXPECTED_CODES),
            "traceback_in_log": "Traceback" in log_text,
            "rss_samples": [(round(t, 1), round(m, 1)) for t, m in rss],
        }
    growth = report["rss_mib"].get("growth_mib", 0.0)
    report["ok"] = bool(alive and report["markers"] > 0 and not report["unexpected_problems"]
                        and not report["traceback_in_log"] and growth < 20.0)
    return report


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crossmodal-soak", description=__doc__.splitlines()[0])
    p.add_argument("--bag", type=Path, help="recording to loop (default: the 30 s synthetic one of --seed, "
                                            "generated once into --cache)")
    p.add_argument("--cache", type=Path, default=REPO / ".cache")
    p.add_argument("--seed", type=int, default=BENCH_SEED)
    p.add_argument("--duration-s", type=float, default=CACHED_DURATION_S, help="length of the generated recording")
    p.add_argument("--recording-minutes", type=float, default=30.0, help="recording time to play (default 30)")
    p.add_argument("--rate", type=float, default=4.0, help="replay speed factor (default 4)")
    p.add_argument("--sample-s", type=float, default=5.0, help="RSS/load sampling period, wall seconds")
    p.add_argument("--domain-id", type=int, default=77)
    p.add_argument("--param", action="append", default=[], metavar="NAME:=VALUE", help="extra node parameter")
    p.add_argument("--out", type=Path, default=REPO / "out/soak/report.json")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.rate <= 0 or args.recording_minutes <= 0:
        print("error: --rate and --recording-minutes must be > 0", file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    bag = args.bag or cached_recording(args.cache, args.seed, args.duration_s)[1]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    report = run_soak(bag, args.recording_minutes, args.rate, args.sample_s, args.domain_id,
                      args.param, args.out.with_suffix(".node.log"))
    args.out.write_text(json.dumps(report, indent=2))
    short = {k: v for k, v in report.items() if k != "rss_samples"}
    print(json.dumps(short, indent=2))
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
