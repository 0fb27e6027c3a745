"""Which other UAVs a fleet planner's step waits for (planner_pkg.fleet_link.awaited).

A step is planned with every other flying UAV's plan of the step before, as the headless
fleet's planners are handed them; in lockstep the wait has no wall-time bound, so it must end
on what the planner hears: the plan itself, a later plan of that UAV (it skipped the step
before), its end, or this planner's own missed step (the simulator moved on at its
step_timeout).
"""

import numpy as np

from planner_pkg.fleet_link import awaited
from uav_mpc.planners.rows.separation import NeighbourPlan

DT_NS = 200_000_000  # 0.2 s


def told(*steps: int) -> dict[int, NeighbourPlan]:
    """A UAV's plans as a planner keeps them: its start (stamp -1) and one plan per step told."""
    return {t: NeighbourPlan("uav", t * 0.2, 0.2, np.zeros((1, 2)), 60.0, 20.0)
            for t in (-1, *(k * DT_NS for k in steps))}


def test_a_step_waits_for_each_uav_without_its_plan_of_the_step_before():
    plans = {1: told(0, 1, 2), 2: told(0, 1), 3: told(0)}
    assert awaited(plans, 3 * DT_NS, DT_NS, told=2 * DT_NS) == [2, 3]


def test_a_step_goes_once_every_plan_of_the_step_before_is_in():
    plans = {1: told(0, 1, 2), 2: told(0, 1, 2)}
    assert awaited(plans, 3 * DT_NS, DT_NS, told=2 * DT_NS) == []


def test_a_uav_that_told_a_later_plan_skipped_the_step_before_and_is_not_waited_for():
    # uav 2's plan of step 2 never comes: it planned step 3 (plans of a publisher come in order)
    plans = {1: told(0, 1, 2), 2: told(0, 1, 3)}
    assert awaited(plans, 3 * DT_NS, DT_NS, told=2 * DT_NS) == []


def test_a_uav_that_left_the_mission_is_not_waited_for():
    assert awaited({1: told(0, 1, 2)}, 3 * DT_NS, DT_NS, told=2 * DT_NS) == []


def test_a_planner_that_did_not_tell_the_step_before_waits_for_nobody():
    # the simulator moved on without its command: the others may have missed that step too
    plans = {1: told(0, 1), 2: told(0, 1)}
    assert awaited(plans, 3 * DT_NS, DT_NS, told=1 * DT_NS) == []
    assert awaited(plans, 3 * DT_NS, DT_NS, told=None) == []  # first step, or restarted
    assert awaited(plans, 3 * DT_NS, DT_NS, told=2 * DT_NS) == [1, 2]
