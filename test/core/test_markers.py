import numpy as np

from crossmodal_ros.core.markers import line_strips, marker_id, rank_alpha
from crossmodal_ros.core.types import CLASS_ID, Predictions


def predictions(scores):
    K, N = scores.shape
    traj = np.arange(K * N * 3 * 2, dtype=np.float32).reshape(K, N, 3, 2)
    return Predictions(stamp_ns=5, frame_id="odom", track_ids=np.array([7, 2**40 + 3])[:K],
                       class_ids=np.array([CLASS_ID["car"], CLASS_ID["pedestrian"]])[:K], trajectories=traj,
                       scores=scores, branch="rgb", backend="cv", current_xy=np.zeros((K, 2), np.float32))


def test_one_strip_per_agent_and_mode_best_first():
    p = predictions(np.array([[0.1, 0.7, 0.2], [0.5, 0.3, 0.2]], np.float32))
    strips = line_strips(p, max_modes=2, height_m=0.3)
    assert [(s.ns, s.marker_id) for s in strips] == [("rgb/mode_0", 7), ("rgb/mode_1", 7),
                                                     ("rgb/mode_0", 3), ("rgb/mode_1", 3)]
    # mode 1 has the best score for agent 0; the strip starts at the current position
    assert np.allclose(strips[0].points_xyz_m[1:, :2], p.trajectories[0, 1])
    assert np.allclose(strips[0].points_xyz_m[0], [0.0, 0.0, 0.3])
    assert strips[0].rgba[3] == 1.0 and strips[1].rgba[3] == 0.25


def test_marker_id_is_stable_int32():
    assert marker_id(2**40 + 3) == 3 and marker_id(7) == 7 and 0 <= marker_id(-1) < 2**31


def test_rank_alpha():
    assert [rank_alpha(r, 4) for r in range(4)] == [1.0, 0.75, 0.5, 0.25] and rank_alpha(0, 1) == 1.0
