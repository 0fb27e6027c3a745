"""The safety filter: a plan is flown only while an escape from where it leads is certified
against every platform's reachable disc (every motion within its top speed), and the escape it
flies otherwise keeps out of every range whatever the pursuers do."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_mpc.layouts import draw_layouts
from uav_mpc.mission import summarise
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.base import EnemyObservation
from uav_mpc.planners.safety import (
    Escapes,
    Reach,
    SafetyFilter,
    best_escape,
    certify,
    dash_clear,
    escape_command,
    escape_margins,
)
from uav_mpc.simulation import simulate

ESCAPES = Escapes(60.0, 20.0)
#: An aircraft's envelope: 25-46 m/s, a 45 deg bank (9.8 m/s^2), 2 m/s^2 of thrust, in wind.
AIRCRAFT = Escapes(46.0, 20.0, speed_min=25.0, accel_normal_max=9.8, accel_forward_max=2.0,
                   wind=np.array([5.0, -3.0]))
#: The same aircraft whose command changes by at most 2.5 m/s^3 (its roll rate), flown at 0.2 s.
RAMPED = Escapes(46.0, 20.0, speed_min=25.0, accel_normal_max=9.8, accel_forward_max=2.0,
                 wind=np.array([5.0, -3.0]), jerk_max=2.5, dt=0.2)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-800, 800), st.floats(-800, 800), st.floats(-60, 60), st.floats(-60, 60),
    st.floats(50, 400), st.floats(0, 45),
)
def test_the_dash_check_agrees_with_the_dash_sampled_densely(ax, ay, wx, wy, rho, s):
    a, w = np.array([ax, ay]), np.array([wx, wy])
    t = np.linspace(0.0, 400.0, 40001)
    gap = np.hypot(*(a[:, None] + w[:, None] * t)) - rho - s * t
    ok = bool(dash_clear(a, w, np.float64(rho), np.float64(s)))
    if ok:
        assert gap.min() >= -1e-6
    elif gap.min() > 1.0:  # not caught in 400 s: only a disc growing as fast as the dash
        assert np.hypot(wx, wy) ** 2 - s**2 < 1e-6 or gap[-1] - gap[-2] < 0


@pytest.mark.parametrize("escapes", [ESCAPES, AIRCRAFT], ids=["unicycle", "aircraft"])
def test_the_escapes_checked_are_the_manoeuvres_flown_step_by_step(escapes):
    p, v = np.array([100.0, -50.0]), np.array([-20.0, 30.0])
    pos, w, heads = escapes.at(p, v)
    dt = 0.01
    every = int(round(0.2 / dt))
    for h in range(len(heads)):
        q, u, flown = p.copy(), v.copy(), []
        for _ in range(int(round(escapes.times[-1] / dt))):
            a = escape_command(u, heads[h], dt, escapes)
            u_new = u + dt * a
            q, u = q + 0.5 * dt * (u + u_new), u_new
            air = np.hypot(*(u - escapes.wind))
            assert air <= escapes.speed_max + 1e-6  # within the envelope's speeds
            assert air >= min(escapes.speed_min, np.hypot(*(v - escapes.wind))) - 1e-6
            if escapes.arc:  # turning within the bank limit, speeding up within the thrust
                assert np.hypot(*a) <= max(escapes.a_n, escapes.a_f) * 1.01 + 1e-6
            flown.append(q)
        flown = np.array(flown)[every - 1 :: every]
        assert np.abs(flown - pos[h]).max() < 3.0 and np.allclose(u, w[h], atol=1e-6)


@pytest.mark.parametrize("dt", [0.2, 0.5])
def test_a_rate_limited_escape_checked_is_the_one_flown_and_banks_no_faster_than_the_limit(dt):
    escapes = Escapes(46.0, 20.0, speed_min=25.0, accel_normal_max=9.8, accel_forward_max=2.0,
                      wind=np.array([5.0, -3.0]), jerk_max=2.5, dt=dt)
    p, v, u0 = np.array([100.0, -50.0]), np.array([-20.0, 30.0]), np.array([3.0, -6.0])
    pos, w, heads = escapes.at(p, v, u0)
    steps = int(round(escapes.times[-1] / dt))
    common = [k for k in range(1, steps + 1) if np.isclose(k * dt / 0.2, round(k * dt / 0.2))]
    for h in range(len(heads)):
        q, u, a, flown = p.copy(), v.copy(), u0.copy(), {}
        for k in range(1, steps + 1):
            air = u - escapes.wind
            normal = np.array([-air[1], air[0]]) / np.hypot(*air)
            new = escape_command(u, heads[h], dt, escapes, a)
            assert abs(normal @ (new - a)) <= 2.5 * dt * 1.001  # rolls at the rate limit
            assert abs(normal @ new) <= 9.8 + 1e-9  # within the bank limit
            a, u_new = new, u + dt * new
            q, u = q + 0.5 * dt * (u + u_new), u_new
            flown[k] = q
        # the same steps, up to the last partial speed-up taken as continuous (a_f dt^2 / 8)
        gap = max(np.abs(flown[k] - pos[h, round(k * dt / 0.2) - 1]).max() for k in common)
        assert gap <= 2.0 * dt**2 / 8 + 1e-3
        assert np.allclose(u, w[h], atol=1e-6)
    # the instant bank's turn is tighter: the ramp's escapes are not the old ones
    instant = AIRCRAFT.at(p, v)[0]
    assert np.abs(pos[:, : instant.shape[1]] - instant).max() > 10.0


def fly_against_interceptors(p, v, heading, reach, escapes, dt=0.05, seconds=90.0):
    """The escape flown against pursuers that head, at top speed, for where it will be."""
    c = reach.centres.copy()
    worst = np.inf
    dt = escapes.dt or dt  # a rate-limited escape is flown at its own step
    u = np.zeros(2)
    for _ in range(int(seconds / dt)):
        u = escape_command(v, heading, dt, escapes, u)
        v_new = v + dt * u
        p = p + 0.5 * dt * (v + v_new)
        v = v_new
        ahead = p + 2.0 * v  # each pursuer aims 2 s ahead of the UAV: not the pursuit law
        to = ahead - c
        step = reach.speeds[:, None] * dt * to / np.maximum(np.hypot(*to.T), 1e-9)[:, None]
        c = c + step
        worst = min(worst, float((np.hypot(*(p - c).T) - reach.radii).min()))
    return worst


@pytest.mark.parametrize("escapes", [ESCAPES, AIRCRAFT, RAMPED],
                         ids=["unicycle", "aircraft", "rate-limited aircraft"])
def test_a_certified_escape_keeps_out_of_pursuers_that_do_not_follow_the_pursuit_law(escapes):
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        reach = Reach(rng.uniform(-1500, 1500, (6, 2)), rng.uniform(150, 400, 6),
                      rng.choice([0.0, 10.0, 0.6 * escapes.speed_max], 6))
        p, v = rng.uniform(-300, 300, 2), rng.uniform(-40, 40, 2)
        heading, certified = best_escape(p, v, reach, escapes, 10.0, np.zeros(2))
        if certified:
            checked += 1
            assert fly_against_interceptors(p, v, heading, reach, escapes) >= 0.0
    assert checked >= 10


def pocket():
    """A UAV at 40 m/s flying into the gap between two static ranges, a 45 m/s pursuer ahead."""
    return Reach(np.array([[0.0, 420.0], [0.0, -420.0], [900.0, 0.0]]),
                 np.array([300.0, 300.0, 250.0]), np.array([0.0, 0.0, 45.0]))


def straight_plan(p, v, dt, N):
    t = dt * np.arange(N + 1)[:, None]
    return np.hstack([p + t * v, np.tile(v, (N + 1, 1)), np.zeros((N + 1, 2))])


def test_a_plan_into_a_pocket_a_pursuer_can_close_is_refused_and_one_leaving_it_accepted():
    into = straight_plan(np.array([-250.0, 0.0]), np.array([55.0, 0.0]), 0.5, 20)
    verdict = certify(into, 0.5, pocket(), ESCAPES, 10.0)
    assert not verdict.accepted or verdict.steps < 10  # at most its first half, then turn back
    away = straight_plan(np.array([-250.0, 0.0]), np.array([-40.0, 0.0]), 0.5, 20)
    verdict = certify(away, 0.5, pocket(), ESCAPES, 10.0)
    assert verdict.accepted and verdict.steps == 20


def test_once_a_step_is_certified_the_next_one_is_whatever_the_pursuers_did_meanwhile():
    rng = np.random.default_rng(5)
    for _ in range(40):
        reach = pocket()
        p, v = np.array([-900.0, rng.uniform(-50, 50)]), rng.uniform(-40, 40, 2)
        worst, heads = escape_margins(p, v, 0.0, reach, ESCAPES, 10.0)
        ok = np.flatnonzero(worst >= 10.0)
        if not len(ok):
            continue
        h = heads[ok[0]]
        u = escape_command(v, h, 0.5, ESCAPES)
        p, v = p + 0.25 * (2 * v + 0.5 * u), v + 0.5 * u
        move = rng.normal(size=(3, 2))  # any move of each pursuer within 0.5 s at its top speed
        move *= (reach.speeds * 0.5 * rng.uniform(0, 1, 3) / np.hypot(*move.T))[:, None]
        later = Reach(reach.centres + move, reach.radii, reach.speeds)
        assert best_escape(p, v, later, ESCAPES, 9.0, np.zeros(2))[1]


@pytest.mark.parametrize("escapes", [ESCAPES, RAMPED], ids=["unicycle", "rate-limited aircraft"])
def test_near_the_pocket_a_step_certified_with_little_room_is_followed_by_a_certified_one(escapes):
    """The same claim where it binds: escapes whose least clearance is within 150 m of the 10 m
    margin (far from the pocket every escape is clear by millions of metres), flown one step of
    the planner, the pursuers moved anywhere within their top speed meanwhile."""
    rng = np.random.default_rng(11)
    dt = escapes.dt or 0.5
    tight = 0
    for _ in range(300):
        reach = pocket()
        p = np.array([rng.uniform(-700, -200), rng.uniform(-150, 150)])
        heading = rng.uniform(0, 2 * np.pi)
        v = escapes.wind + rng.uniform(max(escapes.speed_min, 1.0), escapes.speed_max) * np.array(
            [np.cos(heading), np.sin(heading)])
        u = np.zeros(2)
        worst, heads = escape_margins(p, v, 0.0, reach, escapes, 10.0, u)
        ok = np.flatnonzero((worst >= 10.0) & (worst < 160.0))
        if not len(ok):
            continue
        tight += 1
        u = escape_command(v, heads[ok[0]], dt, escapes, u)
        p, v = p + 0.5 * dt * (2 * v + dt * u), v + dt * u
        move = rng.normal(size=(3, 2))
        move *= (reach.speeds * dt * rng.uniform(0, 1, 3) / np.hypot(*move.T))[:, None]
        later = Reach(reach.centres + move, reach.radii, reach.speeds)
        assert best_escape(p, v, later, escapes, 9.0, np.zeros(2), u)[1]
    assert tight >= 100


def test_the_filter_flies_the_escape_when_no_plan_is_certified():
    f = SafetyFilter(0.5, ESCAPES)
    x = np.array([-600.0, 0.0, -40.0, 0.0, 0.0, 0.0])
    away = straight_plan(x[:2], x[2:4], 0.5, 20)
    assert f.check(away, x, pocket(), 10.0, np.zeros(2)) is None and f.last.steps == 20
    # 40 m short of a static range, a plan straight into it: refused, the escape brakes
    f = SafetyFilter(0.5, ESCAPES)
    x = np.array([0.0, 80.0, 0.0, 60.0, 0.0, 0.0])
    into = straight_plan(x[:2], x[2:4], 0.5, 20)
    u = f.check(into, x, pocket(), 10.0, np.zeros(2))
    assert u is not None and not f.last.accepted and u[1] < 0 and np.all(np.abs(u) <= 20.0)


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_a_planner_with_the_filter_flies_an_escape_and_says_so(mode):
    setup = PlannerSetup(dt=0.5, horizon=12, q=1.0, r=10.0, speed_max=60.0, accel_max=20.0,
                         target=np.array([900.0, 0.0]), disturbance_bound=1.0)
    # a dormant 45 m/s platform 100 m ahead: held still by the MPC, it may wake and close in
    enemies = [EnemyObservation("p", np.array([250.0, 0.0]), 250.0, 0.0, 0.1, 45.0)]
    x = np.array([-100.0, 0.0, 55.0, 0.0, 0.0, 0.0])
    plan = make_planner(mode, setup).plan(x, enemies)
    off = make_planner(mode, PlannerSetup(**{**setup.__dict__, "safety": "none"})).plan(x, enemies)
    assert plan.status == "escape" and off.status != "escape"
    assert plan.u[0] < 0  # it brakes and turns back


def test_the_ringed_layout_whose_pocket_trapped_the_planners_is_flown_outside_every_range():
    """ringed-s1-000: without the filter every mode was cornered between two static ranges and
    two pursuers and flew through them (about 110 m deep); with it the UAV keeps out."""
    s = draw_layouts(1, 1, "ringed")[0]
    summary = summarise(simulate(s, mode="nominal"))
    assert summary["violation_steps"] == 0 and summary["min_clearance_m"] > 0
    assert summary["end_reason"] in ("reached_target", "no_safe_path")
