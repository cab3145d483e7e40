"""ADE/FDE/SR/CV on hand-made cases with exact values."""

import json
import math

import numpy as np

from crossmodal_ros.core.constant_velocity import constant_velocity_forecast
from crossmodal_ros.metrics.displacement import best_of_n, displacement_errors, interpolate_at
from crossmodal_ros.metrics.success_rate import success_rate, success_rate_curve
from crossmodal_ros.metrics.tables import results_to_markdown, summarize

DT = 0.4


def linear_error_case():
    """Prediction error grows by 1 m per step along x: error at step i (0-based) is i + 1."""
    t = 10
    gt = np.zeros((1, t, 2))
    pred = np.zeros((1, 1, t, 2))
    pred[0, 0, :, 0] = np.arange(1, t + 1)
    return pred, gt


def test_interpolation_at_one_second():
    traj = np.zeros((10, 2))
    traj[:, 0] = np.arange(10) * 2.0  # step i at (i+1) * 0.4 s
    # 1.0 s is 2.5 steps from t=0 -> index 1.5: halfway between 2.0 and 4.0
    assert math.isclose(interpolate_at(traj, DT, 1.0)[0], 3.0)
    assert math.isclose(interpolate_at(traj, DT, 4.0)[0], 18.0)
    assert math.isclose(interpolate_at(traj, DT, 2.0)[0], 8.0)


def test_ade_fde_exact_values():
    pred, gt = linear_error_case()
    ade, fde = displacement_errors(pred, gt, DT)
    # FDE@1s: error interpolated between 2 (step 2) and 3 (step 3) -> 2.5
    assert np.allclose(fde[0, 0], [2.5, 5.0, 7.5, 10.0])
    # ADE@1s = mean(1, 2, 2.5); @2s = mean(1..5); @3s = mean(1..7, 7.5); @4s = mean(1..10)
    assert np.allclose(ade[0, 0], [(1 + 2 + 2.5) / 3, 3.0, (28 + 7.5) / 8, 5.5])


def test_best_of_n_by_ade_at_4s():
    gt = np.zeros((1, 10, 2))
    pred = np.zeros((1, 2, 10, 2))
    pred[0, 0, :, 0] = 1.0  # ADE@4s 1, FDE@4s 1
    pred[0, 1, :9, 0] = 0.0
    pred[0, 1, 9, 0] = 5.0  # ADE@4s 0.5, FDE@4s 5 -> chosen by ADE although its FDE is worse
    ade, fde = displacement_errors(pred, gt, DT)
    min_ade, min_fde, idx = best_of_n(ade, fde)
    assert idx[0] == 1 and math.isclose(min_ade[0, -1], 0.5) and math.isclose(min_fde[0, -1], 5.0)


def test_success_rate_either_side_of_threshold():
    fde = np.array([0.999999, 1.000001, 1.0, 2.5])
    assert success_rate(fde, 1.0) == 0.25  # strict: exactly 1.0 is not a success
    assert success_rate(fde, 1.0000015) == 0.75
    eps, rate = success_rate_curve(fde, 5.0, 11)
    assert rate[0] == 0.0 and rate[-1] == 1.0 and np.all(np.diff(rate) >= 0)


def test_summary_layout():
    pred, gt = linear_error_case()
    ade, fde = displacement_errors(pred, gt, DT)
    a, f, _ = best_of_n(ade, fde)
    cell = summarize(a, f, "bev")
    assert set(cell["minADE"]) == {"1s", "2s", "3s", "4s"} and set(cell["SR"]) == {"1.0m", "1.5m", "2.0m"}
    assert cell["count"] == 1 and cell["minFDE"]["4s"] == 10.0
    results = {"full": {"N=1": {"bev": cell}}, "constant_velocity": {"N=1": {"bev": cell}}}
    json.dumps(results)
    assert "| full | 1 |" in results_to_markdown(results)


def test_constant_velocity():
    past = np.array([[[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]],
                     [[0, 0], [1, 1], [2, 2], [0, 0], [0, 0]],
                     [[5, 5], [0, 0], [0, 0], [0, 0], [0, 0]],
                     [[0, 0]] * 5], dtype=np.float32)
    valid = np.array([[1, 1, 1, 1, 1], [1, 0, 1, 0, 0], [1, 0, 0, 0, 0], [0, 0, 0, 0, 0]], dtype=bool)
    out = constant_velocity_forecast(past, valid, DT, 10)
    assert out.shape == (4, 1, 10, 2)
    assert np.allclose(out[0, 0, :, 0], 4 + np.arange(1, 11)) and np.allclose(out[0, 0, :, 1], 0)
    # last two valid: step 0 (0,0) and step 2 (2,2): 1 unit/step; last valid step 2 is 2 steps before the end
    assert np.allclose(out[1, 0, 0], [5.0, 5.0])
    assert np.allclose(out[2, 0], 5.0)  # single observation: stays
    assert np.isnan(out[3]).all()
