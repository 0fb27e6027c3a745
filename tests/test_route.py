"""The route above the horizon: which side of each platform, the goal the MPC steers to, and
the way out when pursuers close in."""

import numpy as np
import pytest

from uav_mpc.assumptions import ROUTE_CLEARANCE_M, ROUTE_LOOKAHEAD_S, ROUTE_MAX_DISCS
from uav_mpc.mission import summarise
from uav_mpc.planners.route import (
    DASH,
    DIRECT,
    FLEE,
    ROUTED,
    Discs,
    Route,
    carrot,
    flee_heading,
    must_turn_away,
    plan_route,
    shortest_route,
)
from uav_mpc.simulation import simulate


def discs(*platforms) -> Discs:
    """Discs from (x, y, radius, speed) tuples; a mobile one is pursuing at its speed."""
    a = np.array(platforms, float).reshape(-1, 4)
    return Discs(a[:, :2], a[:, 2], a[:, 3], a[:, 3], np.full(len(a), 0.1))


def segment_clearance(path: np.ndarray, centre: np.ndarray) -> float:
    """Least distance (m) from ``centre`` to the polyline ``path``."""
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(np.einsum("kd,kd->k", centre - a, ab) / np.einsum("kd,kd->k", ab, ab), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * ab - centre).T)))


def test_the_route_goes_round_a_platform_on_the_shorter_side_and_never_through_it():
    start, target = np.array([0.0, 0.0]), np.array([2000.0, 0.0])
    centre = np.array([1000.0, -60.0])  # a little south of the line: the north side is shorter
    path = shortest_route(start, target, centre[None], np.array([300.0]))
    assert path is not None
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], target)
    assert segment_clearance(path, centre) >= 300.0 - 1e-6
    assert np.max(path[:, 1]) > 200.0 and np.min(path[:, 1]) >= -1e-9  # north of the platform
    assert np.sum(np.hypot(*np.diff(path, axis=0).T)) < 1.1 * np.pi * 300.0 + 1400.0


def test_nothing_in_the_way_gives_the_target_and_a_closed_ring_gives_no_route():
    start, target = np.array([0.0, 0.0]), np.array([2000.0, 0.0])
    clear = shortest_route(start, target, np.array([[1000.0, 800.0]]), np.array([300.0]))
    np.testing.assert_array_equal(clear, np.vstack([start, target]))
    ring = 600.0 * np.column_stack([np.cos(np.arange(8) * np.pi / 4),
                                    np.sin(np.arange(8) * np.pi / 4)]) + target
    assert shortest_route(start, target, ring, np.full(8, 260.0)) is None  # gaps < 0


def test_the_carrot_runs_ahead_along_the_route_from_the_nearest_point():
    path = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 500.0]])
    np.testing.assert_allclose(carrot(path, np.array([50.0, -20.0]), 150.0), [100.0, 100.0])
    np.testing.assert_allclose(carrot(path, np.array([0.0, 0.0]), 1e4), [100.0, 500.0])


def test_the_goal_is_the_target_on_an_open_field_and_on_the_route_behind_a_platform():
    target = np.array([3000.0, 0.0])
    route = Route(target, speed_max=60.0, accel_max=20.0)
    p, v = np.zeros(2), np.array([20.0, 0.0])
    np.testing.assert_array_equal(route.goal(p, v, discs((1500.0, 900.0, 300.0, 0.0)), 0.0),
                                  target)
    assert route.kind == DIRECT
    blocked = Route(target, 60.0, 20.0)
    goal = blocked.goal(p, v, discs((1500.0, 0.0, 300.0, 0.0)), 0.0)
    assert blocked.kind == ROUTED
    assert np.hypot(*goal) == pytest.approx(ROUTE_LOOKAHEAD_S * 60.0, rel=1e-6)
    assert abs(goal[1]) > 50.0  # steering off the line, to one side of the platform


