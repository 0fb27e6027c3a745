"""Lure and dash: the dash through a ringed target is taken only when it keeps out of every
platform's reachable disc, and the lure that leads the pursuers off the target gets there."""

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from uav_mpc.assumptions import (
    LURE_REPLAN_S,
    LURE_STALL_S,
    ROUTE_LOOKAHEAD_S,
    SAFETY_MARGIN_M,
)
from uav_mpc.enemies import DefenceSystem
from uav_mpc.layouts import draw_layouts
from uav_mpc.mission import summarise
from uav_mpc.planners.lure import LureSearch, dash_certified, dash_in_certified, lure_plan
from uav_mpc.planners.plan import Plan
from uav_mpc.planners.route import DASH, LURE, Discs, Route
from uav_mpc.planners.safety import Escapes, escape_command
from uav_mpc.scenario import EnemyConfig
from uav_mpc.simulation import simulate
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


def parked_at(x, y, speed=15.0):
    """One pursuer of planning radius 250 m and top speed ``speed`` m/s at (x, y), chasing."""
    return Discs(np.array([[x, y]]), np.array([250.0]), np.array([speed]), np.array([speed]),
                 np.array([0.1]))


def test_the_lure_followed_is_replaced_by_the_one_searched_from_where_the_pursuers_are_now():
    """A lure found at 0 s is kept until the next search, LURE_REPLAN_S later; the pursuer has
    not gone where the lure predicted, and the lure then searched from the pursuer as observed
    replaces it (its legs timed from then)."""
    p, v = np.array([-1200.0, 0.0]), np.array([60.0, 0.0])
    search = LureSearch(TARGET, 60.0, 20.0)
    first = search.find(p, v, parked_at(-100.0, 0.0), 0.0)
    assert first is not None and first.dash > LURE_REPLAN_S
    assert search.find(p, v, parked_at(-100.0, 200.0), 0.5 * LURE_REPLAN_S) is first
    moved = parked_at(-100.0, 200.0)
    q = p + [120.0, 0.0]
    now = search.find(q, v, moved, LURE_REPLAN_S)
    again = lure_plan(q, v, TARGET, moved.centres, moved.radii, moved.speeds, moved.chasing,
                      moved.gains, 60.0, 20.0)
    assert now is not None and again is not None and search.found == LURE_REPLAN_S
    assert (now.turn, now.dash) == (again.turn, again.dash) != (first.turn, first.dash)
    np.testing.assert_array_equal(np.vstack([now.first, now.second]),
                                  np.vstack([again.first, again.second]))


def escapes_flown(p, v, headings, seconds=120.0, dt=0.02):
    """The unicycle's escapes towards each of ``headings`` (H, 2) from p, v (accel_max 20
    towards 60 m/s along it), integrated finely: positions (K, H, 2) every dt from dt."""
    w = 60.0 * np.asarray(headings, float)
    out, pos, vel = [], np.tile(p, (len(w), 1)), np.tile(v, (len(w), 1))
    for _ in range(int(seconds / dt)):
        dv = w - vel
        gap = np.maximum(np.hypot(*dv.T), 1e-12)[:, None]
        new = vel + np.minimum(20.0 * dt, gap) * dv / gap
        pos = pos + 0.5 * dt * (vel + new)
        vel = new
        out.append(pos)
    return np.array(out)


@settings(max_examples=60, deadline=None)
@given(st.floats(-1500, 1500), st.floats(-1500, 1500), st.floats(0, 2 * np.pi),
       st.floats(0, 60), st.lists(st.tuples(st.floats(-1500, 1500), st.floats(-1500, 1500),
                                            st.floats(100, 400), st.sampled_from([0.0, 15, 45])),
                                  min_size=1, max_size=4))
