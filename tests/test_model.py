"""The extended double integrator and its stacked predictions agree with step-by-step runs."""

import numpy as np
import scipy.linalg

from uav_mpc.model import (
    NU,
    NX,
    closed_loop_predictions,
    double_integrator,
    extended_model,
    open_loop_predictions,
    riccati,
)

rng = np.random.default_rng(3)


def test_discretisation_is_exact_zero_order_hold():
    dt = 0.37
    A, B = double_integrator(dt)
    Ac = np.zeros((4, 4))
    Ac[0, 2] = Ac[1, 3] = 1
    Bc = np.zeros((4, 2))
    Bc[2, 0] = Bc[3, 1] = 1
    M = scipy.linalg.expm(np.block([[Ac, Bc], [np.zeros((2, 6))]]) * dt)
    np.testing.assert_allclose(A, M[:4, :4], atol=1e-12)
    np.testing.assert_allclose(
        B, M[:4, 4:], atol=1e-12
    )  # [dt^2/2; dt], not the thesis's garbled B


def simulate_steps(model, x0, dus, ws, K=None, gs=None):
    """Roll the extended model forward one step at a time: states x_1..x_N and increments."""
    x, xs, applied = x0.copy(), [], []
    for k in range(len(ws)):
        du = dus[k] if K is None else -K @ x + gs[k]
        applied.append(du)
        x = model.A @ x + model.B @ du + model.D @ ws[k]
        xs.append(x)
    return np.concatenate(xs), np.concatenate(applied)


def test_open_loop_predictions_match_simulation():
    model, N = extended_model(0.5, disturbance_bound=2.0), 12
    pr = open_loop_predictions(model, N)
    e0, dU, W = rng.normal(size=NX) * 50, rng.normal(size=N * NU), rng.uniform(-1, 1, N * NU)
    E, _ = simulate_steps(model, e0, dU.reshape(N, NU), W.reshape(N, NU))
    np.testing.assert_allclose(pr.Te @ e0 + pr.Se @ dU + pr.We @ W, E, rtol=1e-10, atol=1e-8)


def test_closed_loop_predictions_match_simulation_of_the_feedback_law():
    model, N = extended_model(0.2, disturbance_bound=1.0), 10
    K, _ = riccati(model, 1.0, 10.0)
    pr = closed_loop_predictions(model, K, N)
    e0, G, W = rng.normal(size=NX) * 50, rng.normal(size=N * NU), rng.uniform(-1, 1, N * NU)
    E, dU = simulate_steps(model, e0, None, W.reshape(N, NU), K, G.reshape(N, NU))
    np.testing.assert_allclose(pr.Te @ e0 + pr.Se @ G + pr.We @ W, E, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(pr.Tu @ e0 + pr.Su @ G + pr.Wu @ W, dU, rtol=1e-10, atol=1e-8)


def test_open_loop_propagation_option_ignores_the_feedback_for_the_disturbance():
    model, N = extended_model(0.5, disturbance_bound=1.0), 8
    K, _ = riccati(model, 1.0, 1.0)
    cl, ol = closed_loop_predictions(model, K, N, feedback=False), open_loop_predictions(model, N)
    np.testing.assert_allclose(cl.We, ol.We)
    assert not cl.Wu.any()


def test_riccati_gain_stabilises_and_solves_the_dare():
    model = extended_model(0.5)
    K, P = riccati(model, 1.0, 1.0)
    assert np.max(np.abs(np.linalg.eigvals(model.A - model.B @ K))) < 1
    A, B = model.A, model.B
    Q = model.C.T @ model.C
    residual = (
        A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(np.eye(2) + B.T @ P @ B, B.T @ P @ A) + Q - P
    )
    assert np.max(np.abs(residual)) < 1e-5 * np.max(np.abs(P))