def test_a_pursuer_closing_in_makes_the_uav_flee_away_from_it_at_speed():
    """30 m from the edge of an active 25 m/s pursuer's range: the goal is far from it."""
    target = np.array([3000.0, 0.0])
    route = Route(target, 60.0, 20.0)
    p, v = np.zeros(2), np.array([40.0, 0.0])
    pursuer = discs((330.0, 0.0, 300.0, 25.0))  # between the UAV and the target
    goal = route.goal(p, v, pursuer, 0.0)
    assert route.kind == FLEE
    away = (goal - p) @ (p - pursuer.centres[0]) / np.hypot(*(p - pursuer.centres[0]))
    assert away > 0.5 * np.hypot(*(goal - p))  # within 60 deg of straight away
    heading = flee_heading(p, v, target, pursuer, 60.0, 20.0)
    assert heading @ np.array([-1.0, 0.0]) > 0.5


def test_after_an_alarm_the_uav_flees_for_a_while_then_takes_the_route_again():
    target = np.array([3000.0, 0.0])
    route = Route(target, 60.0, 20.0)
    far = discs((1500.0, 900.0, 300.0, 0.0))
    route.goal(np.zeros(2), np.array([20.0, 0.0]), far, 0.0)
    route.alarm()
    route.goal(np.zeros(2), np.array([20.0, 0.0]), far, 1.0)
    assert route.kind == FLEE
    route.goal(np.zeros(2), np.array([20.0, 0.0]), far, 10.0)
    assert route.kind == DIRECT


def test_a_uav_that_came_close_to_a_static_platform_is_led_back_out_first():
    """10 m outside a static disc, beside it: the route starts straight away from the disc,
    out to its inflated radius, before going round."""
    centre = np.array([0.0, 0.0])
    p = np.array([0.0, 310.0])  # radius 300: 10 m out
    path = plan_route(p, np.array([2000.0, 0.0]), discs((0.0, 0.0, 300.0, 0.0)), 60.0)
    np.testing.assert_array_equal(path[0], p)
    out = path[1] - p
    assert out @ (p - centre) == pytest.approx(np.hypot(*out) * 310.0, rel=1e-9)  # radial
    assert np.hypot(*path[1]) >= 300.0 + ROUTE_CLEARANCE_M


def test_turning_away_depends_on_the_closing_speed_and_a_dash_is_taken_when_it_arrives_first():
    pursuer = discs((0.0, 450.0, 200.0, 25.0))  # 250 m from the UAV at the origin
    assert must_turn_away(np.zeros(2), np.array([0.0, 60.0]), pursuer, 20.0)  # flying at it
    assert not must_turn_away(np.zeros(2), np.array([0.0, -60.0]), pursuer, 20.0)  # away
    near_target = Route(np.array([0.0, -150.0]), 60.0, 20.0)
    goal = near_target.goal(np.zeros(2), np.array([0.0, 60.0]), pursuer, 0.0)
    assert near_target.kind == DASH  # 150 m behind it, before the pursuer gets there
    np.testing.assert_array_equal(goal, [0.0, -150.0])


def test_the_route_passes_the_head_on_platform_the_target_alone_stalls_in_front_of(scenario):
    """head-on-0 (Fig 5.6): flown straight at the target the UAV stalls at the platform until
    max_time; with the route it goes round and reaches the target, outside the range."""
    s = scenario("head-on-0")  # set up for the thesis planner (route: none)
    routed = summarise(simulate(s, route="graph"))
    assert routed["reached_target"] and routed["violation_steps"] == 0
    assert routed["min_clearance_m"] > 0.0 and routed["time_s"] < 0.2 * s.max_time


