"""Reliability of the library: infeasible steps are relaxed, failures fall back to the
clamped K_cl feedback, no bad number ever becomes a command, bad measurements are skipped, and
missions count what happened in summary.json.

Every planner is checked, minmax with each of its solution methods.
"""

import json
import logging
from dataclasses import replace

import numpy as np
import pytest

from uav_mpc.estimator import StateEstimator
from uav_mpc.model import UPREV
from uav_mpc.outputs import read_csv, write_outputs
from uav_mpc.planners import ClosedLoopPlanner, EnemyObservation, PlannerSetup, make_planner
from uav_mpc.planners.minmax import MINMAX_METHODS
from uav_mpc.simulation import simulate

PLANNERS = [("nominal", {}), ("closed_loop", {})] + [
    ("minmax", {"minmax_method": m}) for m in MINMAX_METHODS
]
PLANNER_IDS = ["nominal", "closed_loop"] + [f"minmax-{m}" for m in MINMAX_METHODS]


@pytest.fixture(params=PLANNERS, ids=PLANNER_IDS)
def planner(request, scenario):
    mode, overrides = request.param
    return make_planner(mode, PlannerSetup.from_scenario(scenario("thesis-7.1"), **overrides))


def observations(s, active=False):
    """What the planner sees of the scenario's platforms; ``active``: pursuers closing in."""
    return [
        EnemyObservation(e.id, e.position, e.range + e.buffer, e.speed_max if active else 0.0)
        for e in s.enemies
    ]


def assert_safe_command(plan, accel_max):
    assert np.all(np.isfinite(plan.u)) and np.all(np.isfinite(plan.du))
    assert np.all(np.abs(plan.u) <= accel_max)


def clamped_feedback(planner, x):
    """The documented fallback, u = u_prev - K_cl (x - x_ref) clamped to the acceleration limit,
    where the speed limit does not bind."""
    a = planner.setup.accel_max
    return np.clip(x[UPREV] - planner.K @ (x - planner.x_ref), -a, a)


# --- infeasible hard problems are relaxed ------------------------------------------------------

INNER_1 = np.array([2500.0, 3000.0])  # a static platform of thesis-7.1, range 250 m

SITUATIONS = {
    # noise pushed the UAV 20 m inside a static range, still flying inwards
    "pushed inside a range": (
        np.array([INNER_1[0] - 230.0, INNER_1[1] - 20.0, 20.0, 0.0, 0.0, 0.0]),
        None,
    ),
    # 5 m outside a pursuer (closing at 20 m/s) and flying at it at 40 m/s
    "pursuer closing": (
        np.array([1500.0, 1000.0, 40.0, 0.0, 0.0, 0.0]),
        [EnemyObservation("p", np.array([1905.0, 1000.0]), 400.0, 20.0)],
    ),
    # inside the lens of two overlapping ranges: no position satisfies both half-planes
    "overlapping defences": (
        np.array([2000.0, 2000.0, 30.0, 30.0, 0.0, 0.0]),
        [
            EnemyObservation("a", np.array([1800.0, 2000.0]), 250.0),
            EnemyObservation("b", np.array([2200.0, 2000.0]), 250.0),
        ],
    ),
}


@pytest.mark.parametrize("situation", SITUATIONS)
def test_an_infeasible_step_is_relaxed_with_a_finite_in_limit_command(
    planner, scenario, situation
):
    s = scenario("thesis-7.1")
    x, enemies = SITUATIONS[situation]
    enemies = enemies or observations(s)
    plan = planner.plan(x, enemies)
    assert plan.status == "relaxed"  # the hard problem had no solution
    assert plan.slack > 0 and np.isfinite(plan.slack) and np.isfinite(plan.cost)
    assert_safe_command(plan, s.uav.accel_max)
    assert np.all(np.isfinite(plan.path))
    if situation == "pushed inside a range":  # the relaxed plan heads out of the range
        depth = lambda p: 250.0 - np.linalg.norm(p - INNER_1)  # noqa: E731
        assert depth(plan.path[-1]) < depth(x[:2])


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_an_infeasible_step_at_horizon_1_is_relaxed_too(scenario, mode):
    # The escape stage coasts on from the last two planned positions; at N = 1 there is one.
    s = scenario("thesis-7.1")
    x, _ = SITUATIONS["pushed inside a range"]
    plan = make_planner(mode, PlannerSetup.from_scenario(s, horizon=1)).plan(x, observations(s))
    assert plan.status == "relaxed" and plan.path.shape == (1, 2)
    assert_safe_command(plan, s.uav.accel_max)


