"""Plain data types shared by the core, the ROS shell, the simulator and the offline tools.

Conventions (DESIGN §4):
- Time is integer nanoseconds from message header stamps (``stamp_ns``); never the wall clock.
- Frames follow REP 103 (x forward, y left, z up). ``odom`` is the odometry (world) frame,
  ``base_link`` the ego frame (origin on the ground under the rear axle), ``lidar`` the LiDAR
  frame, ``camera_front_optical`` the camera optical frame (z forward, x right, y down).
- Arrays carry their units and frame in the field name or docstring.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Agent classes known to the project. ``ns`` of a MarkerArray-as-tracks marker is one of these.
AGENT_CLASSES: tuple[str, ...] = ("car", "truck", "bus", "pedestrian", "cyclist", "unknown")
CLASS_ID: dict[str, int] = {name: i for i, name in enumerate(AGENT_CLASSES)}

#: Cityscapes train ids used by the semantic label images (mono8). 255 = unlabelled.
CITYSCAPES_TRAIN_IDS: dict[str, int] = {
    "road": 0, "sidewalk": 1, "building": 2, "wall": 3, "fence": 4, "pole": 5,
    "traffic_light": 6, "traffic_sign": 7, "vegetation": 8, "terrain": 9, "sky": 10,
    "person": 11, "rider": 12, "car": 13, "truck": 14, "bus": 15, "train": 16,
    "motorcycle": 17, "bicycle": 18,
}
UNLABELLED_ID = 255
#: Stationary background labels kept in the static map S (paper §3.1: "we only leave the
#: background structures such as road, sidewalk, vegetation").
STATIC_LABELS: tuple[str, ...] = (
    "road", "sidewalk", "building", "wall", "fence", "pole", "vegetation", "terrain",
)

#: Branch names published on ``~/active_branch``.
BRANCH_LIDAR = "lidar"
BRANCH_RGB = "rgb"
BRANCH_MOTION_ONLY = "motion_only"
BRANCHES: tuple[str, ...] = (BRANCH_LIDAR, BRANCH_RGB, BRANCH_MOTION_ONLY)


@dataclass(frozen=True)
class PointCloud:
    """One LiDAR sweep.

    ``points_in_lidar`` is (N, 3) float32 metres in ``frame_id`` (the LiDAR frame); NaN rows
    are kept as they came so the health monitor can count them. ``intensity`` (N,) float32 and
    ``ring`` (N,) uint16 may be empty arrays when the cloud lacks those fields.
    """

    stamp_ns: int
    frame_id: str
    points_in_lidar: np.ndarray
    intensity: np.ndarray
    ring: np.ndarray

    @property
    def num_points(self) -> int:
        return int(self.points_in_lidar.shape[0])


@dataclass(frozen=True)
class CameraImage:
    """One camera frame. ``pixels`` is (H, W, 3) uint8 RGB; for label images (H, W) uint8."""

    stamp_ns: int
    frame_id: str
    pixels: np.ndarray

    @property
    def height(self) -> int:
        return int(self.pixels.shape[0])

    @property
    def width(self) -> int:
        return int(self.pixels.shape[1])


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics from ``sensor_msgs/CameraInfo`` (plumb-bob distortion ignored)."""

    width: int
    height: int
    K: np.ndarray  # (3, 3) float64, pixels
    frame_id: str = "camera_front_optical"


@dataclass(frozen=True)
class TrackDetails:
    """What a rich tracker message (Autoware TrackedObjects) says of each of N objects beyond the
    core fields, passed through unchanged to the PredictedObjects output (``core.predicted_objects``).

    ``uuid`` (N, 16) uint8; ``existence_probability`` (N,) float32; ``classification`` one tuple of
    ``(label, probability)`` pairs per object, the original Autoware labels (0-11 and beyond) in
    message order; ``shape_type`` (N,) uint8 (0 box, 1 cylinder, 2 polygon); ``footprint`` one
    (P, 3) float32 array per object (object frame, metres); ``orientation_xyzw`` (N, 4) the pose's
    quaternion as sent; ``twist`` (N, 6) linear x, y, z and angular x, y, z in the object frame.
    """

    uuid: np.ndarray
    existence_probability: np.ndarray
    classification: tuple
    shape_type: np.ndarray
    footprint: tuple
    orientation_xyzw: np.ndarray
    twist: np.ndarray

    def take(self, keep: np.ndarray) -> TrackDetails:
        """The details of the objects selected by the boolean or index array ``keep``."""
        idx = np.arange(self.uuid.shape[0])[keep]
        return TrackDetails(uuid=self.uuid[idx], existence_probability=self.existence_probability[idx],
                            classification=tuple(self.classification[i] for i in idx),
                            shape_type=self.shape_type[idx], footprint=tuple(self.footprint[i] for i in idx),
                            orientation_xyzw=self.orientation_xyzw[idx], twist=self.twist[idx])


