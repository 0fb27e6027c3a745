"""Runtime goals (uav_mpc.goals): a target inside a range is refused with the reason; clearance."""

import numpy as np

from uav_mpc.goals import clearance, goal_rejection
from uav_mpc.planners import EnemyObservation

SITE = EnemyObservation("inner-1", np.array([2500.0, 3000.0]), 300.0, 0.0)


def test_a_target_outside_every_range_is_accepted():
    assert goal_rejection(np.array([2500.0, 3400.0]), 25.0, [SITE]) is None


def test_a_target_inside_a_range_is_refused_naming_the_platform_and_distances():
    reason = goal_rejection(np.array([2600.0, 3000.0]), 25.0, [SITE])
    assert (
        "inside the range of platform inner-1" in reason
        and "300.0 m" in reason
        and "100.0 m" in reason
    )


def test_non_finite_targets_and_bad_radii_are_refused():
    assert goal_rejection(np.array([np.nan, 0.0]), 25.0, []).startswith("target: expected finite")
    assert goal_rejection(np.array([0.0, 0.0]), 0.0, []).startswith("radius: expected")


def test_clearance_is_distance_minus_true_range_over_the_nearest_platform():
    centres = np.array([[0.0, 0.0], [1000.0, 0.0]])
    assert clearance(np.array([300.0, 0.0]), centres, np.array([250.0, 400.0])) == 50.0
    assert clearance(np.array([300.0, 0.0]), np.zeros((0, 2)), np.zeros(0)) == float("inf")
