"""``python -m crossmodal_ros.ros.bench_dds``: the DDS parts of ``crossmodal-bench`` (issue 7).

Three processes on loopback DDS (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, the shipped Fast
DDS profile from ``FASTRTPS_DEFAULT_PROFILES_FILE``):

1. the real ``crossmodal_predictor`` node (``python -m crossmodal_ros.ros.node``);
2. a publisher (``bench_dds publish``) that replays a prepared recording at its own rate,
   recording ``time.time_ns()`` right after publishing each tracks message;
3. this process, the probe: receives ``~/markers`` (raw CDR) and ``/diagnostics``, stamps each
   markers message at receipt with ``time.time_ns()``.

The end-to-end latency of a cycle is receipt(markers with stamp s) - publication(tracks with
stamp s). The prepared recording (a temporary MCAP bag) has clouds densified to ``--cloud-mb``
MB and tracks replicated to ``--agents`` agents (``crossmodal_ros.tools.bench`` helpers).
``dropped`` = tracks messages published without markers received; ``overruns`` = the node's
own count (cycles over ``cycle.timer_period_s``, 100 ms) from its last ``/diagnostics``;
``over_100ms`` = end-to-end latencies above one 10 Hz period.

Memory: ``crossmodal_ros.ros.soak.run_soak`` loops the same prepared recording for
``--rss-minutes`` of recording time at ``--rss-rate`` and samples the node's VmRSS;
``rss_growth_pct`` is the growth after warm-up (median of the last quarter of samples vs the
first quarter, after the first 20 %) relative to the RSS after warm-up.

Also times building and serialising the markers message (``ros/conversions.marker_array``)
for a few agent counts, the part of "marker building" that needs rclpy.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from crossmodal_ros.core.percentiles import latency_summary_ms
from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.gc_freeze import freeze_startup_objects
from crossmodal_ros.core.input_kinds import DEFAULT_TOPICS
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.remapping import node_topic, parse_input_remaps
from crossmodal_ros.core.readers import stamp_to_ns
from crossmodal_ros.core.stamps import NS_PER_S

REPO = Path(__file__).resolve().parents[2]
TRACKS, LIDAR = DEFAULT_TOPICS["tracks"], DEFAULT_TOPICS["lidar"]  # topic names
MARKERS = "/crossmodal_predictor/markers"


def _env() -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(REPO / "config/fastdds_large_messages.xml"))
    return env


# ------------------------------------------------------------------ the prepared recording
def prepare_bag(src: Path, out: Path, agents: int, cloud_mb: float, seconds: float | None,
                remaps: dict[str, str] | None = None) -> dict:
    """Write ``out`` (MCAP): ``src`` with clouds densified to ``cloud_mb`` MB and tracks
    replicated to ``agents`` agents; other messages copied byte for byte. Topics are written under
    the names the node reads them as under ``remaps`` (``core.remapping``, ``--remap``)."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer

    from crossmodal_ros.data.rosbags_messages import jazzy_typestore
    from crossmodal_ros.offline.workloads import densify_cloud, replicate_tracks

    ts = jazzy_typestore()
    sizes = []
    with AnyReader([Path(src)]) as reader, Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        names = {c.topic: node_topic(remaps or {}, c.topic) for c in reader.connections}
        conns = {c.topic: writer.add_connection(names[c.topic], c.msgtype, typestore=ts)
                 for c in reader.connections if names[c.topic] is not None}
        t0 = reader.start_time
        for i, (conn, t_ns, raw) in enumerate(reader.messages(connections=[c for c in reader.connections
                                                                           if c.topic in conns])):
            if seconds is not None and (t_ns - t0) / NS_PER_S > seconds:
                break
            topic = names[conn.topic]
            if topic == LIDAR:
                msg = reader.deserialize(raw, conn.msgtype)
                points = int(cloud_mb * 1e6 / int(msg.point_step))
                raw = ts.serialize_cdr(densify_cloud(msg, points, seed=i), conn.msgtype)
                sizes.append(len(raw))
            elif topic == TRACKS:
                raw = ts.serialize_cdr(replicate_tracks(reader.deserialize(raw, conn.msgtype), agents), conn.msgtype)
            writer.write(conns[conn.topic], t_ns, bytes(raw))
    return {"cloud_bytes_mean": float(np.mean(sizes)) if sizes else 0.0, "clouds": len(sizes)}


