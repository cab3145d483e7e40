"""The ``crossmodal_predictor`` node: a thin rclpy shell around ``core.engine.PredictionEngine``.

Run: ``crossmodal_predictor --ros-args --params-file config/crossmodal_predictor.yaml`` or
``python -m crossmodal_ros.ros.node --ros-args ...``. Its topics are ``core.input_kinds``'s
(``DEFAULT_TOPICS``, ``OUTPUT_TOPICS``), renamed by remapping (``-r /sensing/lidar/points:=/my/points``).
"""

from __future__ import annotations

import importlib
import os
import queue
import sys
import threading
import time
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, PointCloud2
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from crossmodal_ros.core.config_loading import ConfigError
from crossmodal_ros.core.diagnostics import cycle_statuses
from crossmodal_ros.core.diagnostics import DIAGNOSTICS_TOPIC
from crossmodal_ros.core.engine import CycleResult, PredictionEngine
from crossmodal_ros.core.gc_freeze import freeze_startup_objects
from crossmodal_ros.core.helper_thread import set_helper_thread
from crossmodal_ros.core.input_kinds import (
    CAMERA,
    CAMERA_INFO,
    DEFAULT_TOPICS,
    LIDAR,
    ODOMETRY,
    OUTPUT_TOPICS,
    SEMANTIC,
    TRACKS,
)
from crossmodal_ros.core.markers import line_strips, text_labels
from crossmodal_ros.core.overlay import draw_cycle_overlay, encode_jpeg, overlay_inputs
from crossmodal_ros.core.predicted_objects import build_predicted_objects, cycle_tracks, predicted_objects_cdr
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.inference.predictor_loading import PredictorLoadError, load_predictor, sampling_settings_text
from crossmodal_ros.ros.conversions import compressed_image_msg, diagnostic_array, image_msg, marker_array_cdr
from crossmodal_ros.ros.params import declare_node_parameters, on_set_parameters

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: A problem code already logged is logged again at most this often (with its count).
PROBLEM_LOG_PERIOD_S = 5.0
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: CameraInfo: best effort, so it connects to reliable and to best-effort (sensor-data) publishers.
CAMERA_INFO_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
#: Prepared cycles waiting for the predictor at most (then a cycle is skipped and reported).
CYCLE_QUEUE = 4
#: The Fast DDS profile the node starts with unless the user chose one (docs/reliability.md).
FASTDDS_PROFILE = Path(__file__).resolve().parents[2] / "config" / "fastdds_large_messages.xml"


def _track_message_type(type_name: str):
    """The message class of the tracks topic; raises ConfigError when its package is absent."""
    package, _, name = type_name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError) as err:
        raise ConfigError(f"parameter 'inputs.tracked_objects_type' = {type_name!r}: package '{package}' is not "
                          f"installed ({err}); use visualization_msgs/msg/MarkerArray") from None