@dataclass(frozen=True)
class TrackedObjects:
    """One tracker output, all arrays of length N (N may be 0).

    Poses are in ``frame_id`` (normally ``odom``): ``xy_m`` (N, 2), ``z_m`` (N,), ``yaw_rad`` (N,),
    ``extent_m`` (N, 3) as length, width, height; ``velocity_mps`` (N, 2) in the same frame when
    the source gives it (NaN otherwise). ``class_ids`` index ``AGENT_CLASSES``. ``details`` holds
    what a rich source (Autoware TrackedObjects) adds (UUIDs, original classification, shape,
    twist), ``None`` for the other sources.
    """

    stamp_ns: int
    frame_id: str
    track_ids: np.ndarray  # (N,) int64
    class_ids: np.ndarray  # (N,) int64
    xy_m: np.ndarray
    z_m: np.ndarray
    yaw_rad: np.ndarray
    extent_m: np.ndarray
    velocity_mps: np.ndarray
    details: TrackDetails | None = None

    @property
    def num_objects(self) -> int:
        return int(self.track_ids.shape[0])

    @staticmethod
    def empty(stamp_ns: int, frame_id: str) -> "TrackedObjects":
        return TrackedObjects(
            stamp_ns=stamp_ns, frame_id=frame_id,
            track_ids=np.zeros(0, np.int64), class_ids=np.zeros(0, np.int64),
            xy_m=np.zeros((0, 2)), z_m=np.zeros(0), yaw_rad=np.zeros(0),
            extent_m=np.zeros((0, 3)), velocity_mps=np.zeros((0, 2)),
        )


@dataclass(frozen=True)
class EgoPose:
    """Ego pose of ``child_frame_id`` (``base_link``) in ``frame_id`` (``odom``), from Odometry.

    ``xy_m`` (2,), ``z_m``, ``yaw_rad``; ``speed_mps`` forward speed; ``yaw_rate_radps``.
    """

    stamp_ns: int
    frame_id: str
    child_frame_id: str
    xy_m: np.ndarray
    z_m: float
    yaw_rad: float
    speed_mps: float = 0.0
    yaw_rate_radps: float = 0.0


@dataclass
class Predictions:
    """What a ``Predictor.step`` returns for one window: A agents, K published modes each.

    ``trajectories`` (A, K, T_pred, 2) float32 in ``frame_id`` metres (``T_pred`` = 10 at 0.4 s),
    the modes sorted by probability (mode 0 the most probable; ``core.modes``);
    ``probabilities`` (A, K) float32 in [0, 1], each row summing to 1 (a kinematic baseline: K = 1,
    probability 1); ``scores`` is the same array (kept for older callers). ``samples``
    optionally holds the model's N raw draws (A, N, T_pred, 2) in ``frame_id`` metres, for the
    best-of-N metrics. ``track_ids`` (A,) int64, ``class_ids`` (A,) int64. ``stamp_ns`` is the
    tracks' stamp that triggered the cycle. ``branch`` is one of ``BRANCHES``; ``backend`` names
    what produced them (e.g. ``constant_velocity`` or a model id) so diagnostics can say so.
    ``frontal_px`` optionally holds the frontal-view pixel modes (A, K, T_pred, 2) as the rgb
    branch's model made them (NaN rows for agents it did not serve). ``kinematic`` (A,) bool marks
    agents served by a kinematic predictor instead of the model (beyond ``max_agents``, a
    skipped class, or the whole branch); ``None`` = none. ``handed_off`` (A,) bool marks agents
    whose most probable mode is the kinematic handoff's filter path (``core.handoff``), and
    ``moved_toward_filter`` (A,) bool those whose most probable mode it moved part of the way to
    that path (``toward_filter``); ``None`` = none.
    ``motion_only`` (A,) bool marks agents of an rgb cycle that the camera branch could not serve
    (out of its view, or a pixel path above the horizon) and that got the ``motion_only``
    predictor's forecast instead; ``None`` = none.
    """

    stamp_ns: int
    frame_id: str
    track_ids: np.ndarray
    class_ids: np.ndarray
    trajectories: np.ndarray
    scores: np.ndarray
    branch: str
    backend: str
    dt_s: float = 0.4
    frontal_px: np.ndarray | None = None
    current_xy: np.ndarray | None = None  # (A, 2) last observed positions in frame_id
    stage_ms: dict[str, float] = field(default_factory=dict)
    probabilities: np.ndarray | None = None
    samples: np.ndarray | None = None
    kinematic: np.ndarray | None = None
    handed_off: np.ndarray | None = None
    moved_toward_filter: np.ndarray | None = None
    motion_only: np.ndarray | None = None

    def __post_init__(self):
        if self.probabilities is None:  # older callers give scores only: normalise them per agent
            s = np.asarray(self.scores, dtype=np.float32)
            s = s[:, None] if s.ndim == 1 else s
            total = s.sum(axis=1, keepdims=True)
            self.probabilities = np.where(total > 0, s / np.where(total > 0, total, 1.0), 1.0 / max(s.shape[1], 1))

    @property
    def num_agents(self) -> int:
        return int(self.track_ids.shape[0])

    @property
    def num_modes(self) -> int:
        return int(self.trajectories.shape[1]) if self.trajectories.ndim == 4 else 1