# ------------------------------------------------------------------ process 2: the publisher
def publish_main(args) -> int:
    """Replay ``--bag`` at ``--rate`` and write {tracks stamp ns: publication ns} to ``--stamps-out``."""
    import rclpy
    from rclpy.node import Node
    from rosbags.highlevel import AnyReader

    from crossmodal_ros.ros.replay import PUB_QOS, message_class, wait_for_subscribers

    rclpy.init(domain_id=args.domain_id)
    node = Node("crossmodal_bench_publisher")
    items = []
    with AnyReader([Path(args.bag)]) as reader:
        t0 = reader.start_time
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            stamp = None
            if conn.topic == TRACKS:
                m = reader.deserialize(raw, conn.msgtype)
                if m.markers:
                    stamp = stamp_to_ns(m.markers[0].header.stamp)
            items.append(((t_ns - t0) / NS_PER_S, conn.topic, bytes(raw), stamp))
    pubs = {t: node.create_publisher(message_class(mt), t, PUB_QOS) for t, mt in types.items()}
    missing = wait_for_subscribers(node, pubs, 20.0)
    if missing:
        print(f"publisher: no subscriber on {missing}", file=sys.stderr, flush=True)
    time.sleep(0.5)  # the node's subscriptions matched; give the reverse matching a moment
    freeze_startup_objects()  # a full GC pass here would delay publications, not the node
    published: dict[int, int] = {}
    wall0 = time.monotonic()
    for t_rel, topic, raw, stamp in items:
        delay = wall0 + t_rel / args.rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        pubs[topic].publish(raw)
        if stamp is not None:
            published[stamp] = time.time_ns()
    Path(args.stamps_out).write_text(json.dumps({str(k): v for k, v in published.items()}))
    time.sleep(0.5)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# ------------------------------------------------------------------ process 3: the probe
#: Source tree the node runs from (``--node-src``: e.g. an older commit's ``git archive``, for
#: before/after figures); None = this checkout.
NODE_SRC: Path | None = None


def start_node(domain_id: int, params: list[str], log_path: Path) -> subprocess.Popen:
    """The node (``ros/node_process.start_predictor``) with one diagnostics message per cycle,
    its output in ``log_path``, run from ``NODE_SRC`` when set."""
    from crossmodal_ros.ros.node_process import start_predictor

    env = _env()
    if NODE_SRC is not None:
        env["PYTHONPATH"] = str(NODE_SRC) + os.pathsep + env.get("PYTHONPATH", "")
    log = open(log_path, "w")  # noqa: SIM115 - lives as long as the process
    return start_predictor(domain_id, ["cycle.diagnostics_period_s:=0.0", *params], stdout=log, env=env,
                           cwd=NODE_SRC or REPO)


def end_to_end(bag: Path, domain_id: int, params: list[str], work: Path, warmup_s: float, log) -> dict:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from visualization_msgs.msg import MarkerArray

    from crossmodal_ros.data.rosbags_messages import jazzy_typestore
    from crossmodal_ros.ros.node_process import stop_predictor

    node_proc = start_node(domain_id, params, work / "node.log")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    probe = Node("crossmodal_bench_probe", context=ctx)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    received: list[tuple[int, bytes]] = []
    diag: dict = {}
    lock = threading.Lock()

    def on_markers(raw) -> None:
        t = time.time_ns()
        with lock:
            received.append((t, bytes(raw)))

    def on_diag(msg) -> None:
        for s in msg.status:
            if s.name.endswith(": branch"):
                values = {kv.key: kv.value for kv in s.values}
                with lock:
                    diag.update(values)
                    diag.setdefault("latency_ms_list", []).append(float(values.get("cycle_latency_ms", "nan")))
            elif s.name.endswith(": problems"):
                with lock:
                    diag["problems"] = {kv.key: kv.value for kv in s.values}

    probe.create_subscription(MarkerArray, MARKERS, on_markers, qos, raw=True)
    probe.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diag, qos)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(probe)
    freeze_startup_objects()  # the probe's own GC pauses would count as latency
    threading.Thread(target=executor.spin, daemon=True).start()
    stamps_path = work / "published.json"
    pub_proc = None
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and probe.count_publishers(MARKERS) == 0:
            if node_proc.poll() is not None:
                raise RuntimeError(f"node exited {node_proc.returncode}; see {work / 'node.log'}")
            time.sleep(0.05)
        if probe.count_publishers(MARKERS) == 0:
            raise RuntimeError("node's markers publisher not discovered")
        log("node up; starting the publisher")
        load0 = os.getloadavg()[0]
        pub_proc = subprocess.Popen([sys.executable, "-m", "crossmodal_ros.ros.bench_dds", "publish", "--bag", str(bag),
                                     "--domain-id", str(domain_id), "--stamps-out", str(stamps_path)],
                                    env=_env(), cwd=REPO)
        pub_proc.wait(timeout=600)
        time.sleep(1.5)  # last markers (reliable)
        load1 = os.getloadavg()[0]
    finally:
        if pub_proc is not None and pub_proc.poll() is None:
            pub_proc.kill()
        stop_predictor(node_proc)
        executor.shutdown()
        ctx.try_shutdown()
    published = {int(k): v for k, v in json.loads(stamps_path.read_text()).items()}
    ts = jazzy_typestore()
    got: dict[int, int] = {}
    for t, raw in received:
        m = ts.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
        if m.markers:
            h = m.markers[0].header.stamp
            got.setdefault(stamp_to_ns(h), t)
    first = min(published) if published else 0
    lat = [(got[s] - published[s]) / 1e6 for s in sorted(published) if s in got and s - first >= warmup_s * NS_PER_S]
    node_lat = np.asarray([x for x in diag.get("latency_ms_list", []) if not np.isnan(x)]) if diag else np.zeros(0)
    return {
        **latency_summary(lat),
        "published_tracks": len(published), "markers_received": len(got),
        "dropped": len([s for s in published if s not in got]),
        "overruns": int(diag.get("overruns", -1)) if diag else None,
        "over_100ms": int((np.asarray(lat) > 100.0).sum()) if lat else None,
        "node_cycles": int(diag.get("cycles", 0)) if diag else 0,
        "node_cycle_latency_ms": latency_summary_ms(node_lat, digits=2),
        "branch": diag.get("branch"), "backend": diag.get("backend"),
        "overrun_detail": diag.get("problems", {}).get("cycle_overrun"),
        "load_avg_1min": [round(load0, 2), round(load1, 2)],
    }


