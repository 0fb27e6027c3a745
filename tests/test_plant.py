"""The true unicycle (4.1) through the dynamic-extension map (4.3) flies the double integrator."""

import numpy as np

from uav_mpc.assumptions import SPEED_FLOOR
from uav_mpc.model import double_integrator
from uav_mpc.plant import UnicyclePlant


def test_unicycle_matches_the_linear_model_while_speed_stays_away_from_zero():
    dt = 0.5
    A, B = double_integrator(dt)
    rng = np.random.default_rng(0)
    plant = UnicyclePlant(np.array([1000.0, 0.0]), np.array([11.1, 16.6]))
    s = np.array([1000.0, 0.0, 11.1, 16.6])
    for _ in range(120):
        u = rng.uniform(-3, 3, 2)
        plant.step(u, dt)
        s = A @ s + B @ u
        assert abs(plant.s[3]) > 5 * SPEED_FLOOR  # the claim holds away from zero speed
    np.testing.assert_allclose(plant.position, s[:2], atol=0.05)
    np.testing.assert_allclose(plant.velocity, s[2:], atol=1e-3)


def test_braking_through_zero_speed_stays_finite_and_close_to_the_linear_model():
    # Head-on stall: full braking through v = 0, where the map (4.3) is singular.
    dt = 0.5
    A, B = double_integrator(dt)
    plant = UnicyclePlant(np.zeros(2), np.array([0.0, 20.0]))
    s = np.array([0.0, 0.0, 0.0, 20.0])
    u = np.array([0.0, -10.0])
    for _ in range(8):
        plant.step(u, dt)
        s = A @ s + B @ u
    assert np.all(np.isfinite(plant.s))
    np.testing.assert_allclose(plant.position, s[:2], atol=1e-6)  # it reverses like z'' = u does


def test_a_uav_starting_at_rest_points_at_the_given_heading():
    plant = UnicyclePlant(np.zeros(2), np.zeros(2), heading_if_still=1.0)
    plant.step(np.array([0.0, 0.0]), 1.0)
    assert plant.s[2] == 1.0 and np.all(plant.position == 0)