def states(s, count, rng, near_boundary):
    """Random estimates with pursuers active or not; ``near_boundary``: 0.5-60 m outside a range,
    flying at it (where constraint multipliers are largest and infeasibility is close)."""
    out = []
    while len(out) < count:
        enemies = observations(s, active=rng.random() < 0.5)
        if near_boundary:
            e = enemies[rng.integers(len(enemies))]
            ang = rng.uniform(-np.pi, np.pi)
            out_dir = np.array([np.cos(ang), np.sin(ang)])
            p = e.position + (e.radius + rng.uniform(0.5, 60.0)) * out_dir
            v = -rng.uniform(0.0, 40.0) * out_dir + rng.uniform(-20.0, 20.0, 2)
        else:
            p = rng.uniform([500.0, -200.0], [4000.0, 3300.0])
            v = rng.uniform(-40.0, 40.0, 2)
        if min(np.linalg.norm(p - f.position) - f.radius for f in enemies) > 0.3:
            out.append((np.concatenate([p, v, rng.uniform(-15.0, 15.0, 2)]), enemies))
    return out


#: Feasibility margin (m) of the hard problems compared below. Exact-penalty theory: the relaxed
#: solution is the hard one when SLACK_PENALTY exceeds the enemy rows' multipliers; those grow
#: without bound as the hard problem approaches infeasibility (a state feasible by < 0.1 m had
#: multipliers of 1.6e6 > 1e6). Such a step is solved hard anyway: plan() relaxes only when the
#: hard problem has no solution.
MARGIN_M = 0.5


def test_the_relaxed_solution_equals_the_hard_one_whenever_the_hard_one_exists(planner, scenario):
    """The L1 penalty is exact: on states where the hard problem is feasible, softening the
    enemy rows uses no slack and returns the hard solution (same first input, same cost)."""
    s = scenario("thesis-7.1")
    rng = np.random.default_rng(7)
    sdp = planner.name == "minmax" and planner.setup.minmax_method == "sdp"
    count = 30 if sdp else 150
    # minmax solves its relaxation to ~1e-4 of the worst-case bound (tau_qp's BOUND_TOL, the
    # SDP's interior point); the bound is flat enough in G that this pins the first input only
    # to ~1 % of a_max. The QPs are solved to machine precision.
    u_tol, cost_tol = (
        (1e-2 * s.uav.accel_max, 1e-4)
        if planner.name == "minmax"
        else (1e-6 * s.uav.accel_max, 1e-9)
    )
    compared = 0
    for x, enemies in states(s, count, rng, False) + states(s, count, rng, True):
        e0 = x - planner.x_ref
        A, b, n_enemy = planner.constraints(x, enemies)
        enemy_rows = np.arange(len(b)) >= len(b) - n_enemy
        if planner._optimise(e0, A, b - MARGIN_M * enemy_rows, None)[0].x is None:
            continue
        hard, hard_cost = planner._optimise(e0, A, b, None)
        soft, soft_cost = planner._optimise(e0, A, b, enemy_rows)
        compared += 1
        assert soft.slack <= 1e-6, (x, soft.slack)
        u_hard, u_soft = (
            planner.pred.Tu[:2] @ e0 + planner.pred.Su[:2] @ v for v in (hard.x, soft.x)
        )
        np.testing.assert_allclose(u_soft, u_hard, atol=u_tol)
        assert soft_cost == pytest.approx(hard_cost, rel=cost_tol)
    assert compared >= 1.5 * count  # most states are feasible: the comparison is not vacuous


