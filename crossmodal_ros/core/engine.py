"""The node's runtime without ROS: messages in, one cycle per tracks message, results out.

``PredictionEngine`` is shared by the live node (``ros/node.py``) and the offline bag tools
(``offline/bag_run.py``), so both read, buffer, judge health, select the branch and predict
identically. Message objects may be rclpy messages or ``rosbags`` objects (attribute access).
No handler raises: bad input is recorded as a ``Problem`` and in the input's health.

The stamped sensor inputs (LiDAR, camera, semantic labels, odometry) share one intake path,
``_on_sensor``, driven by the ``SensorIntake`` table: stamp gate, read, check, frame check,
lateness, health, buffer. A cycle is ``prepare_cycle`` (health, branch, window: fast, touches
the buffers) then ``finish_cycle`` (the predictor: slow, touches nothing the intake writes), so
a node can run the predictor outside the lock its sensor callbacks take.
"""

from __future__ import annotations

import copy
import logging
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field

from crossmodal_ros.core.branch import BRANCH_MOTION_ONLY, BranchDecision, BranchSelector
from crossmodal_ros.core.camera import camera_extrinsics
from crossmodal_ros.core.geometry import se3_from_xyz_rpy
from crossmodal_ros.core.health import (
    USABLE,
    HealthMonitor,
    InputState,
    check_image,
    cloud_problem,
)
from crossmodal_ros.core.input_kinds import (
    CAMERA,
    CAMERA_INFO,
    LIDAR,
    ODOMETRY,
    SEMANTIC,
    TRACKS,
)
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.predictor import (
    CONSTANT_VELOCITY,
    ConstantVelocityPredictor,
    Predictor,
)
from crossmodal_ros.core.readers import (
    TRACK_READERS,
    MessageError,
    header_stamp_ns,
    quaternion_is_normalised,
    read_camera_info,
    read_image,
    read_odometry,
    read_pointcloud2,
)
from crossmodal_ros.core.stamp_gate import MAX_HELD_MESSAGES, StampGate
from crossmodal_ros.core.stamps import NS_PER_S as NS
from crossmodal_ros.core.types import Predictions
from crossmodal_ros.core.windows import InputPipeline, Window

logger = logging.getLogger(__name__)

__all__ = ["CAMERA", "CAMERA_INFO", "LIDAR", "MAX_HELD_MESSAGES", "ODOMETRY", "SEMANTIC", "TRACKS", "CycleResult",
           "PredictionEngine", "Problem", "StampGate"]


@dataclass
class Problem:
    """One kind of bad input or failure, counted; ``text`` is the latest occurrence."""

    code: str
    text: str
    count: int = 0
    last_stamp_ns: int | None = None
    #: Stream time of the latest occurrence: the newest stamp accepted from any input then.
    seen_ns: int | None = None


@dataclass(frozen=True)
class SensorIntake:
    """One stamped sensor input: ``read(msg)`` -> item with ``stamp_ns`` (raises ``MessageError``),
    ``check(item)`` -> (code, reason) when unusable, ``store(item)`` buffers it; ``frame_id`` the
    configured frame (empty: not checked); ``advise(msg, item)`` records advisory problems."""

    name: str
    read: Callable
    store: Callable
    check: Callable | None = None
    frame_id: str = ""
    advise: Callable | None = None


