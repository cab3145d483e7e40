"""The node's configuration: frozen dataclasses, declared as ROS parameters by ``ros/params.py``.

Parameter names are the dotted field paths (``inputs.semantic``, ``health.lidar_timeout_s``).
Every field has a description in ``PARAMETER_DESCRIPTIONS``; ``validate`` rejects bad values
with a message naming the parameter. Topic names are not parameters: the node's topics are fixed
(``core.input_kinds``) and renamed by remapping; a params file that still has the old
``topics`` section is refused with that hint (``check_removed_parameters``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from crossmodal_ros.core.config_loading import ConfigError, config_from_dict, flatten_dotted, unflatten_dotted
from crossmodal_ros.core.input_kinds import MESSAGE_TYPE, TRACKS
from crossmodal_ros.core.predictor import BASELINE_PREDICTORS


@dataclass(frozen=True)
class NodeInputsConfig:
    """What the node reads beyond its fixed inputs' names (``core.input_kinds.DEFAULT_TOPICS``)."""

    tracked_objects_type: str = MESSAGE_TYPE[TRACKS]
    semantic: bool = True


@dataclass(frozen=True)
class NodeOutputsConfig:
    """The optional outputs (``core.input_kinds.OUTPUT_TOPICS``), off by default."""

    overlay: bool = False
    predicted_objects: bool = False


@dataclass(frozen=True)
class CycleConfig:
    trigger: str = "tracks"
    timer_period_s: float = 0.1
    torch_threads: int = 1
    helper_thread: bool = True
    diagnostics_period_s: float = 0.5


@dataclass(frozen=True)
class HealthConfig:
    lidar_timeout_s: float = 0.45
    lidar_degraded_timeout_s: float = 1.6
    camera_timeout_s: float = 0.45
    semantic_timeout_s: float = 0.5
    tracks_timeout_s: float = 0.5
    odometry_timeout_s: float = 0.5
    min_points: int = 500
    max_nonfinite_fraction: float = 0.5
    startup_grace_s: float = 1.0
    stats_window_s: float = 5.0


@dataclass(frozen=True)
class BranchConfig:
    hysteresis_s: float = 1.0
    min_dwell_s: float = 1.5
    rgb: bool = True


@dataclass(frozen=True)
class MarkersConfig:
    lifetime_s: float = 0.5
    line_width_m: float = 0.2
    height_m: float = 0.3
    max_modes: int = 6
    text: bool = False


@dataclass(frozen=True)
class OverlayConfig:
    rate_hz: float = 2.0
    compressed: bool = True
    jpeg_quality: int = 80
    line_width_px: int = 3
    max_modes: int = 6


@dataclass(frozen=True)
class PredictConfig:
    classes: tuple[str, ...] = ("car", "truck", "bus", "pedestrian", "cyclist", "unknown")
    max_agents: int = 0
    kinematic: str = "constant_velocity"


@dataclass(frozen=True)
class ExtrinsicsConfig:
    lidar_xyz_m: tuple[float, ...] = (1.0, 0.0, 1.8)
    lidar_rpy_rad: tuple[float, ...] = (0.0, 0.0, 0.0)
    camera_xyz_m: tuple[float, ...] = (1.6, 0.0, 1.5)
    camera_rpy_rad: tuple[float, ...] = (0.0, 0.0, 0.0)
    lidar_frame_id: str = "lidar"
    camera_frame_id: str = "camera_front_optical"


@dataclass(frozen=True)
class ModelSelectionConfig:
    checkpoint: str = ""
    motion_only: str = ""
    num_samples: int = 20
    num_modes: int = 6
    mode_temperature: float = 0.0
    latent_scale: float = 0.0
    mode_samples: int = 0
    kinematic_handoff: bool = True
    torchscript: bool = True


