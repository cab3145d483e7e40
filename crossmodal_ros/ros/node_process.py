"""Start and stop the predictor node in its own process, and spin helper nodes in the background.

Shared by the demo, the soak, the benchmarks and the DDS tests.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

from rclpy.executors import SingleThreadedExecutor

REPO = Path(__file__).resolve().parents[2]
PARAMS_FILE = REPO / "config" / "crossmodal_predictor.yaml"


def start_predictor(domain_id: int, params: list[str], stdout=subprocess.PIPE, params_file: Path = PARAMS_FILE,
                    env: dict | None = None, cwd: Path = REPO) -> subprocess.Popen:
    """``python -m crossmodal_ros.ros.node`` with ``params_file`` and ``-p`` overrides (``name:=value``),
    on ``domain_id`` with loopback-only discovery. ``stdout``: a file, PIPE (text) or DEVNULL."""
    cmd = [sys.executable, "-m", "crossmodal_ros.ros.node", "--ros-args", "--params-file", str(params_file)]
    for p in params:
        cmd += ["-p", p]
    env = dict(env or os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen(cmd, env=env, stdout=stdout, stderr=subprocess.STDOUT, text=True, cwd=cwd)


def stop_predictor(proc: subprocess.Popen, timeout_s: float = 20.0) -> tuple[int, str]:
    """SIGINT, wait, kill if it hangs. Returns (exit code, captured output when stdout was PIPE)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return proc.returncode, out or ""


def spin_in_background(node, context=None) -> SingleThreadedExecutor:
    """Spin ``node`` on a daemon thread; call ``shutdown()`` on the returned executor to stop."""
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    threading.Thread(target=executor.spin, daemon=True).start()
    return executor