@dataclass
class PreparedCycle:
    """The fast half of a cycle (``prepare_cycle``): what ``finish_cycle`` predicts from."""

    stamp_ns: int
    decision: BranchDecision
    health: dict[str, InputState]
    window: Window | None
    stage_ms: dict[str, float]
    t0_s: float
    prepared_s: float = 0.0  # clock when prepare_cycle ended (a worker may start the rest later)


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
    """Buffers, health, branch selection and the predictor, driven by message callbacks.

    ``clock`` (seconds, monotonic; default ``time.perf_counter``) times the cycles for the
    latency report and the overrun budget (``cycle.timer_period_s``); tests inject their own.
    ``cpu_clock`` (default ``time.thread_time``) gives the predictor's CPU time, stage
    ``predict_cpu``: an overrun whose predictor CPU time is far below its wall time was spent
    waiting for a core (measured: docs/reliability.md), not computing."""

    def __init__(self, config: NodeConfig, predictor: Predictor | None = None, inputs: InputsConfig | None = None,
                 clock: Callable[[], float] = time.perf_counter, cpu_clock: Callable[[], float] = time.thread_time):
        self.config = config
        self.clock = clock
        self.cpu_clock = cpu_clock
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
        self.health = HealthMonitor(self._timeouts(config), startup_grace_s=h.startup_grace_s,
                                    stats_window_s=h.stats_window_s,
                                    degraded_timeouts_s=self._degraded_timeouts(config))
        self.selector = self._new_selector()
        self.problems: dict[str, Problem] = {}
        self.read_tracks = TRACK_READERS[config.inputs.tracked_objects_type]
        self.cycles = 0
        self.overruns = 0
        b = self.pipeline.buffers
        self.gate = StampGate(far_past_s=b.horizon_s, far_future_s=b.horizon_s)
        self._last_cycle_ns: int | None = None
        self._waiting_for_tracks_since_ns: int | None = None
        self._frames_reported: set[tuple[str, str]] = set()
        p, hc = self.pipeline, config.health
        self.intake: dict[str, SensorIntake] = {
            LIDAR: SensorIntake(LIDAR, read_pointcloud2, p.add_cloud, frame_id=ex.lidar_frame_id,
                                check=lambda c: cloud_problem(c, hc.min_points, hc.max_nonfinite_fraction)),
            CAMERA: SensorIntake(CAMERA, read_image, p.add_image, frame_id=ex.camera_frame_id,
                                 check=self._image_problem),
            SEMANTIC: SensorIntake(SEMANTIC, lambda m: read_image(m, expect_mono=True), p.add_labels,
                                   frame_id=ex.camera_frame_id),
            ODOMETRY: SensorIntake(ODOMETRY, read_odometry, self._store_odometry, advise=self._advise_odometry),
        }

    @staticmethod
    def _timeouts(config: NodeConfig) -> dict[str, float]:
        h = config.health
        timeouts = {LIDAR: h.lidar_timeout_s, CAMERA: h.camera_timeout_s, CAMERA_INFO: 1e9,
                    TRACKS: h.tracks_timeout_s, ODOMETRY: h.odometry_timeout_s}
        if config.inputs.semantic:
            timeouts[SEMANTIC] = h.semantic_timeout_s
        return timeouts

    @staticmethod
    def _degraded_timeouts(config: NodeConfig) -> dict[str, float]:
        """Inputs whose STALE timeout is longer while they lose messages (``HealthMonitor``)."""
        return {LIDAR: config.health.lidar_degraded_timeout_s}

    def _new_selector(self, initial: str = BRANCH_MOTION_ONLY) -> BranchSelector:
        return BranchSelector(self.config.branch.hysteresis_s, initial=initial, min_dwell_s=self.config.branch.min_dwell_s)

    def apply_runtime_config(self, config: NodeConfig) -> None:
        """Take the parameters that may change at run time (``RUNTIME_PARAMETERS``: timeouts,
        start-up grace, hysteresis, dwell, markers, diagnostics period) from ``config``."""
        self.config = config
        self.health.set_timeouts(self._timeouts(config), config.health.startup_grace_s,
                                 self._degraded_timeouts(config))
        self.selector.hysteresis_ns = int(config.branch.hysteresis_s * NS)
        self.selector.min_dwell_ns = int(config.branch.min_dwell_s * NS)

    # -------------------------------------------------------------- problems
    def record_problem(self, code: str, text: str, stamp_ns: int | None = None) -> None:
        """Count a problem of kind ``code`` (the node logs new kinds once, repeats throttled)."""
        p = self.problems.setdefault(code, Problem(code, text))
        p.text, p.count, p.last_stamp_ns = text, p.count + 1, stamp_ns
        # when it was seen in stream time: the newest accepted stamp (a far-past stamp is not "when")
        p.seen_ns = self.gate.ref_ns if self.gate.ref_ns is not None else stamp_ns

    def _reject(self, name: str, err: Exception, stamp_ns: int | None) -> None:
        code = getattr(err, "code", f"{name}_unexpected_error")
        text = f"{name}: {err}" if isinstance(err, MessageError) else f"{name}: unexpected {type(err).__name__}: {err}"
        self.record_problem(code, text, stamp_ns)
        self.health.message_invalid(name, stamp_ns, str(err))

    def _admit(self, name: str, stamp_ns: int, handler, msg) -> bool:
        """Pass ``stamp_ns`` through the ``StampGate``; False when the message must not be used now."""
        verdict = self.gate.check(name, stamp_ns, handler, msg)
        for held_name, held_stamp in self.gate.take_dismissed():
            where = "future" if self.gate.ref_ns is not None and held_stamp > self.gate.ref_ns else "past"
            self.record_problem(f"{held_name}_stamp_far_{where}",
                                f"{held_name}: stamp {held_stamp / NS:.3f} s is more than {self.gate.far_future_ns / NS:.1f} s "
                                f"from the other inputs' ({(self.gate.ref_ns or 0) / NS:.3f} s): message ignored", held_stamp)
        if verdict == "accept":
            return True
        if verdict == "zero":
            self.record_problem(f"{name}_stamp_zero", f"{name}: header stamp is zero: message ignored")
            return False
        if verdict in ("hold", "straggler"):
            return False
        held = self.gate.take_held()  # "jump": the clock really moved
        back = self.gate.ref_ns is not None and stamp_ns < self.gate.ref_ns
        self.pipeline.reset(f"{name} stamps jumped {'back' if back else 'forward'}")
        self._after_clock_jump(stamp_ns, back)
        self.gate.restart(max([stamp_ns] + [h[1] for h in held]))
        for _, _, held_handler, held_msg in held:
            held_handler(held_msg)
        return True

    def _late(self, name: str, stamp_ns: int) -> bool:
        """True (and counted) when ``stamp_ns`` is older than the input's newest message by less
        than ``clock_jump_back_s``: the message is still buffered (in stamp order) but does not
        change the input's health."""
        s = self.health.inputs[name]
        back_ns = int(self.pipeline.buffers.clock_jump_back_s * NS)
        if s.last_stamp_ns is None or not s.last_stamp_ns - back_ns <= stamp_ns < s.last_stamp_ns:
            return False  # in order, or so far back that it is a clock jump (or invalid), not lateness
        s.received += 1
        self.record_problem(f"{name}_out_of_order", f"{name}: message {(s.last_stamp_ns - stamp_ns) / 1e6:.1f} ms older "
                            "than the previous one (out of order): buffered in stamp order", stamp_ns)
        return True

    def _check_frame(self, intake: SensorIntake, item) -> None:
        """Report once per frame a message whose frame_id is not the one the extrinsics describe."""
        frame = getattr(item, "frame_id", None)
        if not intake.frame_id or frame is None or frame == intake.frame_id:
            return
        if (intake.name, frame) in self._frames_reported:
            return
        self._frames_reported.add((intake.name, frame))
        self.record_problem(f"{intake.name}_frame_mismatch",
                            f"{intake.name}: frame_id '{frame}' is not '{intake.frame_id}', the frame the configured "
                            "extrinsics describe: used with those extrinsics (reported once per frame)", item.stamp_ns)

    # -------------------------------------------------------------- inputs
    def _on_sensor(self, name: str, msg) -> None:
        """The one intake path of the stamped sensor inputs (see ``SensorIntake``)."""
        intake = self.intake[name]
        if name not in self.health.inputs:
            return  # an optional input that is not configured
        stamp = header_stamp_ns(msg)
        if stamp is not None and not self._admit(name, stamp, self._handlers[name], msg):
            return
        try:
            item = intake.read(msg)
            problem = intake.check(item) if intake.check is not None else None
            if problem:
                raise MessageError(*problem)
        except Exception as err:  # noqa: BLE001 - never let bad input escape a callback
            self._reject(name, err, stamp)
            return
        if intake.advise is not None:
            intake.advise(msg, item)
        self._check_frame(intake, item)
        if self._late(name, item.stamp_ns):
            intake.store(item)
            return
        if name == ODOMETRY:
            intake.store(item)  # odometry is always buffered (its teleport check resets the buffers)
            self.health.message_ok(name, item.stamp_ns)
            return
        self.health.message_ok(name, item.stamp_ns)
        if self.health.is_ok(name):
            intake.store(item)

    def on_cloud(self, msg) -> None:
        self._on_sensor(LIDAR, msg)

    def on_image(self, msg) -> None:
        self._on_sensor(CAMERA, msg)

    def on_semantic(self, msg) -> None:
        self._on_sensor(SEMANTIC, msg)

    def on_odometry(self, msg) -> None:
        self._on_sensor(ODOMETRY, msg)

    @property
    def _handlers(self) -> dict[str, Callable]:
        """Handlers the stamp gate re-dispatches held messages to."""
        return {LIDAR: self.on_cloud, CAMERA: self.on_image, SEMANTIC: self.on_semantic, ODOMETRY: self.on_odometry,
                TRACKS: self.on_tracks}

    def _image_problem(self, image) -> tuple[str, str] | None:
        reason = check_image(image, self.pipeline.camera_info)
        return ("image_size_mismatch", reason) if reason else None

    def _advise_odometry(self, msg, pose) -> None:
        try:
            if not quaternion_is_normalised(msg.pose.pose.orientation):
                self.record_problem("odometry_quaternion_not_normalised",
                                    "odometry: orientation quaternion is not normalised (normalised and used)", pose.stamp_ns)
        except Exception:  # noqa: BLE001, S110 - read_odometry accepted it; the check is advisory
            pass

    def _store_odometry(self, pose) -> None:
        s = self.health.inputs[ODOMETRY]
        if s.last_stamp_ns is not None and pose.stamp_ns < s.last_stamp_ns:
            self.pipeline.add_odometry(pose)  # late: history only
            return
        jump = self.pipeline.odometry_jump(pose)
        if jump:
            self.pipeline.reset(jump)
            self.record_problem("odometry_teleport", f"odometry: {jump} (teleport): input buffers reset, "
                                "agent histories restart", pose.stamp_ns)
        if self.pipeline.add_odometry(pose):
            self._after_clock_jump(pose.stamp_ns)

    def on_camera_info(self, msg) -> None:
        """CameraInfo is not stamp-gated (static publishers often stamp it zero). A bad one
        never replaces the last good one; until a good one arrives the ``rgb`` branch is off."""
        stamp = header_stamp_ns(msg)
        try:
            info = read_camera_info(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(CAMERA_INFO, err, stamp)
            return
        s = self.health.inputs[CAMERA_INFO]
        # a zero-stamped (static) CameraInfo counts as received now, never as going backwards
        self.health.message_ok(CAMERA_INFO, max(stamp or self.gate.ref_ns or 0, s.last_stamp_ns or 0))
        self.pipeline.add_camera_info(info)

    def on_tracks(self, msg) -> CycleResult | None:
        """Buffer tracks; in ``tracks`` trigger mode run one cycle at their stamp."""
        prepared = self.take_tracks(msg)
        if prepared is None:
            return None
        prepared.prepared_s = 0.0  # run at once: nothing queued
        return self.finish_cycle(prepared)

    def take_tracks(self, msg) -> PreparedCycle | None:
        """Buffer tracks; in ``tracks`` trigger mode return the prepared cycle at their stamp
        (``finish_cycle`` predicts it)."""
        stamp = header_stamp_ns(msg)
        try:
            tracks, dropped = self.read_tracks(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(TRACKS, err, stamp)
            return None
        if tracks.stamp_ns == 0 and tracks.num_objects == 0:
            return None  # an empty MarkerArray carries no stamp; nothing to predict
        if not self._admit(TRACKS, tracks.stamp_ns, self.on_tracks, msg):
            return None
        self._report_tracks(tracks, dropped)
        if self._late(TRACKS, tracks.stamp_ns):
            self.pipeline.add_tracks(tracks)  # history only: no cycle for an old stamp
            return None
        changed = self.pipeline.class_changes(tracks)
        if changed:
            self.record_problem("tracks_class_changed", f"tracks: {changed} id(s) reused for a different class: "
                                "their history restarts", tracks.stamp_ns)
        if self.pipeline.add_tracks(tracks):
            self._after_clock_jump(tracks.stamp_ns)
        self.health.message_ok(TRACKS, tracks.stamp_ns)
        self.health.start(tracks.stamp_ns)  # the start-up grace runs from the first tracks
        if self.config.cycle.trigger == "tracks":
            return self.prepare_cycle(tracks.stamp_ns)
        return None

    def _report_tracks(self, tracks, dropped) -> None:
        """Problems for what the tracks reader dropped or found odd, and for an unknown frame."""
        texts = {
            "tracks_nonfinite_pose": "object(s) with NaN/Inf pose, box or zero quaternion dropped",
            "tracks_duplicate_id": "duplicate id(s) in one message dropped (first kept)",
            "tracks_foreign_frame": "object(s) in another frame than the message's first dropped",
            "tracks_too_many": "object(s) beyond the per-message limit dropped",
            "tracks_quaternion_not_normalised": "object(s) with a non-normalised quaternion (normalised and used)",
            "tracks_unknown_class": "object(s) of unknown class (predicted as 'unknown')",
        }
        for code, n in getattr(dropped, "details", {}).items():
            extra = f": {sorted(dropped.unknown_classes)[:5]}" if code == "tracks_unknown_class" else ""
            self.record_problem(code, f"tracks: {n} {texts.get(code, code)}{extra}", tracks.stamp_ns)
        if dropped and not getattr(dropped, "details", None):
            self.record_problem("tracks_dropped_objects", f"tracks: dropped {dropped} object(s)", tracks.stamp_ns)
        odom = self.pipeline.odometry.latest()
        if odom is not None and tracks.frame_id not in (odom.frame_id, odom.child_frame_id):
            self.record_problem("tracks_unknown_frame", f"tracks: frame '{tracks.frame_id}' is neither the odometry "
                                f"frame '{odom.frame_id}' nor '{odom.child_frame_id}': taken as '{odom.frame_id}'",
                                tracks.stamp_ns)

    def _after_clock_jump(self, now_ns: int, back: bool = True) -> None:
        """Time jumped (bag loop, /clock back, long pause): buffers were cleared; restart health and branch clocks."""
        if back:
            self.record_problem("clock_jump_back", "input stamps went backwards: buffers reset", now_ns)
        else:
            self.record_problem("clock_jump_forward", "input stamps jumped forward: buffers reset", now_ns)
        self.health.reset()
        # the branch clocks restart, the branch itself carries over: a loop or a pause is not a
        # fault, and the first cycles of the new pass (inputs STARTING) keep it
        self.selector = self._new_selector(initial=self.selector.branch)
        self._last_cycle_ns = None
        self._waiting_for_tracks_since_ns = None

    def idle_check(self) -> CycleResult | None:
        """In ``tracks`` trigger mode no tracks means no cycles; call this periodically (the node
        does, every ``health.tracks_timeout_s`` / 5) to get a status-only result at the newest input
        stamp when the tracks are overdue, so ``/diagnostics`` reports them (ERROR). None when
        the tracks are on time, no input has arrived yet, or in ``timer`` mode. Before the first
        tracks message (at start-up, after a reset) they are overdue only once the other inputs
        have been arriving for ``health.tracks_timeout_s``: sensors that start a little before the
        tracker are not a fault (a status-only result there once made the first branch status
        of a run report backend ``none``)."""
        if self.config.cycle.trigger != "tracks" or self.gate.ref_ns is None:
            return None
        now = self.gate.ref_ns
        last = self.health.inputs[TRACKS].last_stamp_ns
        if last is None:
            if self._waiting_for_tracks_since_ns is None:
                self._waiting_for_tracks_since_ns = now
            last = self._waiting_for_tracks_since_ns
        if (now - last) / NS <= self.config.health.tracks_timeout_s:
            return None
        t0 = self.clock()
        health = self._snapshot(self.health.evaluate(now))
        reason = f"tracks {health[TRACKS].state}: {health[TRACKS].reason}: no predictions"
        decision = BranchDecision(self.selector.branch, reason, False)
        return CycleResult(now, None, decision, health, "none", (self.clock() - t0) * 1e3,
                           note="no tracks: status only")

    @staticmethod
    def _snapshot(health: dict[str, InputState]) -> dict[str, InputState]:
        """Copies of the input states (the intake may go on while a result is being published)."""
        return {name: copy.copy(s) for name, s in health.items()}

    # -------------------------------------------------------------- cycle
    def cycle(self, now_ns: int) -> CycleResult:
        """Judge health, pick the branch, assemble the window at ``now_ns`` and predict."""
        prepared = self.prepare_cycle(now_ns)
        prepared.prepared_s = 0.0  # run at once: nothing queued
        return self.finish_cycle(prepared)

    def prepare_cycle(self, now_ns: int) -> PreparedCycle:
        """Health, branch and the window at ``now_ns``: the part of a cycle that reads the buffers."""
        t0 = self.clock()
        back_ns = int(self.pipeline.buffers.clock_jump_back_s * NS)
        if self._last_cycle_ns is not None and now_ns < self._last_cycle_ns - back_ns:
            # the cycle clock went back (timer mode, /clock of a looping bag): start over at it
            self.pipeline.reset("cycle clock went back")
            self._after_clock_jump(now_ns)
            self.gate.restart(now_ns)
        self._last_cycle_ns = now_ns if self._last_cycle_ns is None else max(self._last_cycle_ns, now_ns)
        health = self._snapshot(self.health.evaluate(now_ns))
        lidar_ok = health[LIDAR].state in USABLE
        camera_ok = health[CAMERA].state in USABLE and self.pipeline.camera_info is not None
        rgb_on = self.config.branch.rgb
        reasons = []
        if not lidar_ok:
            reasons.append(f"lidar {health[LIDAR].state}: {health[LIDAR].reason}")
        if not lidar_ok and not rgb_on:
            reasons.append("rgb branch off (branch.rgb false)")
        elif not lidar_ok and not camera_ok:
            cam_reason = health[CAMERA].reason or "no CameraInfo yet"
            reasons.append(f"camera {health[CAMERA].state}: {cam_reason}")
        camera_ok = camera_ok and rgb_on
        decision = self.selector.update(now_ns, lidar_ok, camera_ok, "; ".join(reasons))
        t_window = self.clock()
        window = self.pipeline.window(now_ns)
        stage = {"window": (self.clock() - t_window) * 1e3}
        self.cycles += 1
        return PreparedCycle(now_ns, decision, health, window, stage, t0, self.clock())

    def finish_cycle(self, prepared: PreparedCycle, lock=None) -> CycleResult:
        """Predict the prepared window. The predictor runs outside ``lock`` (the lock the
        intake callbacks take, if any); the bookkeeping (problems, overruns) inside it."""
        p = prepared
        t_start = self.clock()
        # time spent waiting for a worker is reported as stage "queued", not as cycle time
        queued_s = max(0.0, t_start - p.prepared_s) if p.prepared_s else 0.0
        if p.window is None:
            return CycleResult(p.stamp_ns, None, p.decision, p.health, "none",
                               (t_start - p.t0_s - queued_s) * 1e3, p.stage_ms,
                               note="no tracks within tolerance of the cycle stamp")
        note, error = "", None
        cpu0 = self.cpu_clock()
        try:
            predictions = self.predictor.step(p.window, p.decision.branch)
        except Exception as err:  # noqa: BLE001 - a failing model must not silence the node
            error = err
            predictions = self.fallback.step(p.window, p.decision.branch)
            predictions.backend = f"{CONSTANT_VELOCITY} (fallback after error)"
            note = "predictor error"
        stage = {**p.stage_ms, **predictions.stage_ms, "predict_cpu": (self.cpu_clock() - cpu0) * 1e3}
        if queued_s > 0.0005:
            stage["queued"] = queued_s * 1e3
        latency = (self.clock() - p.t0_s - queued_s) * 1e3
        budget_ms = 1e3 * self.config.cycle.timer_period_s
        with lock if lock is not None else nullcontext():
            if error is not None:
                self.record_problem("predictor_error", f"predictor failed on branch {p.decision.branch}: "
                                    f"{type(error).__name__}: {error}; served by constant velocity", p.stamp_ns)
            if latency > budget_ms:
                self.overruns += 1
                stages = ", ".join(f"{k} {v:.1f}" for k, v in stage.items())
                self.record_problem("cycle_overrun", f"cycle {self.cycles} on branch {p.decision.branch} took "
                                    f"{latency:.1f} ms (> {budget_ms:.0f} ms); stages in ms: {stages}", p.stamp_ns)
        return CycleResult(p.stamp_ns, predictions, p.decision, p.health, predictions.backend, latency, stage,
                           num_agents=predictions.num_agents, note=note)
