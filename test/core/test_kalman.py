"""The Kalman baselines on hand-made tracks with exact expected positions."""

import numpy as np
import pytest

from crossmodal_ros.core.kalman_ctrv import kalman_ctrv_forecast
from crossmodal_ros.core.kalman_cv import ADAPTIVE_MEAS_FLOOR_M, history_meas_std_m, kalman_cv_forecast
from crossmodal_ros.core.kalman_noise import (
    CtrvNoise,
    CtrvNoiseByClass,
    CvNoise,
    CvNoiseByClass,
    KalmanNoiseConfig,
    load_kalman_noise,
    noise_table,
)
from crossmodal_ros.core.predictor import BASELINE_PREDICTORS, baseline_predictor

DT = 0.4
T_OBS = 5
STEPS = 10
PAST_T = np.arange(T_OBS) * DT
FUTURE_T = (T_OBS - 1) * DT + (np.arange(STEPS) + 1) * DT
FORECASTS = {"kalman_cv": (kalman_cv_forecast, CvNoiseByClass()),
             "kalman_ctrv": (kalman_ctrv_forecast, CtrvNoiseByClass())}


def line(t):
    return np.stack([1.0 + 3.0 * t, 2.0 - 1.0 * t], axis=-1)


def circle(t, radius=10.0, yaw_rate=0.3, phase=2.0):
    return np.stack([radius * np.cos(phase + yaw_rate * t), radius * np.sin(phase + yaw_rate * t)], axis=-1)


@pytest.mark.parametrize("name", sorted(FORECASTS))
def test_straight_constant_speed_track_is_predicted_exactly(name):
    fn, noise = FORECASTS[name]
    pred = fn(line(PAST_T)[None], np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS, noise)
    assert pred.shape == (1, 1, STEPS, 2)
    np.testing.assert_allclose(pred[0, 0], line(FUTURE_T), atol=1e-5)
    np.testing.assert_allclose(pred[0, 0, -1], [1.0 + 3.0 * 5.6, 2.0 - 5.6], atol=1e-5)


@pytest.mark.parametrize("name", sorted(FORECASTS))
def test_a_gap_in_the_track_keeps_the_straight_line_exact(name):
    fn, noise = FORECASTS[name]
    valid = np.array([[True, False, True, True, False]])  # last step missing too
    pred = fn(line(PAST_T)[None], valid, np.array([3]), DT, STEPS, noise)
    np.testing.assert_allclose(pred[0, 0], line(FUTURE_T), atol=1e-5)


def test_circle_at_constant_turn_rate_is_predicted_exactly_by_ctrv():
    pred = kalman_ctrv_forecast(circle(PAST_T)[None], np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS,
                                CtrvNoiseByClass())
    np.testing.assert_allclose(pred[0, 0], circle(FUTURE_T), atol=1e-5)


def test_circle_is_not_predicted_exactly_by_cv():
    pred = kalman_cv_forecast(circle(PAST_T)[None], np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS,
                              CvNoiseByClass())
    assert np.linalg.norm(pred[0, 0, -1] - circle(FUTURE_T)[-1]) > 1.0


def test_circle_through_heading_plus_minus_pi_is_predicted_exactly():
    t = PAST_T
    pred = kalman_ctrv_forecast(circle(t, phase=np.pi / 2 - 0.3)[None], np.ones((1, T_OBS), bool), np.array([0]),
                                DT, STEPS, CtrvNoiseByClass())  # heading crosses +-pi in the window
    np.testing.assert_allclose(pred[0, 0], circle(FUTURE_T, phase=np.pi / 2 - 0.3), atol=1e-5)


@pytest.mark.parametrize("name", sorted(FORECASTS))
def test_one_valid_position_stands_still_and_none_is_nan(name):
    fn, noise = FORECASTS[name]
    xy = np.zeros((2, T_OBS, 2))
    xy[0, 2] = [4.0, -1.0]
    valid = np.zeros((2, T_OBS), bool)
    valid[0, 2] = True
    pred = fn(xy, valid, np.array([0, 0]), DT, STEPS, noise)
    np.testing.assert_allclose(pred[0, 0], np.tile([4.0, -1.0], (STEPS, 1)), atol=1e-6)
    assert np.isnan(pred[1]).all()