def field(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Centres (count, 2) m and radii (count,) m of a field of platforms across a 20 km track."""
    rng = np.random.default_rng(seed)
    centres = np.column_stack([rng.uniform(1000, 19000, count), rng.uniform(-3000, 3000, count)])
    return centres, rng.uniform(150, 400, count)


@pytest.fixture
def graphs(monkeypatch) -> list[tuple[np.ndarray, np.ndarray]]:
    """The discs (centres, radii) of every visibility graph a route search builds, in order."""
    import uav_mpc.planners.route as route

    built = []
    visibility = route.visibility_route

    def recorded(p, target, centres, radii, sides):
        built.append((centres, radii))
        return visibility(p, target, centres, radii, sides)

    monkeypatch.setattr(route, "visibility_route", recorded)
    return built


def test_a_field_of_200_platforms_is_routed_over_at_most_ROUTE_MAX_DISCS_graphs_of_as_many(
        graphs):
    centres, radii = field(200)
    start, target = np.array([0.0, 0.0]), np.array([20000.0, 0.0])
    path = shortest_route(start, target, centres, radii)
    assert path is not None and 0 < len(graphs) <= ROUTE_MAX_DISCS
    assert max(len(r) for _, r in graphs) == ROUTE_MAX_DISCS  # more in the way than a graph takes
    # the path keeps out of the nearest of the discs in the way (the first graph's are those)
    in_way = np.flatnonzero([segment_clearance(np.vstack([start, target]), c) < r
                             for c, r in zip(centres, radii)])
    nearest = in_way[np.argmin(np.hypot(*(centres[in_way] - start).T) - radii[in_way])]
    assert segment_clearance(path, centres[nearest]) >= radii[nearest] - 1e-6


@pytest.mark.parametrize("seed", range(10))
def test_a_capped_route_crosses_only_discs_farther_than_every_disc_it_was_searched_around(
        graphs, seed):
    centres, radii = field(200, seed)
    start, target = np.array([0.0, 0.0]), np.array([20000.0, 0.0])
    path = shortest_route(start, target, centres, radii)
    clearance = lambda c, r: np.hypot(*(c - start).T) - r  # noqa: E731
    crossed = [segment_clearance(path, c) < r - 1e-6 for c, r in zip(centres, radii)]
    assert np.min(clearance(centres[crossed], radii[crossed])) >= np.max(clearance(*graphs[-1]))


def test_with_at_most_ROUTE_MAX_DISCS_platforms_the_route_is_the_one_searched_over_all(graphs):
    start, target = np.array([0.0, 0.0]), np.array([20000.0, 0.0])
    for seed in range(20):  # platforms across the track, most of them in the way
        rng = np.random.default_rng(seed)
        centres = np.column_stack([np.linspace(1500, 18500, ROUTE_MAX_DISCS),
                                   rng.uniform(-300, 300, ROUTE_MAX_DISCS)])
        radii = rng.uniform(150, 400, ROUTE_MAX_DISCS)
        capped = shortest_route(start, target, centres, radii)
        every = shortest_route(start, target, centres, radii, max_discs=len(centres) + 1000)
        assert (capped is None and every is None) or np.array_equal(capped, every)
    assert max(len(r) for _, r in graphs) == ROUTE_MAX_DISCS  # the searches reached the cap


def test_a_route_search_needs_room_for_one_disc():
    with pytest.raises(ValueError, match="max_discs"):
        shortest_route(np.zeros(2), np.array([1000.0, 0.0]), np.zeros((0, 2)), np.zeros(0),
                       max_discs=0)


# --- the preparation phase (Route.prepare / Route.steer) ----------------------------------------

BEHIND = discs((1500.0, 0.0, 300.0, 0.0), (2200.0, 500.0, 250.0, 0.0))
IDS = ("sam-1", "sam-2")


def _state(route: Route) -> dict:
    """What a route carries from one step to the next, comparable with ==."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v)
            for k, v in vars(route).items() if k != "_prepared"}


def test_a_prepared_goal_is_the_goal_the_step_would_have_chosen_from_that_state():
    p, v = np.zeros(2), np.array([40.0, 0.0])
    prepared, plain = (Route(np.array([3000.0, 0.0]), 60.0, 20.0) for _ in range(2))
    for k in range(12):  # a route search due every ROUTE_REPLAN_S: one in every two steps
        t = 0.5 * k
        prepared.prepare(p, v, BEHIND, t, IDS)
        np.testing.assert_array_equal(prepared.steer(p, v, BEHIND, t, IDS),
                                      plain.goal(p, v, BEHIND, t))
        assert _state(prepared) == _state(plain)
        p = p + 0.5 * v


