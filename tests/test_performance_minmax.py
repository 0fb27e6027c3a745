"""minmax's fast method 'tau_qp' against the exact SDP of the same relaxation.

Claims: its worst-case cost bound is a valid bound (no disturbance vertex does worse), within
5% of the SDP's optimum and never below it; it is feasible exactly where the SDP is; it relaxes
like the SDP; with no disturbance it is the closed-loop planner.
"""

import numpy as np
import pytest

from uav_mpc.bench import record_states
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner

# Formulations are compared on the same problems: no step cut at a deadline on a loaded machine.
BUDGET_S = 60.0

SDP_TOL = 1e-5  # relative accuracy of the Clarabel SDP solution


@pytest.fixture(scope="module")
def mission(scenario):
    s = scenario("thesis-7.1")
    return s, record_states(s, 30)


def minmax(s, method, N, **kw):
    return make_planner(
        "minmax",
        PlannerSetup.from_scenario(s, horizon=N, minmax_method=method, time_budget=BUDGET_S, **kw),
    )


@pytest.mark.parametrize(
    "N,propagation", [(5, "closed_loop"), (10, "closed_loop"), (5, "open_loop")]
)
def test_tau_qp_bound_is_within_5_percent_of_the_sdp_and_not_below_it(mission, N, propagation):
    s, states = mission
    fast, exact = (
        minmax(s, "tau_qp", N, propagation=propagation),
        minmax(s, "sdp", N, propagation=propagation),
    )
    ratios = []
    for st in states:
        a, b = fast.plan(*st), exact.plan(*st)
        assert (
            a.status == b.status
        )  # the constraints are the same: feasible exactly where the SDP is
        if b.status == "optimal":
            ratios.append(a.cost / b.cost)
    assert len(ratios) >= len(states) // 2
    assert min(ratios) >= 1 - SDP_TOL
    assert max(ratios) <= 1.05


def worst_vertex(z, Zw, rng, starts=20):
    """A lower bound on max |z + Zw W|^2 over |W| <= 1: best vertex of greedy sign flips."""
    best = -np.inf
    for k in range(starts):
        W = np.sign(Zw.T @ z) if k == 0 else rng.choice([-1.0, 1.0], Zw.shape[1])
        W[W == 0] = 1.0
        improved = True
        while improved:
            improved = False
            for i in range(len(W)):
                cur = np.sum((z + Zw @ W) ** 2)
                W[i] = -W[i]
                if np.sum((z + Zw @ W) ** 2) > cur:
                    improved = True
                else:
                    W[i] = -W[i]
        best = max(best, float(np.sum((z + Zw @ W) ** 2)))
    return best


def test_tau_qp_bound_covers_every_disturbance_vertex_found(mission):
    s, states = mission
    p = minmax(s, "tau_qp", 10)
    rng = np.random.default_rng(0)
    for x, enemies in states[::3]:
        plan = p.plan(x, enemies)
        z = p.Z0 @ (x - p.x_ref) + p.Zv @ plan.v
        assert plan.cost >= worst_vertex(z, p.Zw, rng) > float(z @ z)


def test_tau_qp_relaxes_like_the_sdp_when_a_platform_covers_the_uav(scenario):
    s = scenario("thesis-7.1")
    x = np.array([2000.0, 1500.0, 20.0, 10.0, 0.0, 0.0])
    enemies = [EnemyObservation("cover", np.array([2030.0, 1500.0]), 100.0, 0.0),
               EnemyObservation("pursuer", np.array([1000.0, 1500.0]), 100.0, 20.0)]
    a, b = minmax(s, "tau_qp", 5).plan(x, enemies), minmax(s, "sdp", 5).plan(x, enemies)
    assert a.status == b.status == "relaxed"
    assert a.slack == pytest.approx(b.slack, rel=1e-3)
    assert a.cost == pytest.approx(b.cost, rel=1e-3)


def test_without_disturbance_minmax_is_the_closed_loop_planner(mission):
    s, states = mission
    robust = make_planner(
        "minmax", PlannerSetup.from_scenario(s, horizon=10, disturbance_bound=0.0)
    )
    plain = make_planner("closed_loop", PlannerSetup.from_scenario(s, horizon=10))
    for st in states:
        assert np.max(np.abs(robust.plan(*st).u - plain.plan(*st).u)) <= 1e-6


def test_tau_qp_is_the_default_and_sdp_stays_selectable(scenario):
    s = scenario("thesis-7.1")
    assert PlannerSetup.from_scenario(s).minmax_method == "tau_qp"
    assert (
        PlannerSetup.from_scenario(s, minmax_method="sdp", propagation="open_loop").minmax_method
        == "sdp"
    )
    with pytest.raises(ValueError, match="one of sdp, tau_qp"):
        PlannerSetup.from_scenario(s, minmax_method="lmi")
