"""The QP solver is a planner-level switch that does not change the plan."""

import numpy as np
import pytest

from uav_mpc.bench import record_states
from uav_mpc.planners import PlannerSetup, make_planner

# Formulations are compared on the same problems: no step cut at a deadline on a loaded machine.
BUDGET_S = 60.0


@pytest.fixture(scope="module")
def mission(scenario):
    s = scenario("thesis-7.1")
    return s, record_states(s, 30)


@pytest.mark.parametrize("N", [5, 10, 20])
@pytest.mark.parametrize("mode", ["nominal", "closed_loop"])
def test_daqp_and_clarabel_give_the_same_first_inputs(mission, mode, N):
    s, states = mission
    daqp = make_planner(
        mode, PlannerSetup.from_scenario(s, horizon=N, solver="daqp", time_budget=BUDGET_S)
    )
    clarabel = make_planner(
        mode, PlannerSetup.from_scenario(s, horizon=N, solver="clarabel", time_budget=BUDGET_S)
    )
    for st in states:
        a, b = daqp.plan(*st), clarabel.plan(*st)
        assert a.status == b.status
        assert np.max(np.abs(a.u - b.u)) <= 1e-5


def test_minmax_tau_qp_bound_does_not_depend_on_the_qp_solver(mission):
    s, states = mission
    daqp = make_planner(
        "minmax", PlannerSetup.from_scenario(s, horizon=5, solver="daqp", time_budget=BUDGET_S)
    )
    clarabel = make_planner(
        "minmax", PlannerSetup.from_scenario(s, horizon=5, solver="clarabel", time_budget=BUDGET_S)
    )
    for st in states[::5]:
        a, b = daqp.plan(*st), clarabel.plan(*st)
        assert a.status == b.status == "optimal"
        assert abs(a.cost - b.cost) <= 1e-3 * b.cost
