"""The per-UAV fleet step both the headless fleet and a ROS planner call: separation from the
others' plans, the agreed arrival time and the pace it sets, what the UAV tells the others."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import SCENARIOS

from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.rows.separation import NeighbourPlan, PlanStack
from uav_mpc.scenario import load_scenario


def pilot(i=1, mode="nominal"):
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    planner = make_planner(mode, PlannerSetup.from_scenario(s.member(i)))
    return s, FleetPilot(s, i, planner)


def state(s, i):
    u = s.members[i]
    return np.concatenate([u.position, u.velocity, np.zeros(2)])


def test_a_pilot_keeps_separation_from_a_plan_across_its_path_and_tells_its_own_plan():
    s, p = pilot()
    x = state(s, 1)
    heading = s.members[1].velocity / np.hypot(*s.members[1].velocity)
    blocker = x[:2] + 200.0 * heading  # a UAV holding a point 200 m ahead
    other = NeighbourPlan("uav1", 0.0, s.planner.dt, np.tile(blocker, (11, 1)), 0.0, 0.0)
    plan = p.plan(0.0, x, [], None, [other])
    assert plan.status in ("optimal", "deadline")
    assert np.min(np.hypot(*(plan.path - blocker).T)) >= 60.0 - 1e-6
    assert p.separation.neighbours[0].ahead  # uav1 ranks before uav2
    told = p.latest
    assert told.id == "uav2" and told.t == 0.0 and np.allclose(told.path[0], x[:2])
    assert np.allclose(told.path[1:], plan.path) and told.remaining > 0


def test_pilots_told_the_same_plans_agree_on_the_arrival_time_and_the_early_ones_slow_down():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    pilots = [pilot(i)[1] for i in range(3)]
    # uav3 is far behind: 3 km more to fly than the others
    far = NeighbourPlan("uav3", 0.0, s.planner.dt, s.members[2].position[None], 60.0, 20.0,
                        remaining=pilots[2].latest.remaining + 3000.0)
    told = [pilots[0].latest, pilots[1].latest, far]
    for i in (0, 1):
        pilots[i].plan(0.0, state(s, i), [], None, told)
    slot = pilots[0].slot
    assert slot == pytest.approx(2.0)  # 2 x 60 m at 60 m/s, within half the 15 s window
    assert pilots[0].agreed == pytest.approx(pilots[1].agreed)
    assert pilots[0].agreed == pytest.approx(far.remaining / 60.0 - 2 * slot)  # uav3's slot
    for i in (0, 1):  # each paces to its own slot, T* + rank x slot
        cap = pilots[i].pace.cap
        assert cap is not None and cap < 60.0
        assert cap == pytest.approx(pilots[i].remaining(told[i]) / (pilots[i].agreed + i * slot))


def test_a_pilot_refuses_plans_of_uavs_the_scenario_does_not_have():
    s, p = pilot()
    rogue = NeighbourPlan("uav9", 0.0, s.planner.dt, np.zeros((1, 2)), 60.0, 20.0)
    with pytest.raises(ValueError, match="uav9"):
        p.plan(0.0, state(s, 1), [], None, [rogue])


def test_a_disc_ends_where_the_plan_has_its_uav_surely_inside_its_target():
    # straight at 50 m/s through a target of radius 25 m centred 300 m ahead, dt 0.5 s
    path = np.column_stack([50.0 * 0.5 * np.arange(15), np.zeros(15)])
    plan = NeighbourPlan("uav1", 10.0, 0.5, path, 60.0, 20.0)
    # fresh: its tube is <= 10 m, so the first sample more than 10 m inside (x = 300 m, step 12)
    assert plan.arrival(np.array([300.0, 0.0]), 25.0, 10.0) == pytest.approx(16.0)
    assert plan.arrival(np.array([300.0, 100.0]), 25.0, 10.0) == np.inf  # passes it by
    # late by 3 s: its full reach is far larger than the target, it is nowhere surely inside
    assert plan.arrival(np.array([300.0, 0.0]), 25.0, 13.0) == np.inf


def test_plans_of_any_lengths_stacked_answer_as_each_plan_alone():
    # a plan of one point (where a UAV starts), a short one late by 2 s and a full one, the last
    # ranked before; asked before, within and past each plan's end
    rng = np.random.default_rng(3)
    plans = [NeighbourPlan("uav1", 0.0, 0.5, np.array([[10.0, -5.0]]), 60.0, 20.0),
             NeighbourPlan("uav2", 8.0, 0.5, rng.normal(size=(3, 2)) * 50.0, 40.0, 10.0),
             NeighbourPlan("uav3", 9.5, 0.5, np.cumsum(np.full((11, 2), 20.0), axis=0), 60.0,
                           20.0, ahead=True)]
    stack = PlanStack.of(plans)
    times = np.linspace(9.0, 20.0, 23)
    alone = [np.array([n.positions(times) for n in plans]),
             np.array([n.tube(times, 10.0) for n in plans])]
    assert np.array_equal(stack.positions(times), alone[0])
    assert np.array_equal(stack.tube(times, 10.0), alone[1])
    assert list(stack.ahead) == [False, False, True]
    # the one point held; the full plan past its end (1 s after p_10) on at its last velocity
    assert np.array_equal(stack.positions(times)[0], np.tile([10.0, -5.0], (len(times), 1)))
    assert stack.positions(np.array([15.5]))[2, 0] == pytest.approx([260.0, 260.0])
    target = np.array([220.0, 220.0])
    assert list(stack.arrival(np.tile(target, (3, 1)), np.full(3, 25.0), 10.0)) == [
        n.arrival(target, 25.0, 10.0) for n in plans]
    assert stack.arrival(np.tile(target, (3, 1)), np.full(3, 25.0), 10.0)[2] < np.inf
    # ranked by a planner: the same plan, as usable as it (an unusable one stays unusable)
    ranked = plans[1].ranked(True, 12.0)
    assert (ranked.ahead, ranked.until, ranked.usable) == (True, 12.0, True)
    assert replace(ranked, ahead=False, until=np.inf) == plans[1]
    broken = NeighbourPlan("uav2", 8.0, 0.5, np.full((3, 2), np.nan), 40.0, 10.0)
    assert not broken.usable and not broken.ranked(False, np.inf).usable
    # a stack ranked, and a part of it, answer as the stack of those plans ranked
    until = np.array([np.inf, 12.0, 14.0])
    ranked = stack.ranked([False, True, True], until)
    part = ranked.subset(np.array([False, True, True]))
    alone = PlanStack.of([n.ranked(True, u) for n, u in zip(plans[1:], until[1:])])
    for name in ("ahead", "until", "t", "length"):
        assert np.array_equal(getattr(part, name), getattr(alone, name))
    assert np.array_equal(part.positions(times), alone.positions(times))
    assert np.array_equal(part.tube(times, 10.0), alone.tube(times, 10.0))
    assert np.array_equal(part.arrival(np.tile(target, (2, 1)), np.full(2, 25.0), 10.0),
                          alone.arrival(np.tile(target, (2, 1)), np.full(2, 25.0), 10.0))
    assert list(stack.ahead) == [False, False, True]  # the stack itself unchanged


def test_a_uav_paces_only_out_of_the_pursuers_reach_and_outside_the_ranges():
    from uav_mpc.planners.observation import EnemyObservation
    from uav_mpc.planners.pacing import outside_defences

    site = EnemyObservation("sam", np.array([1000.0, 0.0]), 300.0, speed_max=20.0)
    static = EnemyObservation("static", np.array([1000.0, 0.0]), 300.0)
    # 150 m clear of the range grown by 5 s at its top speed: 1000 - 300 - 100 - 150 = 450 m
    assert outside_defences(np.array([449.0, 0.0]), [site])
    assert not outside_defences(np.array([451.0, 0.0]), [site])
    assert outside_defences(np.array([451.0, 0.0]), [])
    assert outside_defences(np.array([699.0, 0.0]), [static])  # outside its range: paced


def test_the_safety_filter_escapes_clear_of_the_uav_ranked_before_and_that_one_keeps_its_choice():
    from uav_mpc.planners.apart import escape_apart
    from uav_mpc.planners.safety import Escapes, Reach, best_escape

    _, fp = pilot(1)
    rows = fp.separation  # of uav2, separation_m 60
    rows.now = 0.0
    escapes = Escapes(60.0, 20.0)
    p, v = np.zeros(2), np.array([50.0, 0.0])
    reach = Reach(np.array([[600.0, 0.0]]), np.array([100.0]), np.array([0.0]))
    goal = np.array([1000.0, 500.0])
    alone, certified = best_escape(p, v, reach, escapes, 10.0, goal)
    assert certified and alone[1] > 0.3  # turns left, towards the goal
    # uav1 (ranked before) flies 150 m to the left, along the same line: the left turn runs
    # into it within a few seconds
    path = np.array([[0.0, 150.0]]) + np.outer(np.arange(21), [25.0, 0.0])
    rows.neighbours = [NeighbourPlan("uav1", 0.0, 0.5, path, 60.0, 20.0, ahead=True)]
    apart = escape_apart(rows)
    heading, certified = best_escape(p, v, reach, escapes, 10.0, goal, apart=apart)
    assert certified and heading[1] < alone[1]
    pos, w, _ = escapes.at(p, v)
    level, _ = apart(pos, w, escapes.times)
    chosen = int(np.argmax(escapes.at(p, v)[2] @ heading))  # the escape of that heading
    assert level[chosen] >= 1 and level.min() == 0  # some escapes would have run into it
    heads = escapes.at(p, v)[2]
    assert level[int(np.argmax(heads @ alone))] == 0
    # the same UAV ranked after uav2: uav2 still keeps clear of it while it can
    rows.neighbours = [NeighbourPlan("uav3", 0.0, 0.5, path, 60.0, 20.0, ahead=False)]
    apart = escape_apart(rows)
    level, _ = apart(pos, w, escapes.times)
    assert level[int(np.argmax(heads @ alone))] == 1  # clear of every UAV before it (none)
    later, _ = best_escape(p, v, reach, escapes, 10.0, goal, apart=apart)
    assert level[int(np.argmax(heads @ later))] == 2


def straight_plan_of_uav2():
    """uav2's separation rows (60 m), a far static platform and a plan straight on at 50 m/s."""
    from uav_mpc.planners.safety import Escapes, Reach

    _, fp = pilot(1)
    rows = fp.separation
    rows.now = 0.0
    far = Reach(np.array([[0.0, -5000.0]]), np.array([100.0]), np.array([0.0]))
    dt, N = 0.5, 10
    t = dt * np.arange(N + 1)[:, None]
    own = np.hstack([t * [50.0, 0.0], np.tile([50.0, 0.0], (N + 1, 1)), np.zeros((N + 1, 2))])
    return rows, Escapes(60.0, 20.0), far, dt, N, own


