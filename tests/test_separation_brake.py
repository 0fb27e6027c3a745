"""A fleet plan ends where it can still brake off every other UAV's disc, and a UAV whose
planner falls silent flies its committed trajectory (certified prefix, then escape), not its
plan's tail and a straight line."""

import numpy as np
import pytest
from conftest import SCENARIOS

from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner
from uav_mpc.planners.rows.separation import (
    BRAKE_TIMES_S,
    REACH_FRACTION,
    NeighbourPlan,
    PlanStack,
)
from uav_mpc.scenario import load_scenario

MODES = ("nominal", "closed_loop", "minmax")


def head_on(mode, distance, closing_speed):
    """UAV uav2 at 60 m/s on its line to the target; uav1's plan comes down that line at it."""
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    planner = make_planner(mode, PlannerSetup.from_scenario(s.member(1), time_budget=60.0))
    pilot = FleetPilot(s, 1, planner)
    u = s.members[1]
    h = (pilot.targets["uav2"] - u.position) / np.hypot(*(pilot.targets["uav2"] - u.position))
    x = np.concatenate([u.position, 60.0 * h, np.zeros(2)])
    dt = s.planner.dt
    path = x[:2] + distance * h + np.outer(dt * np.arange(s.planner.horizon + 1),
                                            -closing_speed * h)
    other = NeighbourPlan("uav1", 0.0, dt, path, 60.0, 20.0)
    return s, planner, pilot, x, other


@pytest.mark.parametrize("mode", MODES)
def test_a_plan_flying_at_a_disc_ends_where_braking_still_keeps_it_out(mode):
    s, planner, pilot, x, other = head_on(mode, 450.0, 30.0)
    plan = pilot.plan(0.0, x, [], None, [other])
    assert plan.status == "optimal"
    sep = planner.rows["separation"]
    N, dt = s.planner.horizon, s.planner.dt
    times = dt * np.arange(1, N + 1)
    radius = sep.radii(PlanStack.of(pilot.separation.neighbours[:1]), times, None)[0, -1]
    end = planner._tail[-1]  # the plan's state x_N
    centre = other.positions(times[-1:])[0]
    drift = (other.positions(times[-1:] + dt)[0] - centre) / dt
    n = (end[:2] - centre) / np.hypot(*(end[:2] - centre))
    closing = max(-(n @ (end[2:4] - drift)), 0.0)
    gap = np.hypot(*(end[:2] - centre)) - radius
    a_b = REACH_FRACTION * s.members[1].accel_max
    # the tangents at the closing speeds a_b T bound the stopping distance within (dv)^2 / 8a
    spacing = a_b * max(np.diff(BRAKE_TIMES_S), default=0.0)
    assert closing > 20.0  # it still flies at the disc ...
    assert gap >= closing ** 2 / (2 * a_b) - spacing ** 2 / (8 * a_b) - 1e-6  # ... and can stop


def fly(x, inputs, dt, seconds):
    """Positions (K, 2) m flying ``inputs`` (M, 2) m/s^2 from x, then zero acceleration."""
    p, v, out = x[:2].copy(), x[2:4].copy(), []
    for k in range(int(round(seconds / dt))):
        u = inputs[k] if k < len(inputs) else np.zeros(2)
        v_next = v + dt * u
        p, v = p + 0.5 * dt * (v + v_next), v_next
        out.append(p)
    return np.array(out)


@pytest.mark.parametrize("mode", MODES)
def test_a_silent_planner_leaves_a_tail_that_outruns_the_pursuers_reach(mode):
    s = load_scenario(SCENARIOS / "thesis-7.1.yaml")  # its route: the safety filter is on
    pursuer = EnemyObservation("middle-2", np.array([2200.0, 1700.0]), 250.0, reach_speed=20.0,
                               speed_max=20.0)
    x = np.array([1900.0, 1400.0, 50.0, 30.0, 0.0, 0.0])  # 170 m from its range, closing
    planner = make_planner(mode, PlannerSetup.from_scenario(s, time_budget=60.0))
    plan = planner.plan(x, [pursuer])
    tail = planner.committed_inputs(plan)
    assert np.allclose(tail[0], plan.u) and len(tail) > len(plan.inputs)
    assert np.all(np.abs(tail) <= s.uav.accel_max)  # the simulator refuses a tail outside
    dt = s.planner.dt
    t = dt * np.arange(1, int(20.0 / dt) + 1)

    def reach_gap(path):  # outside the disc every pursuer motion within its top speed stays in
        return float((np.hypot(*(path - pursuer.position).T) - 250.0 - 20.0 * t).min())

    assert reach_gap(fly(x, tail, dt, 20.0)) > 0.0
    assert reach_gap(fly(x, plan.inputs, dt, 20.0)) < 0.0  # the plan's tail, then straight on
