"""The corrected Kalman filter (Appendix A) converges on a known trajectory."""

import numpy as np

from uav_mpc.estimator import StateEstimator
from uav_mpc.model import extended_model


def fly(est, steps, meas_std, rng, x_true, model):
    errors = []
    for k in range(steps):
        du = np.array([np.sin(0.1 * k), np.cos(0.07 * k)]) * 0.5
        x_true = model.A @ x_true + model.B @ du
        est.predict(du)
        est.update(x_true[:2] + rng.normal(0, meas_std, 2), stamp=(k + 1) * model.dt)
        errors.append(est.x - x_true)
    return np.array(errors), x_true


def test_filter_recovers_an_unknown_velocity_from_noisy_positions():
    rng, model = np.random.default_rng(1), extended_model(0.5)
    x_true = np.array([0.0, 0.0, 20.0, -10.0, 0.0, 0.0])
    prior = x_true.copy()
    prior[2:4] = 0.0  # the filter starts 22 m/s off in velocity
    est = StateEstimator(0.5, prior, process_std=0.0, measurement_std=5.0)
    errors, _ = fly(est, 200, 5.0, rng, x_true, model)
    assert np.linalg.norm(errors[0, 2:4]) > 10
    assert np.linalg.norm(errors[-50:, 2:4], axis=1).max() < 1.0  # m/s
    assert np.linalg.norm(errors[-50:, :2], axis=1).mean() < 5.0  # better than one raw fix
    assert np.all(np.diag(est.P) >= 0)


def test_zero_noise_scenario_still_runs_the_filter_with_its_floor():
    rng, model = np.random.default_rng(2), extended_model(0.2)
    x_true = np.array([10.0, 5.0, 3.0, 4.0, 0.0, 0.0])
    est = StateEstimator(0.2, x_true, process_std=0.0, measurement_std=0.0)
    errors, _ = fly(est, 50, 0.0, rng, x_true, model)
    assert np.abs(errors).max() < 1e-6
    assert np.all(np.linalg.eigvalsh(est.P) > -1e-12) and est.P[0, 0] > 0


def test_bad_measurements_are_skipped_and_the_filter_predicts_only():
    est = StateEstimator(0.5, np.zeros(6), 1.0, 1.0)
    est.predict(np.zeros(2))
    before = est.x
    assert not est.update(np.array([np.nan, 1.0]), stamp=0.5)
    assert not est.update(np.array([np.inf, 1.0]), stamp=0.5)
    np.testing.assert_array_equal(est.x, before)
    assert est.update(np.array([1.0, 1.0]), stamp=1.0)
    assert not est.update(np.array([2.0, 2.0]), stamp=0.5)  # out of order
    assert est.skipped == 3
