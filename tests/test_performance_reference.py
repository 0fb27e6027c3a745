"""The fast planners solve the same problems as the cvxpy reference formulations.

The states are the planner inputs of a thesis-7.1 flight, as the benchmark replays them.
"""

import numpy as np
import pytest

from uav_mpc.baselines import ACCURATE, CvxpyFresh, CvxpyLoops
from uav_mpc.bench import record_states
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.qp import MODELS_KEPT, QpWorkspace, solve_qp

# Formulations are compared on the same problems: no step cut at a deadline on a loaded machine.
BUDGET_S = 60.0

TOL = 1e-5  # m/s^2 on the first input


@pytest.fixture(scope="module")
def mission(scenario):
    s = scenario("thesis-7.1")
    return s, record_states(s, 30)


def planner(s, mode, N, **kw):
    """The planner on the problem the reference formulations write: the thesis's half-planes."""
    setup = PlannerSetup.from_scenario(s, horizon=N, time_budget=BUDGET_S, constraints="thesis",
                                       estimation_kappa=0.0, **kw)
    return make_planner(mode, setup)


def unsaturated(s, us):
    """How many first inputs lie inside the acceleration box (where a wrong solver would show)."""
    return sum(np.all(np.abs(u) < s.uav.accel_max - 1.0) for u in us)


@pytest.mark.parametrize("N", [5, 10])
@pytest.mark.parametrize("mode", ["nominal", "closed_loop"])
def test_planners_give_the_first_input_of_the_per_step_loop_formulation(mission, mode, N):
    s, states = mission
    fast, ref = planner(s, mode, N), CvxpyLoops(planner(s, "nominal", N), **ACCURATE)
    ours = [fast.plan(*st) for st in states]
    theirs = [ref.plan(*st) for st in states]
    assert all(p.status == "optimal" for p in ours) and all(r.status == "optimal" for r in theirs)
    assert unsaturated(s, [p.u for p in ours]) >= len(states) // 2
    err = max(np.max(np.abs(p.u - r.u)) for p, r in zip(ours, theirs))
    assert err <= TOL


@pytest.mark.parametrize("mode", ["nominal", "closed_loop"])
def test_planners_give_the_first_input_of_their_condensed_problem_in_cvxpy(mission, mode):
    s, states = mission
    fast, ref = planner(s, mode, 10), CvxpyFresh(planner(s, mode, 10), **ACCURATE)
    err = max(np.max(np.abs(fast.plan(*st).u - ref.plan(*st).u)) for st in states)
    assert err <= TOL


def test_reference_formulations_report_an_infeasible_step(mission):
    s, states = mission
    x, enemies = states[5]
    trapped = [
        type(enemies[0])("cover", x[:2] + 1.0, 50.0, 0.0)
    ]  # the UAV inside a planning radius
    for ref in (CvxpyLoops(planner(s, "nominal", 5)), CvxpyFresh(planner(s, "nominal", 5))):
        step = ref.plan(x, trapped)
        assert step.status == "infeasible" and np.all(np.isnan(step.u))


def step_problems(mission):
    """(H, f, A, b) of the closed-loop problem at each state of ``mission`` (N = 10)."""
    s, states = mission
    p = planner(s, "closed_loop", 10)
    for x, enemies in states:
        A, b, _ = p.constraints(x, enemies)
        yield p.H, 2 * p.Zv.T @ (p.Z0 @ (x - p.x_ref)), A, b


def test_warm_started_workspace_solves_each_step_like_a_cold_solve(mission):
    ws = QpWorkspace("daqp")
    for H, f, A, b in step_problems(mission):
        warm, cold = ws.solve(H, f, A, b), solve_qp(H, f, A, b)
        assert warm.status == cold.status == "optimal"
        assert np.max(np.abs(warm.x - cold.x)) <= 1e-8 * max(1.0, np.max(np.abs(cold.x)))


