"""The three planners behind one interface: the closed-loop paradigm equals nominal (Sec. 6.4)."""

import numpy as np
import pytest

from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner


def observations(s):
    return [EnemyObservation(e.id, e.position, e.range + e.buffer) for e in s.enemies]


def random_states(s, count, seed=0):
    """States spread over the battlefield outside every planning radius, within the limits."""
    rng = np.random.default_rng(seed)
    obs = observations(s)
    states = []
    while len(states) < count:
        p = rng.uniform([500, -200], [4000, 3300])
        if all(np.linalg.norm(p - e.position) > e.radius + 5 for e in obs):
            v = rng.uniform(-1, 1, 2) * s.uav.speed_max * 0.6
            u = rng.uniform(-1, 1, 2) * s.uav.accel_max * 0.5
            states.append(np.concatenate([p, v, u]))
    return states


def test_closed_loop_gives_the_nominal_first_input_on_random_states(scenario):
    s = scenario("thesis-6.1")
    setup = PlannerSetup.from_scenario(s)
    nominal, closed = make_planner("nominal", setup), make_planner("closed_loop", setup)
    obs = observations(s)
    compared = 0
    for x in random_states(s, 60):
        a, b = nominal.plan(x, obs), closed.plan(x, obs)
        assert a.status == b.status
        np.testing.assert_allclose(a.u, b.u, atol=1e-6)
        assert a.cost == pytest.approx(b.cost, rel=1e-7)
        compared += a.status == "optimal"
    assert compared > 40  # most random states are feasible: the comparison is not vacuous


@pytest.mark.parametrize("mode", ["nominal", "closed_loop", "minmax"])
def test_every_plan_respects_the_limits_and_keeps_its_path_outside_the_ranges(scenario, mode):
    s = scenario("thesis-7.1")
    planner = make_planner(mode, PlannerSetup.from_scenario(s))
    obs = observations(s)
    for x in random_states(s, 8, seed=1):
        plan = planner.plan(x, obs)
        assert plan.status in ("optimal", "relaxed")
        assert np.all(np.abs(plan.u) <= s.uav.accel_max) and np.all(np.isfinite(plan.u))
        assert plan.path.shape == (s.planner.horizon, 2)
        if plan.status == "optimal":
            for e in obs:
                assert np.linalg.norm(plan.path - e.position, axis=1).min() >= e.radius - 1e-6
        assert plan.solve_ms > 0


def test_minmax_tightens_so_its_plan_stays_further_from_a_range(scenario):
    s = scenario("thesis-7.1")
    # The solved plan's property: no deadline cuts minmax's iterations on a loaded machine.
    setup = PlannerSetup.from_scenario(s, time_budget=60.0)
    e = s.enemies[0]  # static inner-1 at (2500, 3000), range 250
    obs = [EnemyObservation(e.id, e.position, e.range)]
    x = np.array([2500.0, 2700.0, 50.0, 0.0, 0.0, 0.0])  # 50 m south of its range, flying east
    gaps = {}
    for mode in ("closed_loop", "minmax"):
        path = make_planner(mode, setup).plan(x, obs).path
        gaps[mode] = np.linalg.norm(path - e.position, axis=1).min() - e.range
    assert gaps["minmax"] > gaps["closed_loop"] + 0.1


def test_unknown_mode_is_rejected_with_the_choices(scenario):
    with pytest.raises(ValueError, match="nominal, closed_loop, minmax"):
        make_planner("bogus", PlannerSetup.from_scenario(scenario("thesis-5.1")))
