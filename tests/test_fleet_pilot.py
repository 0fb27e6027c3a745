"""The per-UAV fleet step both the headless fleet and a ROS planner call: separation from the
others' plans, the agreed arrival time and the pace it sets, what the UAV tells the others."""

import numpy as np
import pytest
from conftest import SCENARIOS

from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.rows.separation import NeighbourPlan
from uav_mpc.scenario import load_scenario


def pilot(i=1, mode="nominal"):
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    planner = make_planner(mode, PlannerSetup.from_scenario(s.member(i)))
    return s, FleetPilot(s, i, planner)


def state(s, i):
    u = s.members[i]
    return np.concatenate([u.position, u.velocity, np.zeros(2)])


def test_a_pilot_keeps_separation_from_a_plan_across_its_path_and_tells_its_own_plan():
    s, p = pilot()
    x = state(s, 1)
    heading = s.members[1].velocity / np.hypot(*s.members[1].velocity)
    blocker = x[:2] + 200.0 * heading  # a UAV holding a point 200 m ahead
    other = NeighbourPlan("uav1", 0.0, s.planner.dt, np.tile(blocker, (11, 1)), 0.0, 0.0)
    plan = p.plan(0.0, x, [], None, [other])
    assert plan.status in ("optimal", "deadline")
    assert np.min(np.hypot(*(plan.path - blocker).T)) >= 60.0 - 1e-6
    assert p.separation.neighbours[0].ahead  # uav1 ranks before uav2
    told = p.latest
    assert told.id == "uav2" and told.t == 0.0 and np.allclose(told.path[0], x[:2])
    assert np.allclose(told.path[1:], plan.path) and told.remaining > 0


def test_pilots_told_the_same_plans_agree_on_the_arrival_time_and_the_early_ones_slow_down():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    pilots = [pilot(i)[1] for i in range(3)]
    # uav3 is far behind: 3 km more to fly than the others
    far = NeighbourPlan("uav3", 0.0, s.planner.dt, s.members[2].position[None], 60.0, 20.0,
                        remaining=pilots[2].latest.remaining + 3000.0)
    told = [pilots[0].latest, pilots[1].latest, far]
    for i in (0, 1):
        pilots[i].plan(0.0, state(s, i), [], None, told)
    assert pilots[0].agreed == pytest.approx(pilots[1].agreed)
    assert pilots[0].agreed == pytest.approx(far.remaining / 60.0)
    cap = pilots[0].pace.cap
    assert cap is not None and cap < 60.0
    assert cap == pytest.approx(max(pilots[0].remaining(told[0]) / pilots[0].agreed, 12.0))


def test_a_pilot_refuses_plans_of_uavs_the_scenario_does_not_have():
    s, p = pilot()
    rogue = NeighbourPlan("uav9", 0.0, s.planner.dt, np.zeros((1, 2)), 60.0, 20.0)
    with pytest.raises(ValueError, match="uav9"):
        p.plan(0.0, state(s, 1), [], None, [rogue])