def test_workspace_reports_infeasible_like_a_cold_solve():
    ws = QpWorkspace("daqp")
    H, f = np.eye(2), np.zeros(2)
    A = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert ws.solve(H, f, A, np.array([1.0, 1.0])).status == "optimal"
    assert ws.solve(H, f, A, np.array([1.0, -2.0])).status == "infeasible"  # x1 <= 1 and x1 >= 2
    again = ws.solve(H, f, A, np.array([1.0, 1.0]))
    assert again.status == "optimal" and np.allclose(again.x, 0.0)


def test_a_workspace_kept_after_an_infeasible_verdict_solves_the_next_problems_like_cold(mission):
    """After a proved infeasibility the model of that size is kept (its working set is where the
    next solve starts): the next infeasible problem gets the same verdict, the next feasible one
    the same optimum as a cold solve."""
    ws = QpWorkspace("daqp")
    for H, f, A, b in step_problems(mission):
        for shift in (1e3, 1e3, 0.0):  # every row 1 km inside: the acceleration box is empty
            warm, cold = ws.solve(H, f, A, b - shift), solve_qp(H, f, A, b - shift)
            assert warm.status == cold.status
            assert (A.shape[0], 0) in ws._models
        assert cold.status == "optimal" and cold.x is not None and warm.x is not None
        assert np.max(np.abs(warm.x - cold.x)) <= 1e-8 * max(1.0, np.max(np.abs(cold.x)))


def test_a_workspace_keeps_a_bounded_number_of_solver_workspaces_and_still_solves_exactly():
    """Row counts vary along a mission (enemy and speed rows): the cache of DAQP workspaces stays
    at MODELS_KEPT, the most recent, and a count seen again after eviction solves as cold."""
    ws = QpWorkspace("daqp")
    H, f = np.eye(2), np.array([-4.0, -4.0])  # min x.x / 2 + f.x: unconstrained at (4, 4)
    for m in [*range(1, 30), 1, 2]:
        A = np.tile([[1.0, 0.0]], (m, 1))
        b = np.linspace(1.0, 1.0 + m, m)  # x1 <= 1 binds
        res = ws.solve(H, f, A, b)
        assert res.status == "optimal" and np.allclose(res.x, [1.0, 4.0])
        assert len(ws._models) <= MODELS_KEPT
    assert len(ws._models) == MODELS_KEPT


def test_rows_sharing_a_slack_are_loosened_by_their_deepest_violation():
    # x >= 1, x >= 3 (soft, one shared slack) and x <= 0 (hard): the slack is 3, paid once.
    H, f = np.eye(1), np.zeros(1)
    A, b = np.array([[-1.0], [-1.0], [1.0]]), np.array([-1.0, -3.0, 0.0])
    soft, penalty = np.array([True, True, False]), np.array([10.0])
    for res in (solve_qp(H, f, A, b, "daqp", soft, penalty, np.array([0, 0])),
                QpWorkspace("daqp").solve(H, f, A, b, soft, penalty, np.array([0, 0])),
                solve_qp(H, f, A, b, "clarabel", soft, penalty, np.array([0, 0]))):
        assert res.status == "optimal"
        assert abs(res.x[0]) <= 1e-6 and abs(res.slack - 3.0) <= 1e-5


def test_a_warm_grouped_slack_solve_is_the_cold_one_and_new_weights_are_not_ignored():
    rng = np.random.default_rng(3)
    H, f = np.eye(4), rng.normal(size=4)
    A, b = rng.normal(size=(12, 4)), rng.normal(size=12) - 2.0  # infeasible as hard rows
    soft, groups = np.ones(12, bool), np.repeat(np.arange(4), 3)
    ws = QpWorkspace("daqp")
    for weights in (np.array([1.0, 2.0, 4.0, 8.0]), np.array([8.0, 4.0, 2.0, 1.0])):
        warm = ws.solve(H, f, A, b, soft, weights, groups)
        cold = solve_qp(H, f, A, b, "daqp", soft, weights, groups)
        assert warm.status == cold.status == "optimal"
        assert np.max(np.abs(warm.x - cold.x)) <= 1e-8 * max(1.0, np.max(np.abs(cold.x)))
