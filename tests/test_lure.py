"""Lure and dash: the dash through a ringed target is taken only when it keeps out of every
platform's reachable disc, and the lure that leads the pursuers off the target gets there."""

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from uav_mpc.assumptions import LURE_STALL_S, ROUTE_LOOKAHEAD_S, SAFETY_MARGIN_M
from uav_mpc.enemies import DefenceSystem
from uav_mpc.planners.lure import dash_certified, lure_plan
from uav_mpc.planners.plan import Plan
from uav_mpc.planners.route import DASH, LURE, Discs, Route
from uav_mpc.scenario import EnemyConfig
from uav_mpc.verdict import unsafe_step

TARGET = np.zeros(2)


def dash_flown(p, v, seconds=120.0, dt=0.01):
    """The unicycle's dash through TARGET from p, v, integrated finely: positions (K, 2), times."""
    to = TARGET - p
    w = 60.0 * to / np.hypot(*to)
    out, pos, vel = [p], p.astype(float), v.astype(float)
    for _ in range(int(seconds / dt)):
        dv = w - vel
        step = min(20.0 * dt, float(np.hypot(*dv)))
        new = vel + step * dv / max(float(np.hypot(*dv)), 1e-12)
        pos = pos + 0.5 * dt * (vel + new)
        vel = new
        out.append(pos)
    return np.array(out), dt * np.arange(len(out))


@settings(max_examples=60, deadline=None)
@given(st.floats(-1500, 1500), st.floats(-1500, 1500), st.floats(0, 2 * np.pi),
       st.floats(0, 60), st.lists(st.tuples(st.floats(-1500, 1500), st.floats(-1500, 1500),
                                            st.floats(100, 400), st.sampled_from([0.0, 15, 45])),
                                  min_size=1, max_size=4))
def test_a_certified_dash_keeps_out_of_every_reachable_disc_for_two_minutes(x, y, a, s, platforms):
    assume(np.hypot(x, y) > 25.0)  # not at the target already (its radius in the layouts)
    p, v = np.array([x, y]), s * np.array([np.cos(a), np.sin(a)])
    c = np.array([q[:2] for q in platforms])
    r, speeds = np.array([q[2] for q in platforms]), np.array([q[3] for q in platforms])
    if not dash_certified(p, v, TARGET, c, r, speeds, 60.0, 20.0, margin=SAFETY_MARGIN_M):
        return
    path, t = dash_flown(p, v)
    gap = np.hypot(*(path[:, None] - c).transpose(2, 0, 1)) - r - speeds * t[:, None]
    assert gap.min() >= SAFETY_MARGIN_M - 1.0


def test_no_dash_through_a_pursuer_between_the_uav_and_the_target_and_one_past_it_behind():
    r, s = np.array([200.0]), np.array([30.0])
    p, v = np.array([-1200.0, 0.0]), np.array([60.0, 0.0])
    assert not dash_certified(p, v, TARGET, np.array([[-500.0, 0.0]]), r, s, 60.0, 20.0)
    assert not dash_certified(p, v, TARGET, np.array([[300.0, 100.0]]), r, s, 60.0, 20.0)
    assert dash_certified(p, v, TARGET, np.array([[-1700.0, 0.0]]), r, s, 60.0, 20.0)


def fly_lure(lure, p, v, defences, dt=0.1):
    """Fly ``lure`` to its dash (full acceleration along its headings, the speed held to 60 m/s),
    the pursuers moved by the defences' own law: the UAV's state and the pursuers' positions."""
    for k in range(int(round(lure.dash / dt))):
        new = v + dt * 20.0 * lure.heading(k * dt)
        new *= min(1.0, 60.0 / float(np.hypot(*new)))
        defences.step(p, dt)
        p, v = p + 0.5 * dt * (v + new), new
    return p, v, np.array([q.position for q in defences.platforms])


def test_a_pursuer_parked_on_the_target_is_drawn_off_and_the_dash_then_certified():
    """A 15 m/s pursuer of range 250 m sits 100 m from the target: no dash is certified, the
    lure draws it off, and at the lure's dash time, the pursuer moved by the defences' law
    (not the lure's prediction), the dash through the target is certified."""
    pursuer = EnemyConfig(id="p", position=np.array([-100.0, 0.0]), range=250.0, layer=1,
                          speed_max=15.0, buffer=0.0, pursuit_gain=0.1)
    static = EnemyConfig(id="s", position=np.array([900.0, 500.0]), range=300.0, layer=1,
                         speed_max=0.0, buffer=0.0, pursuit_gain=0.1)
    defences = DefenceSystem((pursuer, static), (5000.0,), TARGET)
    p, v = np.array([-1200.0, 0.0]), np.array([60.0, 0.0])
    defences.step(p, 0.0)  # the layer wakes: the pursuer chases
    c, r = np.array([[-100.0, 0.0], [900.0, 500.0]]), np.array([250.0, 300.0])
    speeds, gains = np.array([15.0, 0.0]), np.array([0.1, 0.1])
    assert not dash_certified(p, v, TARGET, c, r, speeds, 60.0, 20.0)
    lure = lure_plan(p, v, TARGET, c, r, speeds, speeds, gains, 60.0, 20.0)
    assert lure is not None and lure.dash > 0
    p, v, at = fly_lure(lure, p, v, defences)
    assert np.hypot(*at[0]) > 250.0  # drawn off the target
    assert dash_certified(p, v, TARGET, at, r, speeds, 60.0, 20.0, margin=SAFETY_MARGIN_M)


def test_the_route_lures_once_the_uav_makes_no_progress_then_dashes_and_it_counts_as_unsafe():
    p, v = np.array([-1200.0, 0.0]), np.array([60.0, 0.0])
    parked = Discs(np.array([[-100.0, 0.0]]), np.array([250.0]), np.array([15.0]),
                   np.array([15.0]), np.array([0.1]))
    route = Route(TARGET, 60.0, 20.0)
    route.goal(p, v, parked, 0.0)
    route.goal(p, v, parked, LURE_STALL_S)
    assert route.kind != LURE  # not yet
    goal = route.goal(p, v, parked, LURE_STALL_S + 0.2)  # no nearer the target for so long
    assert route.kind == LURE
    assert np.hypot(*(goal - p)) > 100.0
    plan = Plan(u=np.zeros(2), du=np.zeros(2), path=np.zeros((1, 2)), cost=0.0,
                status="optimal", solve_ms=0.0, route=route.kind)
    assert unsafe_step(plan)  # a lure is flown because no safe way in was known
    behind = Discs(np.array([[-1700.0, 0.0]]), np.array([250.0]), np.array([15.0]),
                   np.array([15.0]), np.array([0.1]))
    goal = route.goal(p, v, behind, LURE_STALL_S + 0.4)
    assert route.kind == DASH  # through the target and on, at speed
    np.testing.assert_allclose(goal, [ROUTE_LOOKAHEAD_S * 60.0, 0.0])
