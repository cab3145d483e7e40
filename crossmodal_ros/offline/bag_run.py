"""The node's engine over a recorded bag, offline and without DDS (``crossmodal-predict-bag``,
the demo's constant-velocity comparison, ``crossmodal-import av2-score``).

Messages are fed to the same ``PredictionEngine`` the node runs, in bag order; the cycles and a
run summary (see ``core.run_summary``) come back, and markers/branch/diagnostics optionally go
to a new bag.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.highlevel import AnyReader
from tqdm import tqdm

from crossmodal_ros.core.diagnostics import cycle_statuses
from crossmodal_ros.core.engine import PredictionEngine
from crossmodal_ros.core.input_kinds import CAMERA, CAMERA_INFO, DEFAULT_TOPICS, LIDAR, ODOMETRY, SEMANTIC, TRACKS
from crossmodal_ros.core.lane_following import LANE_FOLLOWING, LaneFollowingPredictor
from crossmodal_ros.core.lane_graph import LaneGraph
from crossmodal_ros.core.markers import line_strips, text_labels
from crossmodal_ros.core.predicted_objects import cycle_predicted_objects, predicted_objects_cdr
from crossmodal_ros.core.muting import MuteWindow, is_muted
from crossmodal_ros.core.node_config import NodeConfig
from crossmodal_ros.core.readers import header_stamp_ns
from crossmodal_ros.core.remapping import input_topics
from crossmodal_ros.core.predictor import BASELINE_PREDICTORS, baseline_predictor
from crossmodal_ros.core.run_summary import CycleRecord, summarize_run
from crossmodal_ros.core.stamps import NS_PER_S
from crossmodal_ros.data.prediction_bag import PredictionBagWriter
from crossmodal_ros.data.truth_lookup import TruthLookup
from crossmodal_ros.inference.predictor_loading import load_predictor
from crossmodal_ros.metrics.evaluation import EvaluationRecords
from crossmodal_ros.metrics.run_scoring import score_runs

LOG = logging.getLogger(__name__)
#: Baselines scored beside the model on the same cycles by default (lane following where the
#: recording has a ``lane_graph.json``).
DEFAULT_BASELINES: tuple[str, ...] = (*BASELINE_PREDICTORS, LANE_FOLLOWING)


@dataclass
class BagRun:
    summary: dict
    cycles: list[CycleRecord]
    baseline_cycles: dict[str, list[CycleRecord]] = field(default_factory=dict)
    #: the scored rows per agent (``metrics.run_scoring``; empty without ground truth)
    records: EvaluationRecords = field(default_factory=EvaluationRecords)


def find_recording_sidecar(bag: Path, name: str) -> Path | None:
    """A recording's sidecar (``ground_truth.npz``, ``lane_graph.json``) inside the bag folder or beside it."""
    for candidate in (bag / name, bag.parent / name):
        if candidate.is_file():
            return candidate
    return None


def recording_name(bag: Path) -> str:
    """The name that tells a bag's rows apart from other recordings' (``crossmodal-compare``): the
    bag folder's name, or its recording folder's where the bag is that folder's ``bag`` (the
    simulator's layout, sidecars beside it)."""
    return bag.parent.name if bag.name == "bag" and bag.parent.name else bag.name


def find_ground_truth(bag: Path) -> Path | None:
    """``ground_truth.npz`` beside the bag folder or inside it (synthetic recordings)."""
    return find_recording_sidecar(bag, "ground_truth.npz")


def shadow_predictors(bag: Path, baselines: tuple[str, ...], model_name: str, steps: int) -> dict:
    """The baselines to run on the engine's own windows, except the one the engine itself serves;
    lane following only where the recording has a lane graph."""
    out = {}
    for name in baselines:
        if name == model_name:
            continue
        if name == LANE_FOLLOWING:
            graph = find_recording_sidecar(bag, "lane_graph.json")
            if graph is None:
                LOG.info("no lane_graph.json beside %s: no lane_following baseline", bag)
                continue
            out[name] = LaneFollowingPredictor(LaneGraph.load(graph), steps)
        else:
            out[name] = baseline_predictor(name, steps)
    return out


def record_of(stamp_ns: int, branch: str, backend: str, latency_ms: float | None, pred) -> CycleRecord:
    """A ``CycleRecord`` of a ``Predictions`` (modes, probabilities, the raw samples and the
    ``motion_only`` mask when present)."""
    probs = getattr(pred, "probabilities", None)
    return CycleRecord(stamp_ns, branch, backend, latency_ms, pred.track_ids, pred.trajectories, pred.class_ids,
                       probs if probs is not None else pred.scores, getattr(pred, "samples", None),
                       getattr(pred, "motion_only", None))


