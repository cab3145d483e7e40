"""``python -m crossmodal_ros.ros.failover_bench``: branch changes of the real node under CPU load.

One run = the node in its own process, ``crossmodal-replay`` in its own process (its own DDS
settings), a probe in this process, and optionally CPU burners (``--burners N``, processes that
spin for a bounded time and stop by themselves). The DDS profile of the node and of the replay
are chosen separately (``--node-profile`` / ``--replay-profile``: ``default`` = no
``FASTRTPS_DEFAULT_PROFILES_FILE``, ``shipped`` = ``config/fastdds_large_messages.xml``).

Reported: the ``~/active_branch`` sequence as an outside (transient-local) subscriber saw it,
branch changes after the first one, the failover delay of each mute (first non-``lidar`` cycle
stamp minus the last cloud stamp published before the mute), clouds published by the replay,
received by an independent subscriber in this process (default DDS) and accepted by the node
(its ``/diagnostics``), and the kernel's UDP receive-buffer overflows during the run
(``/proc/net/snmp`` ``RcvbufErrors``: datagrams, e.g. cloud fragments, dropped because a
receiving socket was full).

    python -m crossmodal_ros.ros.failover_bench --bag BAG --burners 2 --mute /sensing/lidar/points@8-12
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.core.stamps import NS_PER_S

REPO = Path(__file__).resolve().parents[2]
PROFILE = REPO / "config" / "fastdds_large_messages.xml"
LIDAR = DEFAULT_TOPICS["lidar"]  # the topic muted and counted
BURNER = "import time\nend = time.monotonic() + {s}\nwhile time.monotonic() < end:\n    pass\n"


def start_burners(count: int, duration_s: float) -> list[subprocess.Popen]:
    """``count`` processes that keep one core busy each and exit by themselves after ``duration_s``."""
    return [subprocess.Popen([sys.executable, "-c", BURNER.format(s=float(duration_s))]) for _ in range(count)]


def stop_burners(burners: list[subprocess.Popen]) -> None:
    for b in burners:
        if b.poll() is None:
            b.terminate()
        b.wait(timeout=10)


def dds_env(profile: str, domain_id: int) -> dict:
    """Environment for a process on ``domain_id`` with the ``default`` or ``shipped`` Fast DDS settings."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    if profile == "shipped":
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    elif Path(profile).is_file():
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(Path(profile).resolve())
    elif profile != "default":
        raise ValueError(f"profile must be 'default', 'shipped' or a profiles XML file, not {profile!r}")
    return env


def udp_rcvbuf_errors() -> int:
    """Kernel-wide UDP ``RcvbufErrors`` (``/proc/net/snmp``); -1 when unreadable."""
    try:
        lines = [ln.split() for ln in Path("/proc/net/snmp").read_text().splitlines() if ln.startswith("Udp:")]
        return int(lines[1][lines[0].index("RcvbufErrors")])
    except (OSError, ValueError, IndexError):
        return -1


@dataclass
class Observed:
    """What the probe saw; times are receipt ``time.monotonic()`` seconds."""

    branches: list[tuple[float, str]] = field(default_factory=list)
    diag: list[tuple[int, dict[str, dict[str, str]]]] = field(default_factory=list)  # (stamp, {status: values})
    clouds: list[tuple[float, int]] = field(default_factory=list)  # (receipt, stamp)
    markers: list[float] = field(default_factory=list)  # receipts
    lock: threading.Lock = field(default_factory=threading.Lock)