@example(-1200.0, 0.0, 0.0, 60.0, [(230.0, 0.0, 200.0, 0.0)])  # a range just past the target
@example(-1500.0, 0.0, 0.0, 60.0, [(-600.0, 0.0, 150.0, 0.0)])  # one on the way to it
def test_a_dash_certified_to_the_target_has_a_way_out_there_that_keeps_out_for_two_minutes(
        x, y, a, s, platforms):
    """The dash flown finely to the point nearest the target, then some escape of the 16 from
    there: every reachable disc (grown from the dash's start) is kept out of all along."""
    assume(np.hypot(x, y) > 25.0)
    p, v = np.array([x, y]), s * np.array([np.cos(a), np.sin(a)])
    c = np.array([q[:2] for q in platforms])
    r, speeds = np.array([q[2] for q in platforms]), np.array([q[3] for q in platforms])
    if not dash_in_certified(p, v, TARGET, c, r, speeds, 60.0, 20.0, margin=SAFETY_MARGIN_M):
        return
    path, t = dash_flown(p, v, seconds=60.0)
    line = path[-1] - path[-2]
    arrive = max(int(np.argmax(((TARGET - path) @ line) <= 0.0)), 1)  # the target abreast
    dt = t[1]
    vel = (path[arrive] - path[arrive - 1]) / dt
    gap = np.hypot(*(path[:arrive + 1, None] - c).transpose(2, 0, 1)) - r - speeds * t[
        :arrive + 1, None]
    ang = np.arctan2(vel[1], vel[0]) + 2 * np.pi * np.arange(16) / 16
    out = escapes_flown(path[arrive], vel, np.column_stack([np.cos(ang), np.sin(ang)]))
    times = t[arrive] + 0.02 * np.arange(1, len(out) + 1)  # (K,)
    after = (np.hypot(*(out[:, :, None] - c).transpose(3, 0, 1, 2)) - r
             - speeds * times[:, None, None]).min(axis=(0, 2))  # (H,)
    assert gap.min() >= SAFETY_MARGIN_M - 1.0 and after.max() >= SAFETY_MARGIN_M - 1.0


def test_a_static_range_just_past_the_target_blocks_the_dash_through_but_not_the_dash_in():
    """The line through the target runs into a static range 300 m beyond it; turning away
    after the target keeps out, so the dash to it is certified, the one through it not."""
    p, v = np.array([-1200.0, 0.0]), np.array([60.0, 0.0])
    c, r, s = np.array([[500.0, 0.0]]), np.array([200.0]), np.array([0.0])
    assert not dash_certified(p, v, TARGET, c, r, s, 60.0, 20.0)
    assert dash_in_certified(p, v, TARGET, c, r, s, 60.0, 20.0)
    closer = np.array([[230.0, 0.0]])  # no turn after the target keeps out of it
    assert not dash_in_certified(p, v, TARGET, closer, r, s, 60.0, 20.0)


@pytest.mark.slow
def test_a_certified_dash_is_flown_as_the_dash_itself_and_reaches_a_ringed_target():
    """Ringed layout 3 of seed 855 (lured, then a dash): once the dash through the target is
    certified, the plan is that dash (status ``dash``: the unicycle's turn to the target from
    the step's estimate, not an MPC plan round it), the filter accepts it, and the UAV reaches
    the target outside every range."""
    scenario = draw_layouts(4, 855, "ringed")[3]
    log = simulate(scenario, mode="nominal")
    dash = [row for row in log.trajectory if row["status"] == "dash"]
    summary = summarise(log)
    assert dash and log.reached_target
    assert summary["violation_steps"] == 0 and summary["min_clearance_m"] > 0.0
    escapes, target = Escapes(60.0, 20.0), np.asarray(scenario.target.position, float)
    for row in dash:
        p, v = np.array([row["est_x"], row["est_y"]]), np.array([row["est_vx"], row["est_vy"]])
        to = target - p
        law = escape_command(v, to / np.hypot(*to), log.dt, escapes)
        np.testing.assert_allclose([row["ux"], row["uy"]], law, atol=1e-6)
