"""The terminal constraint in the planners: recursive feasibility under worst-case disturbances,
the cost decreasing inside the set, and flights that reach the target as they do without it."""

import numpy as np
import pytest

from uav_mpc.model import NX, POS, UPREV, VEL, extended_model
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.rows.terminal import terminal_polytope
from uav_mpc.terminal import free_set

TARGET = np.array([3000.0, 3000.0])


def setup(mode, w=3.0, dt=0.2, r=10.0, N=10, **kw):
    return PlannerSetup(dt=dt, horizon=N, q=1.0, r=r, speed_max=60.0, accel_max=20.0,
                        target=TARGET, disturbance_bound=w, route="none", terminal="ellipsoid",
                        time_budget=10.0, **kw)


def outside_the_set(planner, x, plan):
    """How far (> 0: outside) the plan's last predicted error e_N lies beyond O's rows.

    e_N from the plan's decision vector about the set's centre; for minmax at its worst over the
    horizon's disturbances, |G Omega_N| 1 (7.28), since O must hold e_N(W) for every W.
    """
    s, pred = planner.setup, planner.pred
    poly = terminal_polytope(s.dt, s.q, s.r, s.disturbance_bound, s.speed_max, s.accel_max)
    e0 = x - np.concatenate([plan.terminal_centre, np.zeros(NX - 2)])
    last = slice((s.horizon - 1) * NX, s.horizon * NX)
    e_N = pred.Te[last] @ e0 + pred.Se[last] @ plan.v
    worst = np.abs(poly.G @ pred.We[last]).sum(axis=1) if planner.name == "minmax" else 0.0
    return float(np.max(poly.G @ e_N + worst - poly.g))


def vertex_sequences(w, steps, rng):
    """Disturbance sequences at the box's vertices: constant, alternating, rotating, random."""
    corners = w * np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], float)
    yield "constant", np.tile(corners[0], (steps, 1))
    yield "alternating", np.array([corners[0] if k % 2 else corners[2] for k in range(steps)])
    yield "rotating", np.array([corners[k % 4] for k in range(steps)])
    yield "random", corners[rng.integers(0, 4, steps)]


@pytest.mark.parametrize("mode", ["minmax", "closed_loop", "nominal"])
def test_once_met_the_terminal_constraint_stays_feasible_under_vertex_disturbances(mode):
    """From the first step whose plan met it, every later step meets it (Theorem 6's induction).

    minmax plans for the worst case, so every vertex sequence keeps it feasible; nominal and
    closed_loop plan without the disturbance (Theorem 4), so they are flown without it here.
    """
    w = 3.0 if mode == "minmax" else 0.0
    s = setup(mode, w=w if w else 0.0)
    model = extended_model(s.dt, 1.0)
    rng = np.random.default_rng(7)
    sequences = (list(vertex_sequences(3.0, 80, rng)) + [("greedy", np.zeros((80, 2)))]
                 if mode == "minmax" else [("none", np.zeros((80, 2)))])
    corners = 3.0 * np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], float)
    Pi = free_set(s.dt, s.q, s.r, w, 60.0, 20.0).ellipsoid.Pi if w else None

    def level(state):
        e = state - np.concatenate([TARGET, np.zeros(4)])
        return float(e @ Pi @ e)

    for name, ws in sequences:
        planner = make_planner(mode, s)
        x = np.concatenate([TARGET + [150.0, -90.0], [-20.0, 15.0], [0.0, 0.0]])
        met = False
        for k, wk in enumerate(ws):
            plan = planner.plan(x, [])
            if met:
                assert plan.terminal == "met" and plan.status == "optimal", (name, k, plan.status)
            if plan.terminal == "met":  # and met means the plan really ends in O
                assert outside_the_set(planner, x, plan) <= 1e-6, (name, k)
            met = met or plan.terminal == "met"
            if name == "greedy":  # the vertex that takes the error farthest out of the set
                nxt = [model.A @ x + model.B @ (plan.u - x[UPREV]) + model.D @ c for c in corners]
                wk = corners[int(np.argmax([level(n) for n in nxt]))]
            x = model.A @ x + model.B @ (plan.u - x[UPREV]) + model.D @ wk
        assert met, name
        assert np.hypot(*(x[POS] - TARGET)) < 50.0


def test_the_optimal_cost_decreases_once_the_plan_ends_in_the_set():
    """Nominal, no disturbance: J*(x_{k+1}) <= J*(x_k) once the terminal constraint is met (the
    DARE terminal cost is a Lyapunov function inside the set)."""
    planner = make_planner("nominal", setup("nominal", w=0.0, dt=0.5, r=1.0))
    model = extended_model(0.5, 1.0)
    x = np.concatenate([TARGET + [80.0, 40.0], [5.0, -5.0], [0.0, 0.0]])
    costs = []
    for _ in range(40):
        plan = planner.plan(x, [])
        if plan.terminal == "met":
            assert outside_the_set(planner, x, plan) <= 1e-6
            costs.append(plan.cost)
        x = model.A @ x + model.B @ (plan.u - x[UPREV])
    assert len(costs) > 20
    assert np.all(np.diff(costs) <= 1e-6 * max(costs[0], 1.0))
    assert np.hypot(*(x[POS] - TARGET)) < 1.0 and np.hypot(*x[VEL]) < 0.5


def test_a_planner_without_a_set_for_its_box_flies_without_the_constraint():
    s = setup("minmax", w=10.0)  # no invariant set with 10 m/s^2 against 20 (test_terminal_set)
    planner = make_planner("minmax", s)
    assert not planner.rows["terminal"].available
    x = np.concatenate([TARGET + [50.0, 0.0], np.zeros(4)])
    assert planner.plan(x, []).terminal == ""
    assert free_set(s.dt, s.q, s.r, 10.0, 60.0, 20.0).ellipsoid is None


def test_a_target_too_near_a_range_is_moved_and_the_summary_says_where():
    """thesis-7.1 with its target 10 m outside inner-1's range: the set (44 m across in position)
    does not fit there, so its centre moves straight away from the platform; no range entered,
    the target reached as without the constraint."""
    from dataclasses import replace
    from pathlib import Path

    from uav_mpc.mission import summarise
    from uav_mpc.scenario import load_scenario, with_planner
    from uav_mpc.simulation import simulate

    s = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "thesis-7.1.yaml")
    target = np.array([2500.0 + 250.0 + 10.0, 3000.0])
    s = with_planner(replace(s, target=replace(s.target, position=target)), mode="nominal",
                     terminal="ellipsoid")
    summary = summarise(simulate(s))
    assert summary["reached_target"] and summary["violation_steps"] == 0
    moves = summary["terminal_target_moves"]
    assert len(moves) == 1 and not moves[0]["restored"]
    assert moves[0]["y"] == pytest.approx(3000.0) and moves[0]["x"] > target[0]
    assert 10.0 < moves[0]["distance_m"] < 45.0
    assert summary["terminal_steps"] + summary["terminal_dropped_steps"] > 0