def run_bag(bag: Path, config: NodeConfig, mutes: list[MuteWindow], out_bag: Path | None = None,
            truth_path: Path | None = None, progress: bool = True,
            baselines: tuple[str, ...] = DEFAULT_BASELINES, remaps: Mapping[str, str] | None = None) -> BagRun:
    """Run the engine over ``bag`` (muting as given) and return the summary and cycle records.

    The inputs are read from the node's topics (``core.input_kinds``) unless ``remaps``
    (``core.remapping``, ``--remap``: node topic -> recording topic) names other recording topics;
    ``mutes`` name the node's topics. Each of ``baselines`` also predicts every cycle, from the
    very window the engine built, so the summary's ``metrics`` score the model and the baselines
    on the same (stamp, track) rows (``metrics.run_scoring``)."""
    predictor, model_name, inputs = load_predictor(config.model, config.predict)
    engine = PredictionEngine(config, predictor, inputs)
    recorded = input_topics(remaps)  # input kind -> the recording's topic
    on = {LIDAR: engine.on_cloud, CAMERA: engine.on_image, CAMERA_INFO: engine.on_camera_info,
          ODOMETRY: engine.on_odometry}
    if config.inputs.semantic:
        on[SEMANTIC] = engine.on_semantic
    kind_of = {recorded[kind]: kind for kind in (*on, TRACKS)}
    cycles: list[CycleRecord] = []
    shadows = shadow_predictors(bag, tuple(baselines), model_name, inputs.predicted_steps)
    baseline_cycles: dict[str, list[CycleRecord]] = {name: [] for name in shadows}
    tracks_stamps, lidar_stamps = [], []
    writer = PredictionBagWriter(out_bag) if out_bag is not None else None
    with AnyReader([bag]) as reader:
        start_ns = reader.start_time
        conns = [c for c in reader.connections if c.topic in kind_of]
        total = sum(c.msgcount for c in conns)
        for conn, t_ns, raw in tqdm(reader.messages(connections=conns), total=total, disable=not progress,
                                    desc=f"predict {bag.name}", unit="msg"):
            kind = kind_of[conn.topic]
            if is_muted(mutes, DEFAULT_TOPICS[kind], (t_ns - start_ns) / NS_PER_S):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if kind != TRACKS:
                on[kind](msg)
                if kind == LIDAR:
                    lidar_stamps.append(header_stamp_ns(msg) or t_ns)
                continue
            result = engine.on_tracks(msg)
            if result is None:
                continue
            tracks_stamps.append(result.stamp_ns)
            pred = result.predictions
            if pred is None:
                continue
            cycles.append(record_of(result.stamp_ns, result.decision.branch, result.backend, result.latency_ms, pred))
            window = engine.pipeline.window(result.stamp_ns) if shadows else None
            for name, shadow in shadows.items():
                if window is not None:
                    baseline_cycles[name].append(record_of(result.stamp_ns, result.decision.branch, name, None,
                                                           shadow.step(window, result.decision.branch)))
            if writer is not None:
                strips = line_strips(pred, config.markers.max_modes, config.markers.height_m)
                labels = text_labels(pred, config.markers.height_m) if config.markers.text else ()
                objects = cycle_predicted_objects(engine.pipeline, pred)
                writer.write_cycle(pred.stamp_ns, pred.frame_id, strips, config.markers, result.decision.branch,
                                   cycle_statuses(result, engine.problems, engine.cycles, engine.overruns, model_name),
                                   predicted_objects_cdr(objects) if objects is not None else None, labels)
    if writer is not None:
        writer.close()
    metrics, records = None, EvaluationRecords()
    if truth_path is not None:
        truth = TruthLookup(truth_path, inputs.predicted_steps, inputs.dt_s)
        metrics, records = score_runs({model_name: cycles, **baseline_cycles}, truth, recording_name(bag), inputs.dt_s,
                                inputs.predicted_steps)
    summary = summarize_run(cycles, tracks_stamps, lidar_stamps, mutes, DEFAULT_TOPICS[LIDAR], start_ns, metrics)
    summary["model"] = model_name
    summary["problems"] = {p.code: p.count for p in engine.problems.values()}
    return BagRun(summary, cycles, baseline_cycles, records)