def test_larger_process_noise_follows_a_late_turn_more():
    # straight along x, then the last two observations step sideways: more acceleration noise
    # trusts them more, so the forecast moves further sideways
    xy = line(PAST_T)
    xy[3:, 1] += [0.5, 1.5]
    low = CvNoiseByClass(car=CvNoise(accel_psd_m2ps3=0.01, meas_std_m=0.5))
    high = CvNoiseByClass(car=CvNoise(accel_psd_m2ps3=100.0, meas_std_m=0.5))
    y_low = kalman_cv_forecast(xy[None], np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS, low)[0, 0, -1, 1]
    y_high = kalman_cv_forecast(xy[None], np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS, high)[0, 0, -1, 1]
    base = line(FUTURE_T)[-1, 1]
    assert y_high - base > y_low - base > 0.0


def test_noise_table_picks_each_agents_class():
    noise = CtrvNoiseByClass(pedestrian=CtrvNoise(0.5, 0.05, 0.1), car=CtrvNoise(2.0, 0.3, 0.2))
    meas, proc = noise_table(noise, np.array([3, 0, 99]))  # pedestrian, car, out of range -> unknown
    np.testing.assert_allclose(meas, [0.1, 0.2, CtrvNoise().meas_std_m])
    np.testing.assert_allclose(proc[:2], [[0.5, 0.05], [2.0, 0.3]])


def test_noise_file_round_trip(tmp_path):
    import yaml

    path = tmp_path / "noise.yaml"
    path.write_text(yaml.safe_dump({"kalman_cv": {"bus": {"accel_psd_m2ps3": 0.25, "meas_std_m": 0.3}},
                                    "fit": {"data": "x"}}))
    cfg = load_kalman_noise(path)
    assert cfg.kalman_cv.bus == CvNoise(0.25, 0.3)
    assert cfg.kalman_cv.car == CvNoise()
    assert isinstance(cfg, KalmanNoiseConfig)


def test_noise_file_rejects_unknown_keys(tmp_path):
    path = tmp_path / "noise.yaml"
    path.write_text("kalman_cv:\n  car:\n    accel_psd: 1.0\n")
    with pytest.raises(ValueError, match="accel_psd"):
        load_kalman_noise(path)


def test_the_shipped_noise_file_loads():
    from crossmodal_ros.core.kalman_noise import DEFAULT_NOISE_FILE

    assert DEFAULT_NOISE_FILE.is_file()
    cfg = load_kalman_noise()
    assert cfg.kalman_cv.pedestrian.meas_std_m > 0 and cfg.fit["data"].endswith("corpus_v2/train")