def latency_summary(latencies_ms: list[float]) -> dict:
    """The project's latency summary (``core.percentiles.latency_summary_ms``, 2 decimals) of the
    end-to-end latencies, with an ``error`` when nothing was received: never a 0 ms latency."""
    summary = latency_summary_ms(latencies_ms, digits=2)
    if summary["n"] == 0:
        summary["error"] = "no markers received for any published tracks message: no latency measured"
    return summary


def markers_message_cost(agents_list, reps: int = 30) -> dict:
    """ms to build the markers message, 6 modes per agent: ``line_strips``; rclpy objects
    (``marker_array``) + ``serialize_message`` (before) vs ``marker_array_cdr`` (what the node does)."""
    from rclpy.serialization import serialize_message

    from crossmodal_ros.core.markers import line_strips
    from crossmodal_ros.core.modes import select_modes
    from crossmodal_ros.core.types import Predictions
    from crossmodal_ros.ros.conversions import marker_array, marker_array_cdr

    out = {}
    for k in agents_list:
        rng = np.random.default_rng(0)
        # what the node publishes: 20 samples per agent -> 6 modes with their probabilities
        modes = select_modes(rng.normal(size=(k, 20, 10, 2)).astype(np.float32), 6)
        pred = Predictions(stamp_ns=1, frame_id="odom", track_ids=np.arange(k), class_ids=np.zeros(k, np.int64),
                           trajectories=modes.trajectories, scores=modes.probabilities,
                           probabilities=modes.probabilities, branch="lidar",
                           backend="x", dt_s=0.4, current_xy=np.zeros((k, 2), np.float32), stage_ms={})
        strips = line_strips(pred, 6, 0.3)
        build, ser, cdr, strip_ms = [], [], [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            msg = marker_array(strips, 1, "odom", 0.5, 0.2)
            t1 = time.perf_counter()
            serialize_message(msg)
            t2 = time.perf_counter()
            marker_array_cdr(strips, 1, "odom", 0.5, 0.2)
            t3 = time.perf_counter()
            line_strips(pred, 6, 0.3)
            t4 = time.perf_counter()
            build.append((t1 - t0) * 1e3)
            ser.append((t2 - t1) * 1e3)
            cdr.append((t3 - t2) * 1e3)
            strip_ms.append((t4 - t3) * 1e3)
        out[str(k)] = {"line_strips_p50_ms": round(float(np.median(strip_ms)), 3),
                       "rclpy_build_p50_ms": round(float(np.median(build)), 3),
                       "rclpy_serialize_p50_ms": round(float(np.median(ser)), 3),
                       "cdr_p50_ms": round(float(np.median(cdr)), 3)}
    return out


def rss(bag: Path, minutes: float, rate: float, domain_id: int, params: list[str], work: Path, log) -> dict:
    from crossmodal_ros.ros.soak import run_soak

    report = run_soak(bag, minutes, rate, sample_s=2.0, domain_id=domain_id, params=params,
                      log_path=work / "soak_node.log")
    m = report.get("rss_mib", {})
    first = m.get("after_warmup_first_quarter_mib")
    growth = m.get("growth_mib")
    pct = round(100.0 * growth / first, 2) if first and growth is not None else None
    short = {k: v for k, v in report.items() if k != "rss_samples"}
    return {"rss_growth_pct": pct, "rss_mib": m, "rss_first_mib": report.get("rss_first_mib"),
            "recording_minutes": short.get("recording_minutes"), "wall_minutes": short.get("wall_minutes"),
            "rate": rate, "loops": short.get("loops"), "markers": short.get("markers"), "cycles": short.get("cycles"),
            "node_latency_ms": short.get("latency_ms"), "load_avg_1min": short.get("load_avg_1min"),
            "unexpected_problems": short.get("unexpected_problems"), "ok": short.get("ok"),
            "rss_samples": report.get("rss_samples")}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "publish":
        p = argparse.ArgumentParser(prog="bench_dds publish")
        p.add_argument("--bag", type=Path, required=True)
        p.add_argument("--domain-id", type=int, required=True)
        p.add_argument("--stamps-out", type=Path, required=True)
        p.add_argument("--rate", type=float, default=1.0)
        return publish_main(p.parse_args(argv[1:]))
    p = argparse.ArgumentParser(prog="bench_dds", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--bag", type=Path, required=True)
    p.add_argument("--agents", type=int, default=32)
    p.add_argument("--seconds", type=float, default=30.0)
    p.add_argument("--cloud-mb", type=float, default=1.2)
    p.add_argument("--checkpoint", type=Path, default=None)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--helper-thread", choices=["on", "off"], default="on" if NodeConfig().cycle.helper_thread else "off",
                   help="the node's cycle.helper_thread (default as the node's)")
    p.add_argument("--torchscript", choices=["on", "off"], default="on" if NodeConfig().model.torchscript else "off",
                   help="the node's model.torchscript (default as the node's)")
    p.add_argument("--rss-minutes", type=float, default=10.0)
    p.add_argument("--rss-rate", type=float, default=2.0)
    p.add_argument("--skip-rss", action="store_true")
    p.add_argument("--skip-dds", action="store_true")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO",
                   help="as crossmodal-bench: read the node's topic FROM from --bag's topic TO; repeatable")
    p.add_argument("--domain-id", type=int, default=87)
    p.add_argument("--node-src", type=Path, default=None, help="run the node from this source tree "
                   "(e.g. `git archive` of an older commit) for before/after figures")
    p.add_argument("--markers-only", action="store_true", help="only the markers-message timing")
    p.add_argument("--warmup-s", type=float, default=2.0, help="recording seconds not counted in the latency")
    args = p.parse_args(argv)

    def log(text: str) -> None:
        print(f"[bench_dds {time.strftime('%H:%M:%S')} load {os.getloadavg()[0]:.2f}] {text}", file=sys.stderr, flush=True)

    global NODE_SRC
    NODE_SRC = args.node_src.resolve() if args.node_src else None
    params = [f"cycle.torch_threads:={args.threads}", f"cycle.helper_thread:={args.helper_thread == 'on'}",
              f"model.torchscript:={args.torchscript == 'on'}", "model.num_samples:=20"]
    if args.checkpoint is not None:
        params.append(f"model.checkpoint:={args.checkpoint}")
    result: dict = {"settings": {k: str(v) for k, v in vars(args).items()},
                    "fastdds_profile": _env()["FASTRTPS_DEFAULT_PROFILES_FILE"]}
    with tempfile.TemporaryDirectory(prefix="crossmodal_bench_dds_") as tmp:
        work = Path(tmp)
        bag = work / "bag"
        result["markers_message"] = markers_message_cost([8, 32, 128])
        if not args.markers_only:
            log(f"preparing {bag}: {args.agents} agents, {args.cloud_mb} MB clouds, {args.seconds} s")
            result["recording"] = prepare_bag(args.bag, bag, args.agents, args.cloud_mb, args.seconds,
                                              parse_input_remaps(args.remap))
        log(f"markers message: {result['markers_message']}")
        if args.markers_only:
            args.skip_dds = args.skip_rss = True
        if not args.skip_dds:
            try:
                result["dds"] = {"agents": args.agents, **end_to_end(bag, args.domain_id, params, work, args.warmup_s, log)}
            except Exception as err:  # noqa: BLE001 - report, keep the RSS part
                result["dds"] = {"error": f"{type(err).__name__}: {err}",
                                 "node_log_tail": (work / "node.log").read_text(errors="replace")[-1500:]
                                 if (work / "node.log").exists() else ""}
            log(f"dds: {result['dds']}")
        if not args.skip_rss:
            result["rss"] = rss(bag, args.rss_minutes, args.rss_rate, args.domain_id + 1, params, work, log)
            log(f"rss: growth {result['rss']['rss_growth_pct']} % ({result['rss']['rss_mib']})")
    args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