@dataclass(frozen=True)
class NodeConfig:
    inputs: NodeInputsConfig = field(default_factory=NodeInputsConfig)
    outputs: NodeOutputsConfig = field(default_factory=NodeOutputsConfig)
    cycle: CycleConfig = field(default_factory=CycleConfig)
    health: HealthConfig = field(default_factory=HealthConfig)
    branch: BranchConfig = field(default_factory=BranchConfig)
    markers: MarkersConfig = field(default_factory=MarkersConfig)
    overlay: OverlayConfig = field(default_factory=OverlayConfig)
    predict: PredictConfig = field(default_factory=PredictConfig)
    extrinsics: ExtrinsicsConfig = field(default_factory=ExtrinsicsConfig)
    model: ModelSelectionConfig = field(default_factory=ModelSelectionConfig)


PARAMETER_DESCRIPTIONS: dict[str, str] = {
    "inputs.tracked_objects_type": "Type of the tracks topic /perception/tracked_objects (rename by remapping): "
                                   "visualization_msgs/msg/MarkerArray, autoware_perception_msgs/msg/TrackedObjects "
                                   "or vision_msgs/msg/Detection3DArray.",
    "inputs.semantic": "Subscribe to the mono8 Cityscapes-train-id label image /sensing/camera/front/semantic "
                       "(rename by remapping); false: no semantic input.",
    "outputs.overlay": "Publish ~/overlay, a sensor_msgs/Image: the camera image with every agent's modes drawn, "
                       "coloured by probability (sensor-data QoS); rename by remapping.",
    "outputs.predicted_objects": "Publish autoware_perception_msgs/PredictedObjects on ~/predicted_objects "
                                 "(reliable; remap it to Autoware's /perception/object_recognition/objects); "
                                 "needs the package.",
    "cycle.trigger": "'tracks': one cycle per tracked-objects message; 'timer': a cycle every timer_period_s.",
    "cycle.timer_period_s": "Cycle period in timer mode, seconds (> 0).",
    "cycle.torch_threads": "torch intra-op threads inside the executor (>= 1).",
    "cycle.helper_thread": "Run the parts of a cycle that need the tracks only on a second thread: the BEV flow "
                           "beside the static raster, the model's neighbour encoder beside its map CNNs. The same "
                           "predictions, about 4 ms sooner at 32 agents on two cores; false: all on the cycle thread.",
    "cycle.diagnostics_period_s": "Publish /diagnostics at most this often, seconds (0 = every cycle); "
                                  "always at once on a branch change.",
    "health.lidar_timeout_s": "LiDAR is STALE (its branch is dropped) when no cloud arrived within this many seconds "
                              "while it delivers its sweeps (0.45 = one 0.4 s model step plus margin: a real dropout "
                              "fails over within 0.6 s).",
    "health.lidar_degraded_timeout_s": "While the LiDAR loses more than 5 % of its sweeps (DEGRADED), it is STALE only "
                                       "after this many seconds without one: 1.6 = the window's observed span, within "
                                       "which a single sweep still gives the model its top-down map (0 = always "
                                       "health.lidar_timeout_s). A healthy LiDAR that stops still fails over after "
                                       "health.lidar_timeout_s.",
    "health.camera_timeout_s": "Camera is STALE when no image arrived within this many seconds (as the LiDAR's).",
    "health.semantic_timeout_s": "Semantic labels are STALE after this many seconds.",
    "health.tracks_timeout_s": "Tracks are STALE after this many seconds (timer mode).",
    "health.odometry_timeout_s": "Odometry is STALE after this many seconds.",
    "health.min_points": "A cloud with fewer finite points is INVALID.",
    "health.max_nonfinite_fraction": "A cloud with a larger NaN/Inf share is INVALID (0..1).",
    "health.startup_grace_s": "From the first tracks message, an input without a first message is STARTING, "
                              "not STALE, for this many seconds (0..1).",
    "health.stats_window_s": "Window of the per-input receive rate, largest gap and estimated loss, seconds.",
    "branch.hysteresis_s": "Seconds a higher branch's inputs must stay healthy before switching back up.",
    "branch.min_dwell_s": "No switch up sooner than this many seconds after the previous switch (down-switches "
                          "are never delayed).",
    "branch.rgb": "Serve the rgb (camera) branch when the LiDAR is lost. false: go straight to motion_only (the "
                  "tracks-only model by default); on LiDAR-muted replays it ties the default checkpoint's camera "
                  "branch in metres, and both beat Kalman CV (docs/results.md, session 20).",
    "markers.lifetime_s": "Marker lifetime, seconds (0 = forever).",
    "markers.line_width_m": "LINE_STRIP width, metres.",
    "markers.height_m": "Height of the drawn trajectories above the ground, metres.",
    "markers.max_modes": "At most this many modes per agent are drawn (most probable first; alpha and width by probability).",
    "markers.text": "Also one text marker per agent (ns <branch>/label): track id, class, top mode probability.",
    "overlay.rate_hz": "Overlay images per second at most (drawn from the last cycle's result in a timer, "
                       "never inside a cycle; > 0).",
    "overlay.compressed": "Also publish the overlay as sensor_msgs/CompressedImage (JPEG) on <the overlay's topic>/compressed.",
    "overlay.jpeg_quality": "JPEG quality of the compressed overlay (1..100).",
    "overlay.line_width_px": "Overlay line width of a probability-1 mode, pixels (>= 1).",
    "overlay.max_modes": "At most this many modes per agent are drawn on the overlay (>= 1).",
    "predict.classes": "Classes the model (or the kinematic fallback) predicts; objects of other classes get a "
                       "stationary path. Names: car, truck, bus, pedestrian, cyclist, unknown.",
    "predict.max_agents": "The model runs on this many agents nearest to the ego, the rest get predict.kinematic "
                          "(0 = the checkpoint's max_agents).",
    "predict.kinematic": "Predictor of the objects beyond predict.max_agents: constant_velocity, kalman_cv, kalman_ctrv "
                         "or kalman_cv_adaptive.",
    "extrinsics.lidar_xyz_m": "LiDAR position in base_link [x, y, z], metres.",
    "extrinsics.lidar_rpy_rad": "LiDAR orientation in base_link [roll, pitch, yaw], radians.",
    "extrinsics.camera_xyz_m": "Camera body position in base_link [x, y, z], metres.",
    "extrinsics.camera_rpy_rad": "Camera body orientation in base_link [roll, pitch, yaw], radians (body frame x forward).",
    "extrinsics.lidar_frame_id": "frame_id the LiDAR extrinsics describe; clouds in another frame are reported once "
                                 "(empty: no check).",
    "extrinsics.camera_frame_id": "frame_id (optical) the camera extrinsics describe; images in another frame are "
                                  "reported once (empty: no check).",
    "model.checkpoint": "Model checkpoint: a registry model name (models/registry.yaml) or a .pt file; empty = the shipped default model; 'constant_velocity', 'kalman_cv', 'kalman_ctrv' or 'kalman_cv_adaptive' = that kinematic baseline, no model.",
    "model.motion_only": "Predictor of the motion_only branch (no LiDAR, no camera): a baseline name "
                         "(constant_velocity, kalman_cv, kalman_ctrv, kalman_cv_adaptive), a registry model or a tracks-only checkpoint; "
                         "empty = the registry's motion_only choice.",
    "model.num_samples": "Trajectory samples per agent (1 = z=0 mode; 20 as the paper).",
    "model.num_modes": "Published modes per agent (>= 1): z = 0 plus scored cluster centres with the model's "
                       "mode-probability head, else clusters of the samples with probability = their share.",
    "model.latent_scale": "Scale of the latent draws behind the samples and the modes: z ~ N(0, s^2 I) (>= 0); "
                          "below 1 keeps them nearer the z = 0 prediction (smoother, less spread); 0 = the value "
                          "fitted on validation and stored in each checkpoint (1 for one that has none), so the "
                          "LiDAR model and the motion_only model each keep their own (docs/results.md).",
    "model.mode_temperature": "Calibration temperature on the mode probabilities: p ~ p_model^(1/T) (>= 0); 0 = "
                              "the value fitted on validation (negative log-likelihood of the best mode) and "
                              "stored in each checkpoint (1 = uncalibrated, for one that has none).",
    "model.mode_samples": "Latent draws the published modes are clustered from (z = 0 plus M - 1 draws; >= 0); "
                          "the first model.num_samples of them are the samples. More draws place the modes "
                          "better and cost decoder time; 0 = the value chosen on validation and stored in each "
                          "checkpoint (model.num_samples for one that has none).",
    "model.kinematic_handoff": "Apply the checkpoint's kinematic handoff (fitted on validation, docs/model.md): "
                               "the classes and tracks the model serves worse than the noise-adaptive Kalman "
                               "filter get the filter's path as their most probable mode, and the classes whose "
                               "fitted fraction is above 0 get their most probable mode moved that fraction of "
                               "the way to it (the other modes, the samples and the probabilities stay the "
                               "model's); false: the model serves every agent. /diagnostics counts them "
                               "(handed_off_agents, moved_toward_filter_agents).",
    "model.torchscript": "Run the model's networks as TorchScript traces recorded at start-up (each checked to "
                         "give exactly the eager network's outputs, else that one stays eager): the same "
                         "predictions, about 1.3 ms sooner at 32 agents; false: eager PyTorch.",
}

