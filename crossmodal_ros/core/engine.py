"""The node's runtime without ROS: messages in, one cycle per tracks message, results out.

``PredictionEngine`` is shared by the live node (``ros/node.py``) and the offline bag tools
(``tools/predict_bag.py``), so both read, buffer, judge health, select the branch and predict
identically. Message objects may be rclpy messages or ``rosbags`` objects (attribute access).
No handler raises: bad input is recorded as a ``Problem`` and in the input's health.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

from crossmodal_ros.core.branch import BranchDecision, BranchSelector
from crossmodal_ros.core.camera import camera_extrinsics
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.health import OK, HealthMonitor, InputState, check_cloud, check_image
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.predictor import CONSTANT_VELOCITY, ConstantVelocityPredictor, Predictor
from crossmodal_ros.core.readers import (
    TRACK_READERS,
    MessageError,
    read_camera_info,
    read_image,
    read_odometry,
    read_pointcloud2,
)
from crossmodal_ros.core.types import Predictions
from crossmodal_ros.core.windows import InputPipeline

logger = logging.getLogger(__name__)

LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY = (
    "lidar", "camera", "camera_info", "semantic", "tracks", "odometry")


@dataclass
class Problem:
    """One kind of bad input or failure, counted; ``text`` is the latest occurrence."""

    code: str
    text: str
    count: int = 0
    last_stamp_ns: int | None = None


@dataclass
class CycleResult:
    """What one cycle produced and why."""

    stamp_ns: int
    predictions: Predictions | None
    decision: BranchDecision
    health: dict[str, InputState]
    backend: str
    latency_ms: float
    stage_ms: dict[str, float] = field(default_factory=dict)
    num_agents: int = 0
    note: str = ""


class PredictionEngine:
    """Buffers, health, branch selection and the predictor, driven by message callbacks."""

    def __init__(self, config: NodeConfig, predictor: Predictor | None = None, inputs: InputsConfig | None = None):
        self.config = config
        self.inputs = inputs or InputsConfig()
        self.predictor: Predictor = predictor or ConstantVelocityPredictor(self.inputs.predicted_steps)
        self.fallback = ConstantVelocityPredictor(self.inputs.predicted_steps)
        ex = config.extrinsics
        self.pipeline = InputPipeline(
            self.inputs,
            T_ego_from_lidar=se3_from_xyz_rpy(ex.lidar_xyz_m, ex.lidar_rpy_rad),
            T_ego_from_camera=camera_extrinsics(ex.camera_xyz_m, ex.camera_rpy_rad),
        )
        h = config.health
        timeouts = {LIDAR: h.lidar_timeout_s, CAMERA: h.camera_timeout_s, CAMERA_INFO: 1e9,
                    TRACKS: h.tracks_timeout_s, ODOMETRY: h.odometry_timeout_s}
        if config.topics.camera_semantic:
            timeouts[SEMANTIC] = h.semantic_timeout_s
        self.health = HealthMonitor(timeouts)
        self.selector = BranchSelector(config.branch.hysteresis_s)
        self.problems: dict[str, Problem] = {}
        self.read_tracks = TRACK_READERS[config.topics.tracked_objects_type]
        self.cycles = 0
        self.overruns = 0

    # -------------------------------------------------------------- problems
    def record_problem(self, code: str, text: str, stamp_ns: int | None = None) -> None:
        """Count a problem of kind ``code`` (the node logs new kinds once, repeats throttled)."""
        p = self.problems.setdefault(code, Problem(code, text))
        p.text, p.count, p.last_stamp_ns = text, p.count + 1, stamp_ns

    def _reject(self, name: str, err: Exception, stamp_ns: int | None) -> None:
        code = getattr(err, "code", f"{name}_unexpected_error")
        text = f"{name}: {err}" if isinstance(err, MessageError) else f"{name}: unexpected {type(err).__name__}: {err}"
        self.record_problem(code, text, stamp_ns)
        self.health.message_invalid(name, stamp_ns, str(err))

    @staticmethod
    def _stamp(msg) -> int | None:
        try:
            return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        except Exception:  # noqa: BLE001 - a message without a usable header
            return None

    # -------------------------------------------------------------- inputs
    def on_cloud(self, msg) -> None:
        stamp = self._stamp(msg)
        try:
            cloud = read_pointcloud2(msg)
            reason = check_cloud(cloud, self.config.health.min_points, self.config.health.max_nonfinite_fraction)
            if reason:
                raise MessageError("cloud_degraded", reason)
        except Exception as err:  # noqa: BLE001 - never let bad input escape a callback
            self._reject(LIDAR, err, stamp)
            return
        self.health.message_ok(LIDAR, cloud.stamp_ns)
        if self.health.is_ok(LIDAR):
            self.pipeline.add_cloud(cloud)

    def on_image(self, msg) -> None:
        stamp = self._stamp(msg)
        try:
            image = read_image(msg)
            reason = check_image(image, self.pipeline.camera_info)
            if reason:
                raise MessageError("image_size_mismatch", reason)
        except Exception as err:  # noqa: BLE001
            self._reject(CAMERA, err, stamp)
            return
        self.health.message_ok(CAMERA, image.stamp_ns)
        if self.health.is_ok(CAMERA):
            self.pipeline.add_image(image)

    def on_semantic(self, msg) -> None:
        if SEMANTIC not in self.health.inputs:
            return
        stamp = self._stamp(msg)
        try:
            labels = read_image(msg, expect_mono=True)
        except Exception as err:  # noqa: BLE001
            self._reject(SEMANTIC, err, stamp)
            return
        self.health.message_ok(SEMANTIC, labels.stamp_ns)
        if self.health.is_ok(SEMANTIC):
            self.pipeline.add_labels(labels)

    def on_camera_info(self, msg) -> None:
        stamp = self._stamp(msg)
        try:
            info = read_camera_info(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(CAMERA_INFO, err, stamp)
            return
        self.health.message_ok(CAMERA_INFO, stamp or 0)
        self.pipeline.add_camera_info(info)

    def on_odometry(self, msg) -> None:
        stamp = self._stamp(msg)
        try:
            pose = read_odometry(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(ODOMETRY, err, stamp)
            return
        if self.pipeline.add_odometry(pose):
            self._after_clock_jump(pose.stamp_ns)
        self.health.message_ok(ODOMETRY, pose.stamp_ns)

    def on_tracks(self, msg) -> CycleResult | None:
        """Buffer tracks; in ``tracks`` trigger mode run one cycle at their stamp."""
        stamp = self._stamp(msg)
        try:
            tracks, dropped = self.read_tracks(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(TRACKS, err, stamp)
            return None
        if tracks.stamp_ns == 0 and tracks.num_objects == 0:
            return None  # an empty MarkerArray carries no stamp; nothing to predict
        if dropped:
            self.record_problem("tracks_dropped_objects", f"tracks: dropped {dropped} object(s) with non-finite pose, "
                          "duplicate id or foreign frame", tracks.stamp_ns)
        if self.pipeline.add_tracks(tracks):
            self._after_clock_jump(tracks.stamp_ns)
        self.health.message_ok(TRACKS, tracks.stamp_ns)
        if self.config.cycle.trigger == "tracks":
            return self.cycle(tracks.stamp_ns)
        return None

    def _after_clock_jump(self, now_ns: int) -> None:
        """Time went backwards (bag loop): buffers were cleared; restart health and branch clocks."""
        self.record_problem("clock_jump_back", "input stamps went backwards: buffers reset", now_ns)
        self.health.reset()
        self.selector = BranchSelector(self.config.branch.hysteresis_s)

    # -------------------------------------------------------------- cycle
    def cycle(self, now_ns: int) -> CycleResult:
        """Judge health, pick the branch, assemble the window at ``now_ns`` and predict."""
        t0 = time.perf_counter()
        health = self.health.evaluate(now_ns)
        lidar_ok = health[LIDAR].state == OK
        camera_ok = health[CAMERA].state == OK and self.pipeline.camera_info is not None
        reasons = []
        if not lidar_ok:
            reasons.append(f"lidar {health[LIDAR].state}: {health[LIDAR].reason}")
        if not lidar_ok and not camera_ok:
            cam_reason = health[CAMERA].reason or "no CameraInfo yet"
            reasons.append(f"camera {health[CAMERA].state}: {cam_reason}")
        decision = self.selector.update(now_ns, lidar_ok, camera_ok, "; ".join(reasons))
        t_window = time.perf_counter()
        window = self.pipeline.window(now_ns)
        stage = {"window": (time.perf_counter() - t_window) * 1e3}
        self.cycles += 1
        if window is None:
            return CycleResult(now_ns, None, decision, health, "none", (time.perf_counter() - t0) * 1e3, stage,
                               note="no tracks within tolerance of the cycle stamp")
        note = ""
        try:
            predictions = self.predictor.step(window, decision.branch)
        except Exception as err:  # noqa: BLE001 - a failing model must not silence the node
            self.record_problem("predictor_error", f"predictor failed on branch {decision.branch}: "
                          f"{type(err).__name__}: {err}; served by constant velocity", now_ns)
            predictions = self.fallback.step(window, decision.branch)
            predictions.backend = f"{CONSTANT_VELOCITY} (fallback after error)"
            note = "predictor error"
        stage.update(predictions.stage_ms)
        latency = (time.perf_counter() - t0) * 1e3
        if latency > 1e3 * self.config.cycle.timer_period_s:
            self.overruns += 1
        return CycleResult(now_ns, predictions, decision, health, predictions.backend, latency, stage,
                           num_agents=predictions.num_agents, note=note)


def health_summary(health: dict[str, InputState]) -> dict[str, str]:
    """{input: 'STATE: reason'} for logs and summaries."""
    return {name: (s.state if not s.reason else f"{s.state}: {s.reason}") for name, s in health.items()}

