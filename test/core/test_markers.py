import numpy as np

from crossmodal_ros.core.markers import (
    line_strips,
    marker_id,
    probability_alpha,
    probability_width_scale,
    rank_alpha,
    text_labels,
)
from crossmodal_ros.core.types import CLASS_ID, Predictions


def predictions(probabilities):
    K, N = probabilities.shape
    traj = np.arange(K * N * 3 * 2, dtype=np.float32).reshape(K, N, 3, 2)
    return Predictions(stamp_ns=5, frame_id="odom", track_ids=np.array([7, 2**40 + 3])[:K],
                       class_ids=np.array([CLASS_ID["car"], CLASS_ID["pedestrian"]])[:K], trajectories=traj,
                       scores=probabilities, probabilities=probabilities, branch="rgb", backend="cv",
                       current_xy=np.zeros((K, 2), np.float32))


def test_one_strip_per_agent_and_mode_most_probable_first():
    p = predictions(np.array([[0.1, 0.7, 0.2], [0.5, 0.3, 0.2]], np.float32))
    strips = line_strips(p, max_modes=2, height_m=0.3)
    assert [(s.ns, s.marker_id) for s in strips] == [("rgb/mode_0", 7), ("rgb/mode_1", 7),
                                                     ("rgb/mode_0", 3), ("rgb/mode_1", 3)]
    # mode 1 is the most probable for agent 0; the strip starts at the current position
    assert np.allclose(strips[0].points_xyz_m[1:, :2], p.trajectories[0, 1])
    assert np.allclose(strips[0].points_xyz_m[0], [0.0, 0.0, 0.3])


def test_alpha_and_width_follow_the_probability_not_the_rank():
    p = predictions(np.array([[0.7, 0.2, 0.1], [0.36, 0.36, 0.28]], np.float32))
    strips = line_strips(p, max_modes=3, height_m=0.3)
    assert np.isclose(strips[0].rgba[3], 0.15 + 0.85 * np.sqrt(0.7))
    assert np.isclose(strips[2].rgba[3], 0.15 + 0.85 * np.sqrt(0.1))
    assert np.isclose(strips[3].rgba[3], strips[4].rgba[3])  # equal probabilities, equal alpha
    assert np.isclose(strips[0].width_scale, 0.5 + 0.5 * np.sqrt(0.7))


def test_modes_of_probability_zero_are_not_drawn():
    p = predictions(np.array([[1.0, 0.0, 0.0]], np.float32))
    assert [s.ns for s in line_strips(p, max_modes=6, height_m=0.3)] == ["rgb/mode_0"]


def test_probability_alpha_and_width_ends():
    assert probability_alpha(1.0) == 1.0 and np.isclose(probability_alpha(0.0), 0.15)
    assert probability_width_scale(1.0) == 1.0 and probability_width_scale(0.0) == 0.5
    assert np.isclose(probability_alpha(0.25), 0.15 + 0.85 * 0.5)


def test_text_label_per_agent():
    p = predictions(np.array([[0.1, 0.7, 0.2], [0.5, 0.3, 0.2]], np.float32))
    labels = text_labels(p, height_m=0.3)
    assert [(t.ns, t.marker_id, t.text) for t in labels] == [("rgb/label", 7, "7 car 0.70"),
                                                             ("rgb/label", 3, f"{2**40 + 3} pedestrian 0.50")]
    assert labels[0].position_xyz_m == (0.0, 0.0, 2.3)


def test_marker_id_is_stable_int32():
    assert marker_id(2**40 + 3) == 3 and marker_id(7) == 7 and 0 <= marker_id(-1) < 2**31


def test_rank_alpha():
    assert [rank_alpha(r, 4) for r in range(4)] == [1.0, 0.75, 0.5, 0.25] and rank_alpha(0, 1) == 1.0