TRACK_TYPES = (
    "visualization_msgs/msg/MarkerArray",
    "autoware_perception_msgs/msg/TrackedObjects",
    "vision_msgs/msg/Detection3DArray",
)


#: Top-level sections that no longer exist -> what to do instead (``check_removed_parameters``).
REMOVED_SECTIONS: dict[str, str] = {
    "topics": "topics are renamed by remapping, not by parameters (--ros-args -r /sensing/lidar/points:=/my/points; "
              "the launch file's *_topic arguments; the offline tools' --remap); the switches are inputs.* and "
              "outputs.*: remove the 'topics' section",
}


def check_removed_parameters(names) -> None:
    """Raise ``ConfigError`` when one of the dotted parameter ``names`` is in a removed section
    (``REMOVED_SECTIONS``), naming it and saying what to do instead."""
    for section, instead in REMOVED_SECTIONS.items():
        found = sorted(n for n in names if n == section or n.startswith(section + "."))
        if found:
            more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
            raise ConfigError(f"parameter '{found[0]}'{more}: {instead}")


def node_config_from_dict(data: dict, where: str = "parameters") -> NodeConfig:
    """The validated ``NodeConfig`` of a nested parameter dict; a removed section (``topics``) is
    refused with what to do instead, other unknown keys as ``config_from_dict`` refuses them."""
    check_removed_parameters(flatten_dotted(data))
    return validate(config_from_dict(NodeConfig, data, where=where))


