"""Every object in every output (core/every_object.py): model for the nearest, kinematics for the rest."""

import numpy as np
import pytest

from crossmodal_ros.core.every_object import EveryObjectPredictor, class_ids_of
from crossmodal_ros.core.predictor import ConstantVelocityPredictor
from crossmodal_ros.core.types import CLASS_ID, AgentHistory, Predictions, Window


def window(xs, classes, valid_steps=None, velocity=None):
    """Agents at x = ``xs`` (ego at the origin) moving +1 m per 0.4 s step along x."""
    T = 5
    k = len(xs)
    past = np.stack([np.stack([np.asarray(xs, float) - (T - 1 - t) * 1.0, np.zeros(k)], axis=1) for t in range(T)], 1)
    valid = np.ones((k, T), bool) if valid_steps is None else valid_steps
    agents = AgentHistory(track_ids=np.arange(k) + 10, class_ids=np.array([CLASS_ID[c] for c in classes]),
                          past_xy_m=past, past_yaw_rad=np.zeros((k, T)), past_valid=valid,
                          extent_m=np.ones((k, 3)), z_m=np.zeros(k), neighbor_idx=np.full((k, 2), -1),
                          velocity_mps=np.full((k, 2), np.nan) if velocity is None else velocity)
    steps = np.arange(T, dtype=np.int64) * 400_000_000
    return Window(stamp_ns=int(steps[-1]), step_stamps_ns=steps, dt_s=0.4, odom_frame_id="odom",
                  T_odom_from_window=np.eye(3), ego_xyyaw_in_window=np.zeros((T, 3)), agents=agents,
                  clouds=(None,) * T, images=(None,) * T, labels=(None,) * T, T_ego_from_lidar=np.eye(4), camera=None)


class ThreeModes:
    """A fake model: three modes 10/20/30 m to the left with probabilities 0.5/0.3/0.2."""

    def __init__(self):
        self.seen = []

    def backend_name(self, branch):
        return "fake"

    def step(self, w, branch):
        a = w.agents
        self.seen.append(a.track_ids.tolist())
        traj = np.repeat(a.past_xy_m[:, -1][:, None, None], 10, axis=2).repeat(3, axis=1).astype(np.float32)
        traj[..., 1] += np.array([10.0, 20.0, 30.0])[None, :, None]
        p = np.tile(np.array([0.5, 0.3, 0.2], np.float32), (a.num_agents, 1))
        return Predictions(stamp_ns=w.stamp_ns, frame_id="odom", track_ids=a.track_ids, class_ids=a.class_ids,
                           trajectories=traj, scores=p, probabilities=p, branch=branch, backend="fake",
                           current_xy=a.past_xy_m[:, -1].astype(np.float32), stage_ms={"network": 1.0})


def predictor(max_agents, classes=("car", "pedestrian", "unknown")):
    inner = ThreeModes()
    return inner, EveryObjectPredictor(inner, ConstantVelocityPredictor(10), max_agents, class_ids_of(classes))


def test_the_nearest_run_the_model_the_rest_constant_velocity():
    inner, p = predictor(max_agents=2)
    out = p.step(window([30.0, 5.0, -8.0, 50.0], ["car"] * 4), "lidar")
    assert inner.seen == [[11, 12]]  # 5 m and 8 m away
    assert out.track_ids.tolist() == [10, 11, 12, 13] and out.kinematic.tolist() == [True, False, False, True]
    assert np.allclose(out.probabilities[0], [1.0, 0.0, 0.0]) and np.allclose(out.probabilities[1], [0.5, 0.3, 0.2])
    assert np.allclose(out.trajectories[0, 0, 0], [31.0, 0.0])  # constant velocity: +1 m per step
    assert np.allclose(out.trajectories[1, 2, 0], [5.0, 30.0])


def test_switched_off_classes_stay_still_and_skip_the_model():
    inner, p = predictor(max_agents=8, classes=("car",))
    out = p.step(window([5.0, 6.0], ["car", "unknown"]), "lidar")
    assert inner.seen == [[10]]
    assert np.allclose(out.trajectories[1, 0], [[6.0, 0.0]] * 10) and out.probabilities[1, 0] == 1.0


def test_a_track_seen_once_follows_the_tracker_velocity():
    valid = np.ones((2, 5), bool)
    valid[1, :4] = False
    vel = np.array([[np.nan, np.nan], [0.0, 2.5]])
    _, p = predictor(max_agents=8)
    out = p.step(window([5.0, 9.0], ["car", "pedestrian"], valid, vel), "lidar")
    assert np.allclose(out.trajectories[1, 0, :2], [[9.0, 1.0], [9.0, 2.0]]) and out.kinematic.tolist() == [False, True]


def test_nothing_to_split_passes_the_predictions_through():
    inner, p = predictor(max_agents=8)
    w = window([5.0, 6.0], ["car", "car"])
    assert p.step(w, "lidar").kinematic is None and inner.seen == [[10, 11]]


@pytest.mark.parametrize("field", ["motion_only", "handed_off", "moved_toward_filter"])
def test_the_models_marks_follow_its_agents_and_kinematic_agents_have_none(field):
    import dataclasses

    class MarksAll(ThreeModes):
        def step(self, w, branch):
            out = super().step(w, branch)
            return dataclasses.replace(out, **{field: np.ones(w.agents.num_agents, bool)})

    p = EveryObjectPredictor(MarksAll(), ConstantVelocityPredictor(10), 2, class_ids_of(("car",)))
    out = p.step(window([30.0, 5.0, -8.0, 50.0], ["car"] * 4), "rgb")
    assert getattr(out, field).tolist() == [False, True, True, False]