@pytest.mark.parametrize("step", ["later", "moved", "other platforms"])
def test_a_prepared_goal_that_no_longer_holds_is_chosen_anew_as_if_never_prepared(step):
    """Prepared for another time, from a position more than ROUTE_PREPARED_TOLERANCE_M off, or
    against other platforms: the step's goal and the route afterwards are those of a route
    that was never prepared."""
    from uav_mpc.assumptions import ROUTE_PREPARED_TOLERANCE_M

    p, v, t = np.zeros(2), np.array([40.0, 0.0]), 0.0
    prepared, plain = (Route(np.array([3000.0, 0.0]), 60.0, 20.0) for _ in range(2))
    prepared.prepare(p + [0.0, 400.0], v, BEHIND, t, IDS)  # replaced by the next one
    off = ROUTE_PREPARED_TOLERANCE_M + 1.0 if step == "moved" else ROUTE_PREPARED_TOLERANCE_M
    prepared.prepare(p + [0.0, off], v, BEHIND, t, IDS)
    ids = ("sam-1", "sam-3") if step == "other platforms" else IDS
    t = 0.5 if step == "later" else t
    goal = prepared.steer(p, v, BEHIND, t, ids)
    np.testing.assert_array_equal(goal, plain.goal(p, v, BEHIND, t))
    assert _state(prepared) == _state(plain)


@pytest.mark.parametrize("prepared_at, flown_at", [("far", "near"), ("near", "far")])
def test_the_turn_away_is_decided_on_the_steps_own_estimate(prepared_at, flown_at):
    """Prepared where the pursuer was far (no turn-away), flown where it is near (turn away),
    or the other way round: the step's goal is the one chosen at the step's own estimate, as
    if nothing had been prepared (the flight away from it, or the route on)."""
    target, v = np.array([3000.0, 0.0]), np.array([40.0, 0.0])
    pursuer = {"far": discs((900.0, 0.0, 300.0, 25.0)), "near": discs((330.0, 0.0, 300.0, 25.0))}
    assert must_turn_away(np.zeros(2), v, pursuer["near"], 20.0)
    assert not must_turn_away(np.zeros(2), v, pursuer["far"], 20.0)
    prepared, plain = (Route(target, 60.0, 20.0) for _ in range(2))
    prepared.prepare(np.zeros(2), v, pursuer[prepared_at], 0.0, ("pursuer",))
    assert (prepared.kind == FLEE) == (prepared_at == "near")
    goal = prepared.steer(np.zeros(2), v, pursuer[flown_at], 0.0, ("pursuer",))
    np.testing.assert_array_equal(goal, plain.goal(np.zeros(2), v, pursuer[flown_at], 0.0))
    assert (prepared.kind == FLEE) == (flown_at == "near")


def test_with_prepare_the_route_search_is_out_of_the_step_and_the_flight_keeps_out(
    scenario, monkeypatch
):
    """head-on-0 with the route, through simulate (which prepares after every command): every
    route search but step 0's runs in prepare; the UAV goes round the platform to the target."""
    from uav_mpc.planners import base
    from uav_mpc.planners import route as route_module

    searches = {"plan": 0, "prepare": 0}
    phase = ["prepare"]
    for name in ("plan", "prepare"):
        original = getattr(base.MpcPlanner, name)

        def timed(self, *args, _original=original, _name=name, **kwargs):
            phase[0] = _name
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(base.MpcPlanner, name, timed)
    search = route_module.plan_route

    def counted(*args, **kwargs):
        searches[phase[0]] += 1
        return search(*args, **kwargs)

    monkeypatch.setattr(route_module, "plan_route", counted)
    summary = summarise(simulate(scenario("head-on-0"), seed=0, route="graph"))
    assert summary["reached_target"] and summary["violation_steps"] == 0
    assert searches["prepare"] > 10 and searches["plan"] <= 1  # step 0 has nothing prepared