@dataclass(frozen=True)
class AgentHistory:
    """Agents of one window, resampled at ``dt_s`` and expressed in the window frame.

    The window frame is the ego frame (``base_link``) at the *first* observed step
    (ego-future elimination, paper supplementary B). K agents, T_obs observed steps
    (step 0 = first, step T_obs-1 = the cycle's stamp):
    ``past_xy_m`` (K, T_obs, 2), ``past_yaw_rad`` (K, T_obs), ``past_valid`` (K, T_obs) bool
    (False where the track had no message near that step; values there are interpolated or
    held and must not be trusted), ``extent_m`` (K, 3) l/w/h at the last step,
    ``z_m`` (K,) box centre height in the ego frame at the last step.
    ``neighbor_idx`` (K, M) int64: for each agent the indices of its M nearest other agents at
    the last observed step, -1 padded. ``velocity_mps`` (K, 2) the tracker's velocity at the last
    step in the window frame (NaN where the source has none), or ``None``.
    """

    track_ids: np.ndarray
    class_ids: np.ndarray
    past_xy_m: np.ndarray
    past_yaw_rad: np.ndarray
    past_valid: np.ndarray
    extent_m: np.ndarray
    z_m: np.ndarray
    neighbor_idx: np.ndarray
    velocity_mps: np.ndarray | None = None

    @property
    def num_agents(self) -> int:
        return int(self.track_ids.shape[0])


@dataclass(frozen=True)
class Window:
    """Everything the model needs for one cycle, assembled from the input buffers.

    ``step_stamps_ns`` (T_obs,) are the observed step times (the last equals ``stamp_ns``, the
    triggering tracks' stamp). ``T_odom_from_window`` (3, 3) is the SE(2) pose of the window
    frame in ``odom_frame_id``; ``ego_xyyaw_in_window`` (T_obs, 3) is the ego pose at each step
    in the window frame (all zeros at step 0). Without odometry the window frame is the ego
    frame at the last step, ``T_odom_from_window`` is identity and ``odom_frame_id`` is the
    tracks' frame.
    Sensor data per observed step (``None`` where the buffer had nothing within tolerance):
    ``clouds`` in the LiDAR frame, ``images`` RGB, ``labels`` mono8 Cityscapes train ids.
    ``cloud_ego_xyyaw_in_window`` (T_obs, 3): the ego pose at each cloud's own stamp (a sweep may
    be up to half a step from its step); ``None`` = the steps' poses.
    ``T_ego_from_lidar`` (4, 4); ``camera`` is a ``PinholeCamera`` (core.camera) or ``None``
    when no CameraInfo has arrived.
    """

    stamp_ns: int
    step_stamps_ns: np.ndarray
    dt_s: float
    odom_frame_id: str
    T_odom_from_window: np.ndarray
    ego_xyyaw_in_window: np.ndarray
    agents: AgentHistory
    clouds: tuple
    images: tuple
    labels: tuple
    T_ego_from_lidar: np.ndarray
    camera: object | None
    cloud_ego_xyyaw_in_window: np.ndarray | None = None

    @property
    def num_steps(self) -> int:
        return int(self.step_stamps_ns.shape[0])
