"""The Kalman noise fit on hand-made tracks: the ratio search and the closed-form measurement noise."""

import numpy as np

from crossmodal_ros.core.kalman_cv import MODEL as CV_MODEL
from crossmodal_ros.tools.fit_kalman import fde4, fit

DT = 0.4


def straight_agents(n, meas_std, seed=0, cls=0):
    rng = np.random.default_rng(seed)
    t_past = (np.arange(5) - 4) * DT
    t_fut = (np.arange(10) + 1) * DT
    vel = rng.uniform(2, 10, (n, 1, 2))
    past = vel * t_past[None, :, None] + rng.normal(0, meas_std, (n, 5, 2))
    return {"past": past, "valid": np.ones((n, 5), bool), "future": vel * t_fut[None, :, None],
            "class_ids": np.full(n, cls), "dt_s": DT}


def test_the_forecast_depends_only_on_the_noise_ratio():
    agents = straight_agents(50, 0.1)
    a = fde4(CV_MODEL, agents, np.array([0.5]), meas_std=1.0)
    b = fde4(CV_MODEL, agents, np.array([0.5 * 0.04]), meas_std=0.2)  # same q / r^2
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)


def test_fit_recovers_the_measurement_noise_of_noisy_constant_velocity_tracks():
    agents = straight_agents(1000, 0.3)
    out = fit(agents, min_agents=50, cv_ratios=(1e-5, 1e-2, 1.0), ctrv_accel_ratios=(1e-5, 1.0),
              ctrv_yaw_ratios=(1e-5, 1.0))
    car = out["kalman_cv"]["car"]
    # truly constant velocity: the smallest acceleration noise wins, and the innovations then give r
    assert car["accel_psd_m2ps3"] / car["meas_std_m"] ** 2 <= 1e-2 * 1.001  # not the large ratio
    np.testing.assert_allclose(car["meas_std_m"], 0.3, rtol=0.15)
    assert out["kalman_cv"]["pedestrian"] == out["kalman_cv"]["car"]  # no pedestrians: pooled values
    assert "kalman_cv/pedestrian" in out["fit"]["pooled_for"]