def test_a_plan_is_committed_only_as_far_as_an_escape_clear_of_the_uavs_ranked_before_is_left():
    from uav_mpc.planners.apart import escape_apart
    from uav_mpc.planners.safety import certify

    rows, escapes, far, dt, N, own = straight_plan_of_uav2()
    # another UAV head-on along the same line: 200 m apart at the plan's end, closing at
    # 100 m/s, too late for any escape from there to open 60 m
    head_on = np.array([700.0, 0.0]) + np.outer(np.arange(41), [-25.0, 0.0])
    alone = certify(own, dt, far, escapes, 10.0)
    assert alone.accepted and alone.steps == N
    for ahead, steps in ((True, N // 2), (False, N)):  # uav2 yields to uav1, not to uav3
        rows.neighbours = [NeighbourPlan("uav1" if ahead else "uav3", 0.0, dt, head_on,
                                         60.0, 20.0, ahead=ahead)]
        verdict = certify(own, dt, far, escapes, 10.0, escape_apart(rows))
        assert verdict.accepted and verdict.steps == steps
        # the escape committed to from x_k keeps 60 m and the tube from the plan before it
        pos, w, heads = escapes.at(own[steps, :2], own[steps, 2:4], own[steps, 4:6])
        h = int(np.argmax(heads @ verdict.heading))
        level, gap = escape_apart(rows)(pos, w, escapes.times, steps * dt)
        assert level[h] >= 1 and (not ahead or gap[h] >= 0.0)


def test_near_a_pursuer_only_a_uav_far_too_early_is_paced_and_it_turns_back():
    from uav_mpc.planners.observation import EnemyObservation

    s, p = pilot(1)
    x = state(s, 1)
    pursuer = EnemyObservation("p", x[:2] + [400.0, 0.0], 200.0, speed_max=20.0)  # dormant
    L = p.latest.remaining
    on_time = L / 60.0
    assert p.pace_cap(x, [pursuer], on_time + 5.0) is None  # 5 s early: flat out through
    slow = p.pace_cap(x, [pursuer], on_time + 60.0)  # a minute early: slower, above the floor
    assert slow == pytest.approx(max(L / (on_time + 60.0), 1.3 * 20.0))
    back = p.pace_cap(x, [pursuer], on_time + 600.0)  # ten minutes early: turns back
    assert back is not None and -1.3 * 20.0 <= back < 0.0
    far = EnemyObservation("p", x[:2] + [4000.0, 0.0], 200.0, speed_max=20.0)
    assert p.pace_cap(x, [far], on_time + 5.0) == pytest.approx(L / (on_time + 5.0))


def test_a_uav_near_its_target_is_never_paced_so_it_keeps_no_other_out_of_it():
    s, p = pilot(1)
    target = s.target.position
    for d, paced in ((140.0, False), (150.0, True)):  # radius 25 m + 2 x 60 m = 145 m
        x = np.concatenate([target + [0.0, -d], [0.0, 30.0], np.zeros(2)])
        p.latest = NeighbourPlan("uav2", 0.0, 0.5, x[None, :2], 60.0, 20.0, remaining=d)
        assert (p.pace_cap(x, [], 100.0) is not None) == paced


def test_a_dash_at_the_target_is_flown_in_a_fleet_only_while_it_keeps_clear_of_the_others():
    from uav_mpc.planners.safety import Escapes
    from uav_mpc.planners.stages.dash import dash_apart, dash_states

    _, fp = pilot(1)
    rows = fp.separation  # of uav2, separation_m 60
    rows.now = 0.0
    x = np.array([0.0, 0.0, 50.0, 0.0, 0.0, 0.0])
    states, arrive = dash_states(x, np.array([1.0, 0.0]), np.array([1200.0, 0.0]), 0.5, 20,
                                 Escapes(60.0, 20.0))
    assert dash_apart(states, arrive, 0.5, None)  # one UAV: no other to keep clear of
    rows.neighbours = []
    assert dash_apart(states, arrive, 0.5, rows)
    # uav3 (ranked after uav2) holds a point on the dash's line 600 m on: the dash would run
    # into it, so the MPC plans the step with its separation rows instead
    hold = np.tile([600.0, 0.0], (21, 1))
    rows.neighbours = [NeighbourPlan("uav3", 0.0, 0.5, hold, 60.0, 20.0)]
    assert not dash_apart(states, arrive, 0.5, rows)
    # 100 m beside the line it is clear (60 m + its 10 m tube + the estimate's error)
    rows.neighbours = [NeighbourPlan("uav3", 0.0, 0.5, hold + [0.0, 100.0], 60.0, 20.0)]
    assert dash_apart(states, arrive, 0.5, rows)
    # a UAV that has arrived (left the mission) before the dash gets there is no obstacle
    gone = NeighbourPlan("uav3", 0.0, 0.5, hold, 60.0, 20.0, until=5.0)
    rows.neighbours = [gone]
    assert dash_apart(states, arrive, 0.5, rows)



def test_once_a_uav_of_the_fleet_has_arrived_the_others_no_longer_hold_for_their_slots():
    from uav_mpc.planners.observation import EnemyObservation

    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    pilots = [pilot(i)[1] for i in range(3)]
    far = NeighbourPlan("uav3", 0.0, s.planner.dt, s.members[2].position[None], 60.0, 20.0,
                        remaining=pilots[2].latest.remaining + 6000.0)  # uav3 far behind
    x0 = state(s, 0)  # a pursuer awake 5 km away: uav1 is out of its reach, its floor 26 m/s
    pursuer = [EnemyObservation("p", x0[:2] - [5000.0, 0.0], 200.0, reach_speed=20.0,
                                speed_max=20.0)]
    never = pilots[1]  # told uav3's plan alone from the start: uav1 is not known to be gone
    never.plan(0.0, state(s, 1), pursuer, None, [far])
    floor = 1.3 * 20.0
    assert not never.arrived and never.pace.cap is not None and never.pace.cap < floor  # holds
    p = pilots[0]  # uav1, told both others' plans, then uav2's no more: uav2 has arrived
    p.plan(0.0, x0, pursuer, None, [pilots[1].latest, far])
    assert not p.arrived and p.pace.cap is not None and p.pace.cap < floor  # holds for uav3
    p.plan(0.5, x0, pursuer, None, [far])
    assert p.arrived and p.pace.cap == pytest.approx(floor)  # on at its floor, no hold
    assert p.agreed == pytest.approx(far.remaining / 60.0 - 2 * p.slot)  # T* still agreed


def test_the_scorer_of_the_uavs_ranked_before_alone_gives_the_full_scorers_level_one_verdicts():
    """The filter's check asks only whether each escape is clear of the UAVs ranked before
    (level >= 1): the ahead-only scorer gives exactly that, on escapes some of which run into
    the UAV ranked before and some into the one ranked after, from now and from 2 s on."""
    from uav_mpc.planners.apart import escape_apart
    from uav_mpc.planners.safety import Escapes

    _, fp = pilot(1)
    rows = fp.separation
    rows.now = 0.0
    escapes = Escapes(60.0, 20.0)
    p, v = np.zeros(2), np.array([50.0, 0.0])
    line = np.outer(np.arange(21), [25.0, 0.0])
    rows.neighbours = [NeighbourPlan("uav1", 0.0, 0.5, line + [0.0, 150.0], 60.0, 20.0,
                                     ahead=True),
                       NeighbourPlan("uav3", 0.0, 0.5, line - [0.0, 150.0], 60.0, 20.0)]
    apart = escape_apart(rows)
    pos, w, _ = escapes.at(p, v)
    for start in (0.0, 2.0):
        level, gap = apart(pos, w, escapes.times, start)
        ahead, ahead_gap = apart(pos, w, escapes.times, start, ahead_only=True)
        assert set(level) == {0, 1, 2}  # every case is met: into uav1, into uav3, clear of both
        assert np.array_equal(ahead, (level >= 1).astype(int))
        assert np.array_equal(ahead_gap, gap)  # the gaps of the UAVs ranked before
        some = np.flatnonzero(level != 1)[::2]  # a subset of the escapes scores the same
        assert np.array_equal(apart(pos[some], w[some], escapes.times, start,
                                    ahead_only=True)[0], ahead[some])
    rows.neighbours = [rows.neighbours[1]]  # none ranked before: every escape is level >= 1
    ahead, _ = escape_apart(rows)(pos, w, escapes.times, ahead_only=True)
    assert np.all(ahead == 1)


def near_the_target(pilots, target):
    """uav2 50 m south of the target, uav3 70 m north, uav1 2 km behind: their plans and states."""
    where = {0: [0.0, -2000.0], 1: [0.0, -50.0], 2: [0.0, 70.0]}
    for i, p in enumerate(pilots):
        pos = target + where[i]
        p.latest = NeighbourPlan(p.id, 0.0, 0.5, pos[None], 60.0, 20.0,
                                 remaining=float(np.hypot(*where[i])))
    told = [p.latest for p in pilots]
    x = {i: np.concatenate([target + where[i], [0.0, 0.0], np.zeros(2)]) for i in range(3)}
    return told, x


def test_at_a_shared_target_the_uav_with_the_longer_way_left_waits_at_its_door():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    pilots = [pilot(i)[1] for i in range(3)]
    target = s.target.position
    door = s.target.radius + 60.0 + 40.0  # radius + separation_m + FLEET_DOOR_MARGIN_M
    # uav2 is 50 m from the target, uav3 70 m on the other side: both within the other's disc
    # of it; uav1 far behind them
    told, x = near_the_target(pilots, target)
    caps = {i: pilots[i].door_cap(x[i], told, []) for i in range(3)}
    assert caps[1] is None  # the shortest way left goes first, whatever its rank
    assert caps[2] is not None and caps[2] < 0.0  # inside the door: it backs out
    assert caps[0] is None  # far from the door: nothing to wait for yet
    # it stops at the door: towards it as fast as braking at half accel_max allows, not past
    for d, cap in ((door + 45.0, 30.0), (door, 0.0), (door + 500.0, None)):
        y = np.concatenate([target + [0.0, d], [0.0, 0.0], np.zeros(2)])
        got = pilots[2].door_cap(y, told, [])
        assert got == (None if cap is None else pytest.approx(cap))
    # every two UAVs agree which goes first: a tie goes to the rank
    pilots[2].latest = replace(pilots[2].latest, remaining=50.0)
    told = [p.latest for p in pilots]
    assert pilots[1].door_cap(x[1], told, []) is None
    assert pilots[2].door_cap(x[2], told, []) is not None
    # nor while the one going first is still outside the door
    outside = [replace(q, path=(target + [0.0, -130.0])[None]) if q.id == "uav2" else q
               for q in told]
    assert pilots[2].door_cap(x[2], outside, []) is None
    # a UAV a pursuer could reach within 5 s is never held at the door (its row is hard)
    from uav_mpc.planners.observation import EnemyObservation

    near = EnemyObservation("p", target + [240.0, 70.0], 150.0, speed_max=20.0)  # 90 m < 100 m
    far = EnemyObservation("p", target + [400.0, 70.0], 150.0, speed_max=20.0)
    assert pilots[2].door_cap(x[2], told, [near]) is None
    assert pilots[2].door_cap(x[2], told, [far]) is not None
    # the door is the fleet's cap towards the goal in the step (the dash waits for it too)
    pilots[2].plan(0.0, x[2], [], None, told)
    assert pilots[2].pace.cap is not None and pilots[2].pace.cap < 0.0


def test_at_a_shared_target_a_uav_a_pursuer_can_reach_goes_before_one_that_can_wait():
    from uav_mpc.planners.observation import EnemyObservation

    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    pilots = [pilot(i)[1] for i in range(3)]
    target = s.target.position
    # uav2 is 50 m from the target, uav3 70 m on the other side, where a pursuer could reach
    # it within 5 s (and not uav2): uav3 cannot be held at the door, so uav2 waits for it
    # although its way left is the shorter; uav1 is far behind them
    told, x = near_the_target(pilots, target)
    near = EnemyObservation("p", target + [200.0, 170.0], 150.0, speed_max=20.0)  # reach 250 m
    assert pilots[1].goes_before(told[2], [near]) and not pilots[2].goes_before(told[1], [near])
    assert pilots[2].door_cap(x[2], told, [near]) is None  # never held: it must be free to flee
    cap = pilots[1].door_cap(x[1], told, [near])
    assert cap is not None and cap < 0.0  # uav2, inside the door, backs out for it
    # with no pursuer near either, the shorter way left goes first again
    assert pilots[1].door_cap(x[1], told, []) is None
    assert pilots[2].door_cap(x[2], told, []) is not None


@pytest.mark.parametrize("mode", ["nominal", "closed_loop", "minmax"])
def test_an_escaping_uav_tells_the_others_the_escape_it_flies_to_the_end_of_its_turn(mode):
    from uav_mpc.planners import EnemyObservation

    s, p = pilot(0, mode)
    pursuer = EnemyObservation("middle-2", np.array([2200.0, 1700.0]), 250.0, reach_speed=20.0,
                               speed_max=20.0)
    ahead = np.array([0.6, 0.8])  # straight at its range at 60 m/s, 40 m from its edge
    x = np.concatenate([pursuer.position - 290.0 * ahead, 60.0 * ahead, np.zeros(2)])
    dt, told, flown = s.planner.dt, None, []
    for k in range(25):  # the escape turns it round (5 s; the plan's horizon is 2 s)
        plan = p.plan(k * dt, x, [pursuer], None, [])
        assert plan.status == "escape"
        told = told or p.latest
        v = x[2:4] + dt * plan.u
        x = np.concatenate([x[:2] + 0.5 * dt * (x[2:4] + v), v, plan.u])
        flown.append(x[:2])
    # the others keep their discs about the plan told within a 10 m tube: the escape, as flown
    off = np.hypot(*(np.array(flown) - told.positions(dt * np.arange(1, 26))).T)
    assert off.max() < 1.0


def test_a_plan_across_the_disc_of_a_uav_ranked_before_is_not_committed_to_though_escapes_are():
    from uav_mpc.planners.apart import escape_apart
    from uav_mpc.planners.safety import certify, densified

    rows, escapes, far, dt, N, own = straight_plan_of_uav2()
    # another UAV crosses the plan's line northwards where the plan is at t = 4 s (200 m on),
    # at 60 m/s: gone far north by the time any escape from the plan's end gets there
    crossing = np.array([200.0, -240.0]) + np.outer(np.arange(41), [0.0, 30.0])
    for ahead, committed in ((True, False), (False, True)):  # uav2 keeps clear of uav1 only
        rows.neighbours = [NeighbourPlan("uav1" if ahead else "uav3", 0.0, dt, crossing,
                                         60.0, 20.0, ahead=ahead)]
        apart = escape_apart(rows)
        verdict = certify(own, dt, far, escapes, 10.0, apart)
        assert verdict.accepted and (verdict.steps == N) == committed
        # from the plan's end every escape the platforms leave is clear of the crossing UAV
        pos, w, _ = escapes.at(own[N, :2], own[N, 2:4], own[N, 4:6])
        assert (apart(pos, w, escapes.times, N * dt, ahead_only=True)[0] >= 1).all()
    # the prefix committed to keeps 60 m and the tube from the crossing UAV's plan
    rows.neighbours = [NeighbourPlan("uav1", 0.0, dt, crossing, 60.0, 20.0, ahead=True)]
    k = certify(own, dt, far, escapes, 10.0, escape_apart(rows)).steps
    points, times, _ = densified(own[1:k + 1, :2], own[0, :2], dt)
    plan = rows.neighbours[0]
    gap = np.hypot(*(points - plan.positions(times)).T) - 60.0 - plan.tube(times, 0.0)
    assert k < N and gap.min() >= 0.0


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_a_uav_flying_its_plan_tells_the_trajectory_it_flies_if_it_plans_nothing_more(mode):
    from uav_mpc.planners import EnemyObservation

    s, p = pilot(0, mode)
    pursuer = EnemyObservation("middle-2", np.array([2200.0, 1700.0]), 250.0, reach_speed=20.0,
                               speed_max=20.0)
    ahead = np.array([0.6, 0.8])  # at its range at 60 m/s, 500 m from its edge
    x = np.concatenate([pursuer.position - 750.0 * ahead, 60.0 * ahead, np.zeros(2)])
    plan = p.plan(0.0, x, [pursuer], None, [])
    assert plan.status != "escape"  # the plan is flown: an escape certified from where it leads
    told, dt = p.latest, s.planner.dt
    # what it flies with no new command: its commitment (the plan's prefix, then the escape)
    inputs = p.planner.committed_inputs(plan)
    flown, y = [], x.copy()
    for u in inputs:
        v = y[2:4] + dt * u
        y = np.concatenate([y[:2] + 0.5 * dt * (y[2:4] + v), v, u])
        flown.append(y[:2])
    assert len(flown) > p.planner.setup.horizon  # beyond the plan: the escape's turn
    off = np.hypot(*(np.array(flown) - told.positions(dt * np.arange(1, len(flown) + 1))).T)
    assert off.max() < 1.0