# --- solver failures and bad numbers fall back ----------------------------------------------


def test_a_solver_failure_falls_back_to_the_clamped_feedback(planner, scenario):
    """A state 1e200 m away is finite, but the problem data overflow the solver's arithmetic."""
    s = scenario("thesis-7.1")
    x = np.array([1e200, -1e200, 30.0, 0.0, 5.0, -5.0])
    plan = planner.plan(x, observations(s))
    assert plan.status == "fallback" and np.isnan(plan.cost)
    assert_safe_command(plan, s.uav.accel_max)
    np.testing.assert_array_equal(plan.u, clamped_feedback(planner, x))


def test_a_platform_reported_1e300_m_away_is_screened_out_instead_of_crashing_the_solver(scenario):
    """Clarabel used to panic (a Rust index error) on the SDP of a platform reported 1e300 m away;
    such a platform is out of reach of the horizon, adds no row (planners/screening.py), and the
    plan is the plan without it."""
    s = scenario("thesis-7.1")
    x = np.array([1000.0, 0.0, 11.1, 16.6, 0.0, 0.0])
    setup = PlannerSetup.from_scenario(s, minmax_method="sdp", time_budget=60.0)  # any load
    far = EnemyObservation("far", np.array([1e300, 1e300]), 100.0)
    plans = [make_planner("minmax", setup).plan(x, obs) for obs in ([far], [])]
    assert [p.status for p in plans] == ["optimal", "optimal"]
    np.testing.assert_allclose(plans[0].u, plans[1].u, atol=1e-6)


def test_the_fallback_also_respects_the_speed_limit(planner, scenario):
    """Near top speed the saturated feedback would overshoot speed_max; the fallback caps it, so
    the next step is not left infeasible (a speed the planner cannot bring back in one step)."""
    s = scenario("thesis-7.1")
    x = np.array([1000.0, 0.0, 41.0, 41.0, 0.0, 0.0])  # 58 m/s towards the target
    corrupt = [replace(e, position=np.full(2, np.nan)) for e in observations(s)]
    plan = planner.plan(x, corrupt)
    assert plan.status == "fallback"
    assert_safe_command(plan, s.uav.accel_max)
    assert np.hypot(*(x[2:4] + s.planner.dt * clamped_feedback(planner, x))) > s.uav.speed_max
    assert np.hypot(*(x[2:4] + s.planner.dt * plan.u)) <= s.uav.speed_max + 1e-9


GOOD_X = np.array([1000.0, 0.0, 11.1, 16.6, 2.0, -1.0])
CORRUPTIONS = {
    "NaN position": (dict(index=0, value=np.nan), None),
    "inf velocity": (dict(index=2, value=np.inf), None),
    "-inf previous input": (dict(index=5, value=-np.inf), None),
    "state near the float limit": (dict(index=slice(0, 6), value=1e308), None),
    "NaN enemy position": (None, dict(position=np.array([np.nan, 1150.0]))),
    "inf enemy position": (None, dict(position=np.array([900.0, np.inf]))),
    "inf enemy radius": (None, dict(radius=np.inf)),
    "negative enemy radius": (None, dict(radius=-400.0)),
    "NaN reach speed": (None, dict(reach_speed=np.nan)),
}


@pytest.mark.parametrize("corruption", CORRUPTIONS)
def test_non_finite_or_impossible_inputs_fall_back_and_never_give_a_bad_command(
    planner, scenario, corruption
):
    s = scenario("thesis-7.1")
    state_change, enemy_change = CORRUPTIONS[corruption]
    x, enemies = GOOD_X.copy(), observations(s, active=True)
    if state_change:
        x[state_change["index"]] = state_change["value"]
    if enemy_change:
        enemies[4] = replace(enemies[4], **enemy_change)
    plan = planner.plan(x, enemies)
    assert plan.status == "fallback"
    assert_safe_command(plan, s.uav.accel_max)
    if not np.all(np.isfinite(x)):
        np.testing.assert_array_equal(
            plan.u, np.zeros(2)
        )  # nothing to feed back: zero acceleration
    elif np.all(np.isfinite(clamped_feedback(planner, x))):
        np.testing.assert_array_equal(plan.u, clamped_feedback(planner, x))
    assert planner.plan(GOOD_X, observations(s)).status in (
        "optimal", "deadline"
    )  # and the next good step plans again (the SDP may run into the budget on a loaded machine)


