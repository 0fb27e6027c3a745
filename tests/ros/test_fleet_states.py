"""The enemy node's fleet steps (enemy_pkg.enemy_node.FleetStates): when the picture at t_k goes
out, and which UAV positions move the platforms to it.

The node hears every UAV's odometry and only the end of its mission (a content filter), so an
end status may come before or after the picture of its step: either way the UAV's position at
its last step moves no platform and the next step waits for no position of it.
"""

import numpy as np

from enemy_pkg.enemy_node import FleetStates

IDS = ["uav1", "uav2", "uav3"]


def at(k: int, i: int) -> np.ndarray:
    return np.array([100.0 * i, float(k)])


def positions(step) -> np.ndarray:
    return step[1][1]


def flown(states: FleetStates, k: int, ids=IDS):
    """Step k's positions put in order; the complete step, if the last completed one."""
    step = None
    for i, uav in enumerate(IDS):
        if uav in ids:
            step = states.put(k, uav, at(k, i)) or step
    return step


def test_a_step_is_complete_once_every_flying_uav_has_told_its_position():
    states = FleetStates(IDS)
    assert states.put(0, "uav1", at(0, 0)) is None
    assert states.put(0, "uav2", at(0, 1)) is None
    assert states.put(0, "uav3", at(0, 2)) == (0, None)  # the first: no step before
    step = flown(states, 1)
    assert step[0] == 1 and step[1][0] == 0
    np.testing.assert_array_equal(positions(step), [at(0, 0), at(0, 1), at(0, 2)])


def test_an_end_before_its_picture_leaves_that_uav_out_of_the_next_step():
    states = FleetStates(IDS)
    flown(states, 0)
    assert states.ended(1, "uav2") is None  # its status first, then the positions of step 1
    assert flown(states, 1)[0] == 1
    step = flown(states, 2, ids=("uav1", "uav3"))  # uav2 has arrived: no odometry of step 2
    np.testing.assert_array_equal(positions(step), [at(1, 0), at(1, 2)])


def test_an_end_after_its_picture_still_leaves_that_uav_out_and_the_next_step_waits_for_it():
    states = FleetStates(IDS)
    flown(states, 0)
    assert flown(states, 1)[0] == 1  # the picture of step 1 went out before uav2's end came
    assert flown(states, 2, ids=("uav1", "uav3")) is None  # waits: uav2 is flying, as far as known
    step = states.ended(1, "uav2")
    assert step[0] == 2
    np.testing.assert_array_equal(positions(step), [at(1, 0), at(1, 2)])
