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
from crossmodal_ros.core.health import OK, HealthMonitor, InputState, check_image, cloud_problem
from crossmodal_ros.core.model_inputs import InputsConfig
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.predictor import CONSTANT_VELOCITY, ConstantVelocityPredictor, Predictor
from crossmodal_ros.core.readers import (
    TRACK_READERS,
    MessageError,
    header_stamp_ns,
    read_camera_info,
    read_image,
    read_odometry,
    read_pointcloud2,
    quaternion_is_normalised,
)
from crossmodal_ros.core.types import Predictions
from crossmodal_ros.core.windows import InputPipeline

logger = logging.getLogger(__name__)

LIDAR, CAMERA, CAMERA_INFO, SEMANTIC, TRACKS, ODOMETRY = (
    "lidar", "camera", "camera_info", "semantic", "tracks", "odometry")
NS = 1_000_000_000
#: Messages held while a jump of the stamps waits for confirmation (``StampGate``).
MAX_HELD_MESSAGES = 32


class StampGate:
    """Plausibility of header stamps against ``ref_ns``, the newest stamp accepted from any input.

    A stamp of zero is rejected. A stamp more than ``far_past_s`` behind or ``far_future_s``
    ahead of ``ref_ns`` is *held*: it is a lone bad stamp unless a message from another input
    agrees with it (within the same tolerances), which confirms that the clock jumped (a bag
    loop, ``/clock`` going backwards, a restart after a long pause). A held message is
    dismissed as a bad stamp when its own input goes on with plausible stamps (other inputs
    do not dismiss it: DDS does not order messages across topics, so at a bag loop the old
    epoch's last messages can arrive after the new epoch's first). After a confirmed jump,
    stamps near the previous epoch are stragglers and dropped quietly (``stragglers``).
    ``check`` returns ``"accept"``, ``"zero"``, ``"hold"``, ``"straggler"`` or ``"jump"``
    (confirmed: the caller resets and re-dispatches ``take_held()``). Dismissed messages are
    handed out once by ``take_dismissed()`` so the caller can report them.
    """

    def __init__(self, far_past_s: float, far_future_s: float):
        self.far_past_ns, self.far_future_ns = int(far_past_s * NS), int(far_future_s * NS)
        self.ref_ns: int | None = None
        self.previous_ref_ns: int | None = None
        self.stragglers = 0
        self._held: list[tuple[str, int, object, object]] = []  # (input, stamp, handler, msg)
        self._dismissed: list[tuple[str, int]] = []

    def _near(self, stamp_ns: int, ref_ns: int) -> bool:
        return ref_ns - self.far_past_ns <= stamp_ns <= ref_ns + self.far_future_ns

    def check(self, name: str, stamp_ns: int, handler=None, msg=None) -> str:
        if stamp_ns == 0:
            return "zero"
        if self.ref_ns is None or self._near(stamp_ns, self.ref_ns):
            self._dismiss(name)
            self.ref_ns = stamp_ns if self.ref_ns is None else max(self.ref_ns, stamp_ns)
            return "accept"
        if self.previous_ref_ns is not None and self._near(stamp_ns, self.previous_ref_ns):
            self.stragglers += 1
            return "straggler"
        if self._held and self._near(stamp_ns, self._held[0][1]):
            if any(h[0] != name for h in self._held):
                return "jump"
        else:
            self._dismiss()
        self._held.append((name, stamp_ns, handler, msg))
        if len(self._held) > MAX_HELD_MESSAGES:
            self._dismissed.append(self._held.pop(0)[:2])
        return "hold"

    def _dismiss(self, name: str | None = None) -> None:
        """Dismiss the held messages (of input ``name`` only, when given)."""
        keep = []
        for h in self._held:
            if name is not None and h[0] != name:
                keep.append(h)
            else:
                self._dismissed.append(h[:2])
        self._held = keep

    def take_held(self) -> list[tuple[str, int, object, object]]:
        held, self._held = self._held, []
        return held

    def take_dismissed(self) -> list[tuple[str, int]]:
        out, self._dismissed = self._dismissed, []
        return out

    def restart(self, ref_ns: int | None) -> None:
        """A new epoch at ``ref_ns`` (the clock jumped); the old one's stragglers are dropped."""
        if self.ref_ns is not None and ref_ns is not None and not self._near(ref_ns, self.ref_ns):
            self.previous_ref_ns = self.ref_ns
        self.ref_ns = ref_ns
        self._held.clear()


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
        b = self.pipeline.buffers
        self.gate = StampGate(far_past_s=b.horizon_s, far_future_s=b.horizon_s)
        self._last_cycle_ns: int | None = None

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

    # -------------------------------------------------------------- inputs
    def on_cloud(self, msg) -> None:
        stamp = header_stamp_ns(msg)
        if stamp is not None and not self._admit(LIDAR, stamp, self.on_cloud, msg):
            return
        try:
            cloud = read_pointcloud2(msg)
            problem = cloud_problem(cloud, self.config.health.min_points, self.config.health.max_nonfinite_fraction)
            if problem:
                raise MessageError(*problem)
        except Exception as err:  # noqa: BLE001 - never let bad input escape a callback
            self._reject(LIDAR, err, stamp)
            return
        if self._late(LIDAR, cloud.stamp_ns):
            self.pipeline.add_cloud(cloud)
            return
        self.health.message_ok(LIDAR, cloud.stamp_ns)
        if self.health.is_ok(LIDAR):
            self.pipeline.add_cloud(cloud)

    def on_image(self, msg) -> None:
        stamp = header_stamp_ns(msg)
        if stamp is not None and not self._admit(CAMERA, stamp, self.on_image, msg):
            return
        try:
            image = read_image(msg)
            reason = check_image(image, self.pipeline.camera_info)
            if reason:
                raise MessageError("image_size_mismatch", reason)
        except Exception as err:  # noqa: BLE001
            self._reject(CAMERA, err, stamp)
            return
        if self._late(CAMERA, image.stamp_ns):
            self.pipeline.add_image(image)
            return
        self.health.message_ok(CAMERA, image.stamp_ns)
        if self.health.is_ok(CAMERA):
            self.pipeline.add_image(image)

    def on_semantic(self, msg) -> None:
        if SEMANTIC not in self.health.inputs:
            return
        stamp = header_stamp_ns(msg)
        if stamp is not None and not self._admit(SEMANTIC, stamp, self.on_semantic, msg):
            return
        try:
            labels = read_image(msg, expect_mono=True)
        except Exception as err:  # noqa: BLE001
            self._reject(SEMANTIC, err, stamp)
            return
        if self._late(SEMANTIC, labels.stamp_ns):
            self.pipeline.add_labels(labels)
            return
        self.health.message_ok(SEMANTIC, labels.stamp_ns)
        if self.health.is_ok(SEMANTIC):
            self.pipeline.add_labels(labels)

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

    def on_odometry(self, msg) -> None:
        stamp = header_stamp_ns(msg)
        if stamp is not None and not self._admit(ODOMETRY, stamp, self.on_odometry, msg):
            return
        try:
            pose = read_odometry(msg)
        except Exception as err:  # noqa: BLE001
            self._reject(ODOMETRY, err, stamp)
            return
        try:
            if not quaternion_is_normalised(msg.pose.pose.orientation):
                self.record_problem("odometry_quaternion_not_normalised",
                                    "odometry: orientation quaternion is not normalised (normalised and used)", pose.stamp_ns)
        except Exception:  # noqa: BLE001 - read_odometry accepted it; the check is advisory
            pass
        if self._late(ODOMETRY, pose.stamp_ns):
            self.pipeline.add_odometry(pose)
            return
        jump = self.pipeline.odometry_jump(pose)
        if jump:
            self.pipeline.reset(jump)
            self.record_problem("odometry_teleport", f"odometry: {jump} (teleport): input buffers reset, "
                                "agent histories restart", pose.stamp_ns)
        if self.pipeline.add_odometry(pose):
            self._after_clock_jump(pose.stamp_ns)
        self.health.message_ok(ODOMETRY, pose.stamp_ns)

    def on_tracks(self, msg) -> CycleResult | None:
        """Buffer tracks; in ``tracks`` trigger mode run one cycle at their stamp."""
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
        if self.config.cycle.trigger == "tracks":
            return self.cycle(tracks.stamp_ns)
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
        self.selector = BranchSelector(self.config.branch.hysteresis_s)
        self._last_cycle_ns = None

    def idle_check(self) -> CycleResult | None:
        """In ``tracks`` trigger mode no tracks means no cycles; call this periodically (the node
        does, every ``health.tracks_timeout_s`` / 5) to get a status-only result at the newest input
        stamp when the tracks are overdue, so ``/diagnostics`` reports them (ERROR). None when
        the tracks are on time, no input has arrived yet, or in ``timer`` mode."""
        if self.config.cycle.trigger != "tracks" or self.gate.ref_ns is None:
            return None
        now = self.gate.ref_ns
        last = self.health.inputs[TRACKS].last_stamp_ns
        if last is not None and (now - last) / NS <= self.config.health.tracks_timeout_s:
            return None
        t0 = time.perf_counter()
        health = self.health.evaluate(now)
        reason = f"tracks {health[TRACKS].state}: {health[TRACKS].reason}: no predictions"
        decision = BranchDecision(self.selector.branch, reason, False)
        return CycleResult(now, None, decision, health, "none", (time.perf_counter() - t0) * 1e3,
                           note="no tracks: status only")

    # -------------------------------------------------------------- cycle
    def cycle(self, now_ns: int) -> CycleResult:
        """Judge health, pick the branch, assemble the window at ``now_ns`` and predict."""
        t0 = time.perf_counter()
        back_ns = int(self.pipeline.buffers.clock_jump_back_s * NS)
        if self._last_cycle_ns is not None and now_ns < self._last_cycle_ns - back_ns:
            # the cycle clock went back (timer mode, /clock of a looping bag): start over at it
            self.pipeline.reset("cycle clock went back")
            self._after_clock_jump(now_ns)
            self.gate.restart(now_ns)
        self._last_cycle_ns = now_ns if self._last_cycle_ns is None else max(self._last_cycle_ns, now_ns)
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
        budget_ms = 1e3 * self.config.cycle.timer_period_s
        if latency > budget_ms:
            self.overruns += 1
            stages = ", ".join(f"{k} {v:.1f}" for k, v in stage.items())
            self.record_problem("cycle_overrun", f"cycle {self.cycles} on branch {decision.branch} took {latency:.1f} ms "
                                f"(> {budget_ms:.0f} ms); stages in ms: {stages}", now_ns)
        return CycleResult(now_ns, predictions, decision, health, predictions.backend, latency, stage,
                           num_agents=predictions.num_agents, note=note)


def health_summary(health: dict[str, InputState]) -> dict[str, str]:
    """{input: 'STATE: reason'} for logs and summaries."""
    return {name: (s.state if not s.reason else f"{s.state}: {s.reason}") for name, s in health.items()}