# --- the estimator skips bad measurements -----------------------------------------------------


@pytest.mark.parametrize("y, stamp, why", [
    (np.array([np.nan, 0.0]), 0.2, "non-finite"),
    (np.array([0.0, np.inf]), 0.2, "non-finite"),
    (np.array([1.0, 2.0, 3.0]), 0.2, "non-finite"),
    (np.array([1002.0, 3.0]), 0.05, "out-of-order"),
])
def test_the_estimator_skips_a_bad_measurement_with_a_warning_and_only_predicts(
    caplog, y, stamp, why
):
    x0 = np.array([1000.0, 0.0, 10.0, 15.0, 0.0, 0.0])
    est, twin = (StateEstimator(0.2, x0, 1.0, 0.5) for _ in range(2))
    for e in (est, twin):
        e.predict(np.array([0.5, 0.0]))
        assert e.update(np.array([1002.1, 3.0]), 0.1)
        e.predict(np.array([0.0, 0.0]))
    with caplog.at_level(logging.WARNING, logger="uav_mpc.estimator"):
        assert est.update(y, stamp) is False
    assert f"skipping {why}" in caplog.text and est.skipped == 1
    np.testing.assert_array_equal(est.x, twin.x)  # the prediction only
    np.testing.assert_array_equal(est.P, twin.P)
    assert np.all(np.isfinite(est.x))
    est.predict(np.zeros(2))
    assert est.update(np.array([1006.0, 9.0]), 0.3)  # a good fix afterwards is fused
    assert np.all(np.isfinite(est.x)) and not np.allclose(est.x, twin.x)


# --- missions count relaxed and fallback steps ---------------------------------------------------


def test_summary_counts_the_relaxed_steps_of_a_mission(scenario, tmp_path):
    s = scenario("thesis-6.2")  # pursuers close in between steps: a few steps start infeasible
    summary = write_outputs(simulate(s, mode="nominal", seed=0), tmp_path, s, plot=False)
    statuses = [r["status"] for r in read_csv(tmp_path / "trajectory.csv")]
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary
    assert on_disk["relaxed_steps"] == statuses.count("relaxed") > 0
    assert on_disk["fallback_steps"] == statuses.count("fallback") == 0
    assert on_disk["infeasible_steps"] == on_disk["relaxed_steps"] + on_disk["fallback_steps"]


class LossyPicture(ClosedLoopPlanner):
    """Fault injection: every tenth step the enemy picture arrives corrupted (NaN positions)."""

    steps = 0

    def plan(self, x, enemies, covariance=None):
        self.steps += 1
        if self.steps % 10 == 0:
            enemies = [replace(e, position=np.full(2, np.nan)) for e in enemies]
        return super().plan(x, enemies, covariance)


def test_a_mission_with_a_corrupted_enemy_picture_falls_back_and_still_completes(
    scenario, tmp_path
):
    """Each corrupted step flies the tail of the last plan (tests/test_safety.py shows it keeps the
    clearance the K_cl feedback loses); the others plan normally."""
    s = scenario("thesis-7.1")
    planner = LossyPicture(PlannerSetup.from_scenario(s))
    summary = write_outputs(simulate(s, planner=planner, seed=0), tmp_path, s, plot=False)
    rows = read_csv(tmp_path / "trajectory.csv")
    assert summary["fallback_steps"] == planner.steps // 10 > 10
    assert [r["status"] for r in rows].count("fallback") == summary["fallback_steps"]
    assert all(
        np.isfinite([r["ux"], r["uy"]]).all()
        and max(abs(r["ux"]), abs(r["uy"])) <= s.uav.accel_max
        for r in rows
    )
    assert summary["reached_target"] and summary["end_reason"] == "reached_target"