class PredictorNode(Node):
    """Subscribes to the sensor, tracks and odometry topics and publishes predictions."""

    def __init__(self, **kwargs):
        super().__init__("crossmodal_predictor", **kwargs)
        self.config = declare_node_parameters(self)
        predictor, self.model_name, inputs = load_predictor(self.config.model, self.config.predict)
        if "torch" in sys.modules:  # a learned model: intra-op threads of the executor (cycle.torch_threads)
            sys.modules["torch"].set_num_threads(self.config.cycle.torch_threads)
        set_helper_thread(self.config.cycle.helper_thread)
        self.engine = PredictionEngine(self.config, predictor, inputs)
        self._seen_problems: dict[str, int] = {}
        self._problem_logged_at: dict[str, float] = {}
        self._last_branch: str | None = None
        self._last_diag_ns: int | None = None
        track_type = _track_message_type(self.config.inputs.tracked_objects_type)
        # Intake never waits for the model: the executor thread takes every message and prepares
        # each cycle (health, branch, window) under ``self._lock``; the predictor and publishing
        # run on the cycle worker thread (``_cycle_worker``), in stamp order, one at a time.
        self._lock = threading.Lock()
        self._cycles: queue.Queue = queue.Queue(maxsize=CYCLE_QUEUE)
        self._worker = threading.Thread(target=self._cycle_worker, name="crossmodal_cycle", daemon=True)
        topic = DEFAULT_TOPICS  # fixed names; remapping renames them (resolved: ``sub.topic_name``)
        subs = {
            LIDAR: self.create_subscription(PointCloud2, topic[LIDAR], self._locked(self.engine.on_cloud),
                                            qos_profile_sensor_data),
            CAMERA: self.create_subscription(Image, topic[CAMERA], self._locked(self.engine.on_image),
                                             qos_profile_sensor_data),
            CAMERA_INFO: self.create_subscription(CameraInfo, topic[CAMERA_INFO],
                                                  self._locked(self.engine.on_camera_info), CAMERA_INFO_QOS),
        }
        if self.config.inputs.semantic:
            subs[SEMANTIC] = self.create_subscription(Image, topic[SEMANTIC], self._locked(self.engine.on_semantic),
                                                      qos_profile_sensor_data)
        subs[TRACKS] = self.create_subscription(track_type, topic[TRACKS], self._on_tracks, RELIABLE)
        subs[ODOMETRY] = self.create_subscription(Odometry, topic[ODOMETRY], self._locked(self.engine.on_odometry),
                                                  RELIABLE)
        self.markers_pub = self.create_publisher(MarkerArray, OUTPUT_TOPICS["markers"], RELIABLE)
        self.branch_pub = self.create_publisher(String, OUTPUT_TOPICS["active_branch"], LATCHED)
        self._planner_outputs()
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, RELIABLE)
        if self.config.cycle.trigger == "timer":
            self.create_timer(self.config.cycle.timer_period_s, self._on_timer)
        else:  # no tracks = no cycles: report overdue tracks in /diagnostics anyway
            self.create_timer(self.config.health.tracks_timeout_s / 5.0, self._on_idle_check)
        self.create_timer(1.0, self._log_new_problems)  # problems of inputs that arrive between cycles
        self.add_on_set_parameters_callback(lambda params: on_set_parameters(self, params))
        self._worker.start()
        self.get_logger().info(
            f"predicting with {self.model_name}; tracks from {subs[TRACKS].topic_name} "
            f"({self.config.inputs.tracked_objects_type}), LiDAR {subs[LIDAR].topic_name}, camera "
            f"{subs[CAMERA].topic_name}, odometry {subs[ODOMETRY].topic_name}; markers on "
            f"{self.markers_pub.topic_name}; cycle trigger: {self.config.cycle.trigger}; torch threads "
            f"{self.config.cycle.torch_threads}, helper thread {'on' if self.config.cycle.helper_thread else 'off'}")
        sampling = sampling_settings_text(predictor)
        if sampling:  # the values in effect (a parameter > 0, else the checkpoint's; docs/model.md 33)
            self.get_logger().info(f"sampling: {sampling}")

    def _locked(self, handler):
        def locked(msg) -> None:
            with self._lock:
                handler(msg)
        return locked

    def _enqueue(self, prepared) -> None:
        try:
            self._cycles.put_nowait(prepared)
        except queue.Full:  # the model is this far behind: skip rather than queue without bound
            with self._lock:
                self.engine.record_problem("cycle_skipped", f"cycle at {prepared.stamp_ns / NS_PER_S:.3f} s skipped: "
                                           f"{CYCLE_QUEUE} cycles already wait for the predictor", prepared.stamp_ns)

    def _cycle_worker(self) -> None:
        """Predict and publish the prepared cycles, in order (the executor thread never waits)."""
        while True:
            prepared = self._cycles.get()
            if prepared is None:
                return
            try:
                result = prepared if isinstance(prepared, CycleResult) else self.engine.finish_cycle(prepared, self._lock)
                self._publish(result)
            except Exception as err:  # noqa: BLE001 - the node must outlive any bug in a cycle
                with self._lock:
                    self.engine.record_problem("cycle_error", f"cycle failed: {type(err).__name__}: {err}")

    def stop_worker(self, timeout_s: float = 5.0) -> None:
        """Let the worker finish the cycles already prepared (at most ``timeout_s``) and stop."""
        try:
            self._cycles.put(None, timeout=timeout_s)
        except queue.Full:
            return  # the worker is stuck in a cycle; it is a daemon thread and ends with the process
        self._worker.join(timeout_s)

    def apply_config(self, config) -> None:
        """A runtime parameter change (``ros/params.on_set_parameters``)."""
        with self._lock:
            self.config = config
            self.engine.apply_runtime_config(config)

    def _planner_outputs(self) -> None:
        """PredictedObjects on ``~/predicted_objects`` (``outputs.predicted_objects``; needs
        ``autoware_perception_msgs``) and the camera overlay on ``~/overlay`` (``outputs.overlay``),
        with the JPEG one on ``<the overlay's resolved topic>/compressed`` (so a remapped overlay
        takes its compressed topic along, as image_transport does)."""
        out = self.config.outputs
        self.objects_pub = None
        if out.predicted_objects:
            try:
                from autoware_perception_msgs.msg import PredictedObjects
            except ImportError as err:
                raise ConfigError(f"parameter 'outputs.predicted_objects' = True: package "
                                  f"'autoware_perception_msgs' is not installed ({err}); set it false") from None
            self.objects_pub = self.create_publisher(PredictedObjects, OUTPUT_TOPICS["predicted_objects"], RELIABLE)
        self.overlay_pub = self.overlay_jpeg_pub = None
        self._overlay_pred = None
        self._overlay_drawn_ns: int | None = None
        if out.overlay:
            self.overlay_pub = self.create_publisher(Image, OUTPUT_TOPICS["overlay"], qos_profile_sensor_data)
            if self.config.overlay.compressed:
                self.overlay_jpeg_pub = self.create_publisher(
                    CompressedImage, self.overlay_pub.topic_name.rstrip("/") + "/compressed", qos_profile_sensor_data)
            # its own timer (default callback group): drawn from the last cycle's result, never inside a cycle
            self.create_timer(1.0 / self.config.overlay.rate_hz, self._on_overlay_timer)

    def _publish_planner_outputs(self, pred) -> None:
        if self.overlay_pub is not None:
            self._overlay_pred = pred
        if self.objects_pub is not None:
            with self._lock:  # the buffers are the intake's: look the cycle's tracks up under its lock
                got = cycle_tracks(self.engine.pipeline, pred)
            if got is not None:
                data = build_predicted_objects(pred, got[0], T_out_from_tracks=got[1])
                self.objects_pub.publish(predicted_objects_cdr(data))

    def _on_overlay_timer(self) -> None:
        pred = self._overlay_pred
        if pred is None or pred.stamp_ns == self._overlay_drawn_ns:
            return
        try:
            cfg = self.config.overlay
            with self._lock:  # the buffers are the intake's: fetch under its lock, draw outside it
                inputs = overlay_inputs(self.engine.pipeline, pred)
            self._overlay_drawn_ns = pred.stamp_ns
            if inputs is None:
                return
            stamp_ns, frame_id, pixels = draw_cycle_overlay(inputs, pred, cfg.max_modes, cfg.line_width_px)
            self.overlay_pub.publish(image_msg(stamp_ns, frame_id, pixels))
            if self.overlay_jpeg_pub is not None:
                self.overlay_jpeg_pub.publish(compressed_image_msg(stamp_ns, frame_id,
                                                                   encode_jpeg(pixels, cfg.jpeg_quality)))
        except Exception as err:  # noqa: BLE001 - a drawing bug must not take the node down
            self.engine.record_problem("overlay_error", f"overlay failed: {type(err).__name__}: {err}")

    # ---------------------------------------------------------------- cycles
    def _on_tracks(self, msg) -> None:
        try:
            with self._lock:
                prepared = self.engine.take_tracks(msg)
            if prepared is not None:
                self._enqueue(prepared)
        except Exception as err:  # noqa: BLE001 - the node must outlive any bug in a cycle
            self.engine.record_problem("cycle_error", f"cycle failed: {type(err).__name__}: {err}")
        self._log_new_problems()

    def _on_timer(self) -> None:
        try:
            with self._lock:
                prepared = self.engine.prepare_cycle(self.get_clock().now().nanoseconds)
            self._enqueue(prepared)
        except Exception as err:  # noqa: BLE001
            self.engine.record_problem("cycle_error", f"cycle failed: {type(err).__name__}: {err}")
        self._log_new_problems()

    def _on_idle_check(self) -> None:
        try:
            with self._lock:
                result = self.engine.idle_check()
            if result is not None:
                self._enqueue(result)  # published by the worker, in order with the cycles
        except Exception as err:  # noqa: BLE001
            self.engine.record_problem("cycle_error", f"idle check failed: {type(err).__name__}: {err}")
        self._log_new_problems()

    def _publish(self, result: CycleResult) -> None:
        cfg = self.config.markers
        pred = result.predictions
        if pred is not None:
            strips = line_strips(pred, cfg.max_modes, cfg.height_m)
            labels = text_labels(pred, cfg.height_m) if cfg.text else []
            # CDR bytes built directly (10x faster than rclpy Marker/Point objects + serialisation)
            self.markers_pub.publish(marker_array_cdr(strips, pred.stamp_ns, pred.frame_id, cfg.lifetime_s,
                                                      cfg.line_width_m, labels))
            self._publish_planner_outputs(pred)
        branch = result.decision.branch
        if result.note == "no tracks: status only" and self._last_branch is None:
            pass  # a status-only result before the first cycle has no branch to announce
        elif branch != self._last_branch:
            self.branch_pub.publish(String(data=branch))
            text = f"branch {self._last_branch or '-'} -> {branch}: {result.decision.reason}"
            if self._last_branch is None:
                self.get_logger().info(text)
            else:
                self.get_logger().warning(text)
            self._last_branch = branch
            self._last_diag_ns = None  # report the transition at once
        if self._last_diag_ns is None or result.stamp_ns - self._last_diag_ns >= self.config.cycle.diagnostics_period_s * NS_PER_S \
                or result.stamp_ns < self._last_diag_ns:
            with self._lock:
                statuses = cycle_statuses(result, self.engine.problems, self.engine.cycles, self.engine.overruns,
                                          self.model_name, prefix=self.get_name())
            self.diag_pub.publish(diagnostic_array(statuses, result.stamp_ns, self.get_name()))
            self._last_diag_ns = result.stamp_ns

    def _log_new_problems(self) -> None:
        """One log line per new kind of problem (``[code] text``), then repeats with the count at
        most every ``PROBLEM_LOG_PERIOD_S`` per code (a flood of one kind never hides another)."""
        now = time.monotonic()
        for code, p in list(self.engine.problems.items()):
            seen = self._seen_problems.get(code, 0)
            if p.count == seen:
                continue
            if seen == 0:
                self.get_logger().warning(f"[{code}] {p.text}")
            elif now - self._problem_logged_at.get(code, 0.0) >= PROBLEM_LOG_PERIOD_S:
                self.get_logger().warning(f"[{code}] {p.text} ({p.count} so far)")
            else:
                continue
            self._problem_logged_at[code] = now
            self._seen_problems[code] = p.count