def _probe_node(context, observed: Observed, node_name: str, count_clouds: bool):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.node import Node
    from rclpy.qos import (
        DurabilityPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )
    from sensor_msgs.msg import PointCloud2
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    from crossmodal_ros.core.readers import stamp_to_ns

    node = Node("crossmodal_failover_probe", context=context)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)

    def on_branch(msg) -> None:
        with observed.lock:
            observed.branches.append((time.monotonic(), msg.data))

    def on_diag(msg) -> None:
        entry = {s.name.rsplit(": ", 1)[-1] if ": " in s.name else s.name: {kv.key: kv.value for kv in s.values}
                 for s in msg.status}
        with observed.lock:
            observed.diag.append((stamp_to_ns(msg.header.stamp), entry))

    def on_cloud(msg) -> None:
        with observed.lock:
            observed.clouds.append((time.monotonic(), stamp_to_ns(msg.header.stamp)))

    def on_markers(_raw) -> None:
        with observed.lock:
            observed.markers.append(time.monotonic())

    node.create_subscription(String, f"/{node_name}/active_branch", on_branch, latched)
    node.create_subscription(MarkerArray, f"/{node_name}/markers", on_markers,
                             QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diag, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    if count_clouds:
        node.create_subscription(PointCloud2, LIDAR, on_cloud, qos_profile_sensor_data)
    return node


def run_once(bag: Path, domain_id: int, node_profile: str = "default", replay_profile: str = "default",
             burners: int = 0, mutes: list[str] | None = None, drops: list[str] | None = None, seed: int = 0,
             params: list[str] | None = None, count_clouds: bool = True, work: Path | None = None,
             node_env: dict | None = None, restart_at_s: float | None = None) -> dict:
    """One replay of ``bag`` against a fresh node; see the module docstring for what is reported.
    ``node_env`` replaces the node's environment (``node_profile`` then only sets the DDS file);
    ``restart_at_s`` stops the node that many wall seconds into the replay and starts a new one."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from crossmodal_ros.ros.node_process import (
        spin_in_background,
        start_predictor,
        stop_predictor,
    )

    work = Path(work or tempfile.mkdtemp(prefix="crossmodal_failover_"))
    env = dds_env(node_profile, domain_id) if node_env is None else {**node_env, **{
        k: v for k, v in dds_env(node_profile, domain_id).items() if k.startswith(("ROS_", "FASTRTPS_"))}}
    if node_profile == "default" and node_env is None:
        env["CROSSMODAL_FASTDDS_PROFILE"] = "off"  # the node's own choice: off, to measure default DDS
    node_params = ["cycle.diagnostics_period_s:=0.0", *(params or [])]
    logs = []

    def start(i: int):
        log = open(work / f"node{i}.log", "w")  # noqa: SIM115 - closed after the run
        logs.append(log)
        return start_predictor(domain_id, node_params, stdout=log, env=env)

    node = start(0)
    os.environ.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)  # the probe is an outside subscriber: default DDS
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    observed = Observed()
    probe = _probe_node(ctx, observed, "crossmodal_predictor", count_clouds)
    executor = spin_in_background(probe, ctx)
    burn: list[subprocess.Popen] = []
    report_path = work / "replay.json"
    restarted_at = restarted_up = None
    try:
        deadline = time.monotonic() + 90.0
        while probe.count_publishers(DIAGNOSTICS_TOPIC) == 0 and time.monotonic() < deadline:
            if node.poll() is not None:
                raise RuntimeError(f"node exited {node.returncode}: {(work / 'node0.log').read_text()[-2000:]}")
            time.sleep(0.05)
        time.sleep(1.0)  # the node is up; its participant settles before the load starts
        # bounded: they end by themselves a little after the replay, even if this process dies
        burn = start_burners(burners, duration_s=bag_duration_s(bag) + 60.0)
        cmd = [sys.executable, "-m", "crossmodal_ros.ros.replay", str(bag), "--wait-subscribers-s", "20",
               "--report", str(report_path), "--seed", str(seed)]
        for m in mutes or []:
            cmd += ["--mute", m]
        for d in drops or []:
            cmd += ["--drop", d]
        udp0 = udp_rcvbuf_errors()
        load0 = os.getloadavg()[0]
        t_replay = time.monotonic()
        replay_proc = subprocess.Popen(cmd, env=dds_env(replay_profile, domain_id), cwd=REPO,
                                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if restart_at_s is not None:
            time.sleep(restart_at_s)
            stop_predictor(node)
            restarted_at = time.monotonic()
            node = start(1)
            while time.monotonic() < restarted_at + 90.0 and probe.count_publishers(
                    "/crossmodal_predictor/markers") == 0:
                time.sleep(0.02)
            restarted_up = time.monotonic()
        replay_out, _ = replay_proc.communicate(timeout=900)
        udp1 = udp_rcvbuf_errors()
        load1 = os.getloadavg()[0]
        time.sleep(1.0)  # last cycles (reliable)
    finally:
        stop_burners(burn)
        rc, _ = stop_predictor(node)
        executor.shutdown()
        ctx.try_shutdown()
        for log in logs:
            log.close()
    replay_counts = json.loads(report_path.read_text()) if report_path.exists() else {}
    node_logs = "".join((work / f"node{i}.log").read_text(errors="replace") for i in range(len(logs)))
    return summarise(observed, replay_counts, bag_start_ns(bag), mutes or [], {
        "node_profile": node_profile, "replay_profile": replay_profile, "burners": burners, "drops": drops or [],
        "seed": seed, "udp_rcvbuf_errors": udp1 - udp0 if udp0 >= 0 else None, "node_exit_code": rc,
        "load_avg_1min": [round(load0, 2), round(load1, 2)], "cpus": os.cpu_count(),
        "stale_log_lines": node_logs.count("lidar STALE"), "traceback": "Traceback" in node_logs,
        "replay_log_tail": replay_out[-600:], "restart_wall_s": None if restarted_at is None
        else round(restarted_at - t_replay, 2), "replay_start_monotonic": t_replay,
        "restarted_monotonic": restarted_at, "restarted_up_monotonic": restarted_up, "fastdds_profile_log": [ln.split("]: ", 1)[-1] for ln in node_logs.splitlines()
                                                                      if "Fast DDS" in ln][:2],
        "work": str(work)})


def bag_duration_s(bag: Path) -> float:
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        return (reader.end_time - reader.start_time) / NS_PER_S


def bag_start_ns(bag: Path) -> int:
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        return int(reader.start_time)


def summarise(observed: Observed, replay_counts: dict, start_ns: int, mutes: list[str], extra: dict) -> dict:
    """Branch sequence, changes after the first branch, failover delays, cloud counts."""
    from crossmodal_ros.core.muting import parse_mute

    with observed.lock:
        markers = list(observed.markers)
        branches = list(observed.branches)
        diag = list(observed.diag)
        clouds = list(observed.clouds)
    sequence = [b for _, b in branches]
    cycles = [(t, d["branch"]) for t, d in diag if "branch" in d and d["branch"].get("cycles")
              and d["branch"].get("status_only") != "true"]  # cycles only, not status-only results
    stamped = [((t - start_ns) / NS_PER_S, v["branch"]) for t, v in cycles]
    sent = replay_counts.get("sent_s_by_topic", {}).get(LIDAR, [])
    delays = []
    for m in mutes:
        w = parse_mute(m)
        if w.topic != LIDAR:
            continue
        before = [s for s in sent if s < w.start_s]
        down = next((t for t, b in stamped if t >= w.start_s and b != "lidar"), None)
        back = next((t for t, b in stamped if down is not None and t > down and b == "lidar"), None)
        # the node's own view of the LiDAR just before the mute: OK (0.45 s timeout) or DEGRADED (1.6 s)
        at_mute = next((d["input lidar"].get("state") for t, d in reversed(diag)
                        if "input lidar" in d and (t - start_ns) / NS_PER_S < w.start_s), None)
        delays.append({"mute": m, "lidar_state_at_mute": at_mute, "last_cloud_s": before[-1] if before else None,
                       "first_down_s": down, "failover_delay_s": round(down - before[-1], 3) if down and before else None,
                       "back_s": back, "back_after_end_s": round(back - w.end_s, 3) if back and w.end_s else None})
    last_lidar = next((d["input lidar"] for _, d in reversed(diag) if "input lidar" in d), {})
    windows = [parse_mute(m) for m in mutes if parse_mute(m).topic == LIDAR]
    got = sorted({(s - start_ns) / NS_PER_S for _, s in clouds})
    gaps = [(a, b - a) for a, b in itertools.pairwise(got)
            if not any(w.start_s - 0.2 <= b and a <= (w.end_s or 1e9) for w in windows)]
    switch_stamps = [round(t, 2) for (t, b), (_, prev) in zip(stamped[1:], stamped[:-1]) if b != prev]
    return {
        "branch_sequence": sequence,
        "changes_after_start": max(0, len(sequence) - 1),
        "switch_stamps_s": switch_stamps,
        "first_cycle_branch": stamped[0][1] if stamped else None,
        "cycles_seen": len(stamped),
        "branch_cycles": {b: sum(1 for _, x in stamped if x == b) for b in sorted({x for _, x in stamped})},
        "failover": delays,
        "clouds_published": replay_counts.get("published_by_topic", {}).get(LIDAR),
        "clouds_dropped_by_replay": replay_counts.get("dropped"),
        "clouds_received_probe": len(got) if clouds else None,
        "probe_largest_gap_s": round(max((g for _, g in gaps), default=0.0), 3) if clouds else None,
        "probe_gaps_over_0.45s": [(round(a, 2), round(g, 2)) for a, g in gaps if g > 0.45] if clouds else None,
        "node_lidar_status": last_lidar,
        "branch_receipts": [(round(t, 3), b) for t, b in branches],
        "markers_received": len(markers),
        "replay_sent_lidar_s": sent,
        "branch_by_stamp": [(round(t, 2), b) for i, (t, b) in enumerate(stamped) if i == 0 or stamped[i - 1][1] != b],
        "branch_statuses": [(round((t - start_ns) / NS_PER_S, 2), v.get("branch"), v.get("cycles"), v.get("switched"),
                             v.get("reason", "")[:80]) for t, v in cycles],
        "replay_publish_late_ms": replay_counts.get("publish_late_ms"),
        "replay_publish_call_ms": replay_counts.get("publish_call_ms"),
        "markers_after_restart_s": None if extra.get("restarted_up_monotonic") is None else next(
            (round(t - extra["restarted_up_monotonic"], 3) for t in markers if t > extra["restarted_up_monotonic"]), None),
        **extra,
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="failover_bench", description=__doc__.splitlines()[0])
    p.add_argument("--bag", type=Path, required=True)
    p.add_argument("--burners", type=int, default=2, help="CPU-burning helper processes (bounded)")
    p.add_argument("--node-profile", default="default", help="default, shipped or a Fast DDS profiles XML")
    p.add_argument("--replay-profile", default="default", help="default, shipped or a Fast DDS profiles XML")
    p.add_argument("--mute", action="append", default=[])
    p.add_argument("--drop", action="append", default=[])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--param", action="append", default=[], metavar="NAME:=VALUE")
    p.add_argument("--domain-id", type=int, default=91)
    p.add_argument("--no-count-clouds", action="store_true", help="no independent cloud subscriber in the probe")
    p.add_argument("--out", type=Path)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    result = run_once(args.bag, args.domain_id, args.node_profile, args.replay_profile, args.burners, args.mute,
                      args.drop, args.seed, ["use_sim_time:=true", *args.param], count_clouds=not args.no_count_clouds)
    text = json.dumps({k: v for k, v in result.items() if k != "branch_receipts"}, indent=1)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
