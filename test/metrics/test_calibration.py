"""Mode calibration figures (metrics/calibration.py) on hand-made agents."""

import numpy as np

from crossmodal_ros.metrics.calibration import (
    ModeSet,
    calibration_report,
    fit_temperature,
    reliability,
)


def straight(end_y: float) -> np.ndarray:
    return np.stack([np.linspace(1.0, 10.0, 10), np.linspace(end_y / 10, end_y, 10)], axis=1)


def mode_set(truth_on: list[int], n: int = 4) -> ModeSet:
    """``n`` agents per entry; modes end at y = 0, 5, -5 with mass 0.6, 0.3, 0.1; the truth follows
    mode ``truth_on[i]`` for the i-th group."""
    modes = np.stack([straight(0.0), straight(5.0), straight(-5.0)])
    rows = [(modes, np.array([0.6, 0.3, 0.1]), modes[t], f"rec{i}") for i, t in enumerate(truth_on) for _ in range(n)]
    return ModeSet(modes=np.stack([r[0] for r in rows]), mass=np.stack([r[1] for r in rows]),
                   gt=np.stack([r[2] for r in rows]), recording=np.array([r[3] for r in rows], dtype=object),
                   class_ids=np.zeros(len(rows), np.int64))


def test_top1_and_brier_against_uniform():
    rep = calibration_report(mode_set([0, 0, 1]), dt_s=0.4)
    assert np.isclose(rep["top1_is_best"], 2 / 3) and np.isclose(rep["top1_chance"], 1 / 3)
    assert np.isclose(rep["minFDE"], 0.0)
    # brier part: 2/3 of the agents (1 - 0.6)^2, 1/3 (1 - 0.3)^2; uniform (1 - 1/3)^2 for all
    assert np.isclose(rep["brier_minFDE"], (2 / 3) * 0.16 + (1 / 3) * 0.49)
    assert np.isclose(rep["brier_minFDE_uniform"], 4 / 9)
    assert np.isclose(rep["brier_improvement"], 1 - rep["brier_minFDE"] / rep["brier_minFDE_uniform"])
    lo, hi = rep["brier_improvement_ci95"]
    assert lo <= rep["brier_improvement"] <= hi


def test_reliability_bins_count_the_published_modes():
    probs = np.array([[0.6, 0.3, 0.1, 0.0]])
    rel = reliability(probs, probs > 0, np.array([0]))
    counts = {tuple(r["bin"]): r["count"] for r in rel if r["count"]}
    assert counts == {(0.0, 0.1): 1, (0.2, 0.30000000000000004): 1, (0.5, 0.6000000000000001): 1}
    assert [r.get("observed") for r in rel if r["count"]] == [0.0, 0.0, 1.0]


def test_a_top_mode_that_is_always_right_fits_a_sharpening_temperature():
    t, scores = fit_temperature(mode_set([0, 0, 0]), dt_s=0.4)
    assert t < 1.0 and scores[t] < scores[1.0]


def test_the_nll_fit_keeps_a_calibrated_mass_near_one():
    # truth on the three modes in proportion to their mass 0.6 / 0.3 / 0.1: calibrated as it is
    ms = mode_set([0] * 6 + [1] * 3 + [2], n=1)
    t, scores = fit_temperature(ms, dt_s=0.4, objective="nll")
    assert 0.8 <= t <= 1.25
    t_brier, _ = fit_temperature(ms, dt_s=0.4)
    assert t_brier < t  # the brier-minFDE term rewards sharpening
