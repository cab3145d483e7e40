"""The ``top`` block: errors of the published most probable mode (mode 0) at every horizon."""

import numpy as np

from crossmodal_ros.metrics.evaluation import AgentTable, score_modes


def test_top_block_scores_mode_zero_not_the_best_mode():
    t = np.arange(1, 11, dtype=np.float64) * 0.4
    gt = np.stack([t, np.zeros(10)], axis=-1)[None]  # 1 m/s along x
    mode0 = gt.copy()
    mode0[..., 1] = 2.0  # 2 m to the side at every step
    mode1 = gt.copy()  # exact
    modes = np.stack([mode0[0], mode1[0]])[None]  # (1, 2, 10, 2)
    table = AgentTable()
    score_modes(table, "m", modes, np.array([[0.7, 0.3]]), gt, 0.4, 2)
    np.testing.assert_allclose(table.column(("m", "top", "minFDE"))[0], [2.0, 2.0, 2.0, 2.0])
    np.testing.assert_allclose(table.column(("m", "K=2", "minFDE"))[0], [0.0, 0.0, 0.0, 0.0], atol=1e-12)