def _one_line(err: BaseException) -> str:
    return (str(err).strip().splitlines() or [""])[0]


def use_shipped_fastdds_profile(env=os.environ) -> str | None:
    """Point Fast DDS at the shipped large-message profile unless the user chose DDS settings:
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` already set, an RMW other than Fast DDS, or
    ``CROSSMODAL_FASTDDS_PROFILE=off``. Must run before ``rclpy.init``. Returns the line to
    log, or None when nothing was changed."""
    rmw = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") or "rmw_fastrtps_cpp"
    if env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or not rmw.startswith("rmw_fastrtps") \
            or env.get("CROSSMODAL_FASTDDS_PROFILE", "").lower() == "off" or not FASTDDS_PROFILE.is_file():
        return None
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)
    return (f"Fast DDS: using the shipped large-message profile {FASTDDS_PROFILE} for this node's participant "
            "(set FASTRTPS_DEFAULT_PROFILES_FILE to use your own, CROSSMODAL_FASTDDS_PROFILE=off for none)")


def main(args=None) -> int:
    """Exit codes: 0 after a clean shutdown, 2 for a configuration or checkpoint error, 1 for
    any other start-up failure; errors are one line, never a traceback."""
    log = rclpy.logging.get_logger("crossmodal_predictor")
    profile_line = use_shipped_fastdds_profile()
    try:
        rclpy.init(args=args)
    except Exception as err:  # noqa: BLE001 - e.g. a missing or unparsable --params-file
        log.fatal(f"error: cannot start ROS: {type(err).__name__}: {_one_line(err)}")
        return 2
    node = None
    code = 0
    try:
        try:
            node = PredictorNode()
        except (ConfigError, PredictorLoadError):
            raise
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception as err:  # noqa: BLE001 - a parameter of the wrong type, an unknown message type
            raise ConfigError(f"{type(err).__name__}: {_one_line(err)}") from None
        if profile_line:
            node.get_logger().info(profile_line)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        frozen, ms = freeze_startup_objects()  # no full GC pass over start-up objects in a cycle
        node.get_logger().debug(f"froze {frozen} start-up objects for the garbage collector ({ms:.0f} ms)")
        executor.spin()
    except (ConfigError, PredictorLoadError) as err:
        log.fatal(f"error: {err}")
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as err:  # noqa: BLE001 - never a traceback dump
        if node is not None and not rclpy.ok():
            pass  # SIGINT shut the context down while the executor was waiting: a clean stop
        else:
            log.fatal(f"error: {type(err).__name__}: {_one_line(err)}")
            code = 1
    finally:
        if node is not None:
            node.stop_worker()
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