def validate(config: NodeConfig) -> NodeConfig:
    """Raise ``ConfigError`` naming the first bad parameter; return the config unchanged."""
    def need(ok: bool, name: str, why: str):
        if not ok:
            raise ConfigError(f"parameter '{name}' = {flatten_dotted(config)[name]!r}: {why}")

    positive = ["cycle.timer_period_s", "health.lidar_timeout_s", "health.camera_timeout_s",
                "health.semantic_timeout_s", "health.tracks_timeout_s", "health.odometry_timeout_s",
                "markers.line_width_m"]
    flat = flatten_dotted(config)
    for name in positive:
        v = flat[name]
        need(isinstance(v, (int, float)) and math.isfinite(v) and v > 0, name, "must be a positive number")
    for name in ("model.mode_temperature", "model.latent_scale"):  # 0 = the checkpoint's value
        v = flat[name]
        need(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, name,
             "must be a number >= 0 (0 = the checkpoint's fitted value)")
    need(config.model.mode_samples >= 0, "model.mode_samples", "must be >= 0 (0 = the checkpoint's choice)")
    need(config.cycle.trigger in ("tracks", "timer"), "cycle.trigger", "must be 'tracks' or 'timer'")
    need(config.cycle.torch_threads >= 1, "cycle.torch_threads", "must be >= 1")
    need(config.cycle.diagnostics_period_s >= 0, "cycle.diagnostics_period_s", "must be >= 0")
    need(config.health.lidar_degraded_timeout_s >= 0, "health.lidar_degraded_timeout_s", "must be >= 0")
    need(config.health.min_points >= 0, "health.min_points", "must be >= 0")
    need(0.0 <= config.health.max_nonfinite_fraction <= 1.0, "health.max_nonfinite_fraction", "must be in [0, 1]")
    need(config.branch.hysteresis_s >= 0, "branch.hysteresis_s", "must be >= 0")
    need(config.branch.min_dwell_s >= 0, "branch.min_dwell_s", "must be >= 0")
    need(0.0 <= config.health.startup_grace_s <= 1.0, "health.startup_grace_s", "must be in [0, 1]")
    need(1.0 <= config.health.stats_window_s <= 60.0, "health.stats_window_s", "must be in [1, 60]")
    need(config.markers.lifetime_s >= 0, "markers.lifetime_s", "must be >= 0")
    need(config.markers.max_modes >= 1, "markers.max_modes", "must be >= 1")
    need(isinstance(config.overlay.rate_hz, (int, float)) and config.overlay.rate_hz > 0, "overlay.rate_hz",
         "must be a positive number")
    need(1 <= config.overlay.jpeg_quality <= 100, "overlay.jpeg_quality", "must be in 1..100")
    need(config.overlay.line_width_px >= 1, "overlay.line_width_px", "must be >= 1")
    need(config.overlay.max_modes >= 1, "overlay.max_modes", "must be >= 1")
    need(all(c in ("car", "truck", "bus", "pedestrian", "cyclist", "unknown") for c in config.predict.classes),
         "predict.classes", "must name classes among car, truck, bus, pedestrian, cyclist, unknown")
    need(config.predict.max_agents >= 0, "predict.max_agents", "must be >= 0")
    need(config.predict.kinematic in BASELINE_PREDICTORS, "predict.kinematic",
         f"must be one of {', '.join(BASELINE_PREDICTORS)}")
    need(config.model.num_samples >= 1, "model.num_samples", "must be >= 1")
    need(config.model.num_modes >= 1, "model.num_modes", "must be >= 1")
    need(config.inputs.tracked_objects_type in TRACK_TYPES, "inputs.tracked_objects_type", f"must be one of {TRACK_TYPES}")
    for name in ("inputs.semantic", "outputs.overlay", "outputs.predicted_objects", "overlay.compressed", "markers.text"):
        need(isinstance(flat[name], bool), name, "must be true or false")
    for name in ("extrinsics.lidar_xyz_m", "extrinsics.lidar_rpy_rad", "extrinsics.camera_xyz_m", "extrinsics.camera_rpy_rad"):
        v = flat[name]
        need(len(v) == 3 and all(math.isfinite(float(x)) for x in v), name, "must be three finite numbers")
    return config


def node_config_from_params_file(path: Path | None, overrides: dict | None = None) -> NodeConfig:
    """NodeConfig from a ros__parameters YAML (the node's params file), plus dotted overrides."""
    import yaml

    flat: dict = {}
    if path is not None:
        data = yaml.safe_load(Path(path).read_text()) or {}
        for section in data.values():
            params = dict((section or {}).get("ros__parameters", {}))
            params.pop("use_sim_time", None)
            flat.update(flatten_dotted(params))
    flat.update(overrides or {})
    return node_config_from_dict(unflatten_dotted({k: tuple(v) if isinstance(v, list) else v for k, v in flat.items()}))
