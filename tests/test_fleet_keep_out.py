"""The keep-out stage in a fleet: its proof that the hard rows admit no plan is its QP's verdict.

In a fleet, keep-out stage 1 first solves the hard rows alone (the separation discs with the
speed and acceleration limits) and, when they are infeasible, returns that verdict without its
slack QP. The slacks loosen only the soft rows, so the two must agree; these tests solve every
problem both ways, the slack QP forced by hiding the fleet from the stage.
"""

from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS

from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.observation import EnemyObservation
from uav_mpc.planners.qp import solve_qp
from uav_mpc.planners.rows.separation import NeighbourPlan
from uav_mpc.planners.stages.keep_out import KeepOut
from uav_mpc.planners.step import StepData
from uav_mpc.scenario import load_scenario

DATA = Path(__file__).parent / "data"


def boxed_in(mode: str, blockers: list[np.ndarray], sam: float = 150.0):
    """A fleet planner at the origin flying east, holding UAVs at ``blockers``, a SAM ahead.

    The SAM's planning radius is 100 m, its centre ``sam`` m east of the UAV.
    """
    s = load_scenario(SCENARIOS / "fleet-3.yaml").member(1)
    planner = make_planner(mode, PlannerSetup.from_scenario(s))
    sep = planner.rows["separation"]
    sep.separation_m, sep.now = 60.0, 0.0
    sep.neighbours = [NeighbourPlan(f"uav{i}", 0.0, s.planner.dt, np.tile(b, (11, 1)), 0.0, 0.0,
                                    ahead=True) for i, b in enumerate(blockers)]
    x = np.array([0.0, 0.0, 20.0, 0.0, 0.0, 0.0])
    enemies = [EnemyObservation("sam", np.array([sam, 0.0]), 100.0)]
    step = StepData(x, enemies, None, 0.0, x - planner.x_ref, None)
    stage = next(st for st in planner.stages if isinstance(st, KeepOut))
    return planner, stage, step, planner.problem(step)


def both_ways(mode: str, blockers: list[np.ndarray], sam: float = 150.0):
    """Stage 1 and 2 with the hard-row proof, and by a twin planner with the slack QP alone.

    The twin is hidden the fleet after its problem is built: the rows are the same, only the
    stage's shortcut is off (two planners: minmax's iterations start from the last ones).
    """
    planner, stage, step, problem = boxed_in(mode, blockers, sam)
    twin, twin_stage, twin_step, twin_problem = boxed_in(mode, blockers, sam)
    assert np.array_equal(problem.A, twin_problem.A) and np.array_equal(problem.b, twin_problem.b)
    twin.rows["separation"].separation_m = None
    return (problem, stage.least_exposed(step.e0, problem),
            twin_stage.least_exposed(twin_step.e0, twin_problem))


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_a_uav_inside_two_opposite_discs_has_no_plan_and_the_slack_qp_agrees(mode):
    # 20 m north and south of it: each disc's row asks it to move away at once, in opposite ways
    problem, ((res, cost), stages), ((res2, cost2), stages2) = both_ways(
        mode, [np.array([0.0, 20.0]), np.array([0.0, -20.0])])
    assert problem.soft.any()
    hard = ~problem.soft  # the case of the shortcut: the hard rows alone admit no plan
    assert solve_qp(np.eye(problem.A.shape[1]), np.zeros(problem.A.shape[1]), problem.A[hard],
                    problem.b[hard]).status == "infeasible"
    assert res.x is None and res.status == "infeasible" and np.isnan(cost) and stages == 1
    assert res2.x is None and res2.status == "infeasible" and stages2 == 1


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_inside_the_sam_and_clear_of_the_disc_both_ways_plan_the_same_least_exposed_path(mode):
    # 20 m inside the SAM's radius, a UAV 110 m north: the hard rows admit a plan, the ranges not
    problem, ((res, cost), stages), ((res2, cost2), stages2) = both_ways(
        mode, [np.array([0.0, 110.0])], sam=80.0)
    n = problem.A.shape[1]
    assert solve_qp(np.eye(n), np.zeros(n), problem.A, problem.b).status == "infeasible"
    assert res.x is not None and res2.x is not None and stages == stages2 == 2
    assert res.status == res2.status
    assert np.max(np.abs(res.x - res2.x)) <= 1e-9 * max(1.0, np.max(np.abs(res2.x)))
    assert cost == pytest.approx(cost2, rel=1e-9) and res.slack == pytest.approx(res2.slack)


def test_a_slack_qp_daqp_stalls_on_is_solved_within_the_iteration_limit_to_the_same_optimum():
    """A keep-out slack QP of a trapped fleet step (seed 9090; its Hessian spans 1e-6 to 5e6):
    DAQP from scratch does not reach its optimum within QP_ITER_LIMIT iterations (it took 8,551,
    seconds of CPU, without the limit); the workspace stops there and Clarabel solves it, to
    the optimum of DAQP's own unlimited solve."""
    import daqp

    from uav_mpc.planners.qp import DAQP_ITERATION_LIMIT, QP_ITER_LIMIT, QpWorkspace, slack_map

    d = np.load(DATA / "keep-out-slack-qp-9090.npz")
    H, f, A, b = d["H"], d["f"], d["A"], d["b"]
    soft, penalty, groups = d["soft"], d["penalty"], d["groups"]
    S = slack_map(len(b), soft, groups)
    k = S.shape[1]
    Hs = np.zeros((k + len(f), k + len(f)))
    Hs[:k, :k], Hs[k:, k:] = np.diag(1e-2 * penalty), H
    fs, As = np.concatenate([penalty, f]), np.hstack([S, A])
    bu = np.concatenate([np.full(k, 1e30), b])
    bl = np.concatenate([np.zeros(k), np.full(len(b), -1e30)])
    assert daqp.solve(Hs, fs, As, bu, bl, iter_limit=QP_ITER_LIMIT)[2] == DAQP_ITERATION_LIMIT
    ws = QpWorkspace()
    res = ws.solve(H, f, A, b, soft, penalty, groups)
    assert (len(b), k) not in ws._models  # DAQP's model stopped at the limit and was dropped
    x, _, flag, _ = daqp.solve(Hs, fs, As, bu, bl, iter_limit=100 * QP_ITER_LIMIT)
    assert flag == 1 and res.status == "optimal"
    assert np.max(np.abs(res.x - x[k:])) <= 1e-5 * max(1.0, np.max(np.abs(x[k:])))
    assert res.slack == pytest.approx(np.max(x[:k]), rel=1e-6)