@pytest.mark.parametrize("name", BASELINE_PREDICTORS)
def test_every_baseline_is_a_predictor_by_name(name):
    from crossmodal_ros.core.types import AgentHistory, Window

    agents = AgentHistory(track_ids=np.array([7]), class_ids=np.array([0]), past_xy_m=line(PAST_T)[None],
                          past_yaw_rad=np.zeros((1, T_OBS)), past_valid=np.ones((1, T_OBS), bool),
                          extent_m=np.ones((1, 3)), z_m=np.zeros(1), neighbor_idx=-np.ones((1, 1), np.int64))
    T = np.array([[0.0, -1.0, 10.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # window frame rotated 90 deg, shifted
    window = Window(stamp_ns=5, step_stamps_ns=np.arange(T_OBS), dt_s=DT, odom_frame_id="odom",
                    T_odom_from_window=T, ego_xyyaw_in_window=np.zeros((T_OBS, 3)), agents=agents, clouds=(),
                    images=(), labels=(), T_ego_from_lidar=np.eye(4), camera=None)
    pred = baseline_predictor(name).step(window, "lidar")
    assert pred.backend == name and pred.trajectories.shape == (1, 1, STEPS, 2)
    end = line(FUTURE_T)[-1]
    np.testing.assert_allclose(pred.trajectories[0, 0, -1], [10.0 - end[1], end[0]], atol=1e-4)


def test_constant_velocity_jacobian_is_exact():
    """The CV model's analytic Jacobian (the filter's fast path) equals central differences."""
    from crossmodal_ros.core.kalman_cv import MODEL
    from crossmodal_ros.core.kalman_filter import numerical_jacobian

    rng = np.random.default_rng(0)
    x, dt = rng.normal(size=(7, 4)), rng.uniform(0.1, 1.0, 7)
    np.testing.assert_allclose(MODEL.jacobian(x, dt), numerical_jacobian(lambda s: MODEL.propagate(s, dt), x),
                               atol=1e-8)


def test_cv_init_jacobian_is_the_numerical_one():
    from crossmodal_ros.core.kalman_cv import MODEL as CV
    from crossmodal_ros.core.kalman_filter import numerical_jacobian

    rng = np.random.default_rng(4)
    xy = rng.normal(scale=20.0, size=(16, 2, 2))
    t_s = np.stack([np.zeros(16), rng.uniform(0.4, 1.6, 16)], axis=1)
    numerical = numerical_jacobian(lambda m: CV.init(m.reshape(-1, 2, 2), t_s), xy.reshape(16, -1))
    np.testing.assert_allclose(CV.init_jacobian(xy, t_s), numerical, atol=1e-6)


def test_history_meas_std_from_second_differences_exactly():
    """Noise (0, a, 0, -a, 0) on a straight track: second differences -2a, 0, 2a, so the mean square
    per axis is 4a^2/3 = 6 s^2 with q = 0, i.e. s = a sqrt(2) / 3."""
    a = 0.3
    past = line(PAST_T)[None].copy()
    past[0, :, 0] += [0.0, a, 0.0, -a, 0.0]
    s = history_meas_std_m(past, np.ones((1, T_OBS), bool), DT, np.zeros(1), np.array([0.5]))
    np.testing.assert_allclose(s, [a * np.sqrt(2.0) / 3.0])


def test_history_meas_std_subtracts_process_noise_and_clips():
    """The acceleration's share (2/3) q dt^3 comes off; a clean track gets the floor, a noisier one
    the cap, and one with fewer than two observed triples keeps the cap."""
    a = 0.3
    noisy = line(PAST_T).copy()
    noisy[:, 0] += [0.0, a, 0.0, -a, 0.0]
    q = 6.0 * (a * np.sqrt(2.0) / 3.0) ** 2 / (2.0 / 3.0 * DT ** 3) / 2.0  # half the mean square is noise
    past = np.stack([noisy, noisy, line(PAST_T), noisy])
    valid = np.ones((4, T_OBS), bool)
    valid[3, 2] = False  # one triple left
    s = history_meas_std_m(past, valid, DT, np.array([q, 0.0, 0.0, 0.0]), np.array([0.5, 0.1, 0.5, 0.5]))
    np.testing.assert_allclose(s, [a / 3.0, 0.1, ADAPTIVE_MEAS_FLOOR_M, 0.5])


def test_adaptive_cv_follows_a_clean_accelerating_track_more_closely():
    """On a noise-free track at constant acceleration the fixed filter (0.2 m noise) lags; the
    adaptive one, which measures almost no noise, ends nearer the true position."""
    t_all = np.concatenate([PAST_T, FUTURE_T])
    xy = np.stack([2.0 * t_all + 0.5 * 0.5 * t_all ** 2, np.zeros_like(t_all)], axis=-1)
    past, end = xy[None, :T_OBS], xy[-1]
    noise = CvNoiseByClass()
    fixed, adaptive = (kalman_cv_forecast(past, np.ones((1, T_OBS), bool), np.array([0]), DT, STEPS, noise, floor_m)
                       for floor_m in (0.0, ADAPTIVE_MEAS_FLOOR_M))
    assert np.linalg.norm(adaptive[0, 0, -1] - end) < np.linalg.norm(fixed[0, 0, -1] - end) - 0.1


def test_the_specialised_cv_filter_equals_the_generic_loop():
    """Random tracks with gaps, single observations, empty agents and NaN positions: the same states
    and last steps as ``filter_window`` with ``ConstantVelocityModel`` (to rounding)."""
    from crossmodal_ros.core.kalman_cv import MODEL, filter_window_cv
    from crossmodal_ros.core.kalman_filter import filter_window

    rng = np.random.default_rng(1)
    for _ in range(60):
        a, t = int(rng.integers(1, 40)), int(rng.integers(1, 9))
        xy = np.cumsum(rng.normal(size=(a, t, 2)) * rng.uniform(0.01, 3), axis=1)
        valid = rng.random((a, t)) < rng.uniform(0.2, 1)
        xy[rng.random((a, t)) < 0.05] = np.nan
        r, q = rng.uniform(0.005, 0.5, a), rng.uniform(0.01, 5, a)
        want, _, want_last = filter_window(MODEL, xy, valid, DT, r, q[:, None])
        got, got_last = filter_window_cv(xy, valid, DT, r, q)
        np.testing.assert_array_equal(got_last, want_last)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
