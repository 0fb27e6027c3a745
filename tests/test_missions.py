"""Claims of the thesis, checked by flying its missions headless (chapters 5-7).

The scenario files are the thesis's, unchanged; the ``scenario`` fixture sets them up for the
thesis's planner, straight at the target (``route: none``), as the claims on the MPC itself
(the deflection rule, the stall) are the thesis's. The planner's default adds a route above the
horizon (planners/route.py): minmax's margin is checked with it too, and the last test holds it
to what every thesis mission must keep.
"""

from dataclasses import replace

import numpy as np
import pytest

from uav_mpc.assumptions import VIOLATION_TOLERANCE_M
from uav_mpc.mission import summarise
from uav_mpc.simulation import simulate

pytestmark = pytest.mark.slow


def deepest_entry(log) -> float:
    """How far (m) the UAV ever got inside any true range (0 if never)."""
    _, c = log.clearances()
    return max(0.0, -float(c.min()))


def test_thesis_5_1_nominal_reaches_the_target_and_never_enters_a_range(scenario):
    log = simulate(scenario("thesis-5.1"), mode="nominal")
    assert log.reached_target
    assert deepest_entry(log) <= VIOLATION_TOLERANCE_M
    assert summarise(log)["violation_steps"] == 0


def test_thesis_6_1_closed_loop_and_nominal_fly_the_same_path(scenario):
    s = scenario("thesis-6.1")
    cl, nom = simulate(s, mode="closed_loop"), simulate(s, mode="nominal")
    assert cl.reached_target and nom.reached_target
    assert len(cl.trajectory) == len(nom.trajectory)
    gap = max(
        np.hypot(a["x"] - b["x"], a["y"] - b["y"]) for a, b in zip(cl.trajectory, nom.trajectory)
    )
    assert gap < 1.0
    assert deepest_entry(cl) <= VIOLATION_TOLERANCE_M


def test_thesis_6_2_closed_loop_under_process_noise_reaches_the_target_outside_the_ranges(
    scenario,
):
    log = simulate(scenario("thesis-6.2"))
    assert log.mode == "closed_loop" and log.reached_target
    assert deepest_entry(log) <= VIOLATION_TOLERANCE_M


@pytest.mark.parametrize("route", ["none", None], ids=["thesis planner", "with its route"])
def test_thesis_7_1_minmax_stays_out_under_bounded_noise_with_more_margin_than_closed_loop(
    scenario, route
):
    """Also with the route: it keeps the robust planner's worst-case tube out of the ranges."""
    s = scenario("thesis-7.1", route=route)
    seeds = (0, 1, 2)
    robust = [simulate(s, mode="minmax", seed=k) for k in seeds]
    plain = [simulate(s, mode="closed_loop", seed=k) for k in seeds]
    for log in robust:
        assert log.reached_target
        assert deepest_entry(log) <= VIOLATION_TOLERANCE_M
    # identical noise per seed: the disturbance stream does not depend on the planner
    for a, b in zip(robust, plain):
        assert a.trajectory[3]["wx"] == b.trajectory[3]["wx"]
    margin = {name: np.mean([log.clearances()[1].min() for log in logs])
              for name, logs in (("minmax", robust), ("closed_loop", plain))}
    assert margin["minmax"] > margin["closed_loop"]


def proximity(log, within: float = 200.0) -> float:
    """Integral over time of how deep the UAV was in a band of ``within`` m around the range."""
    _, c = log.clearances()
    return float(np.sum(np.clip(within - c.min(axis=1), 0, None)) * log.dt)


def test_head_on_deflection_passes_the_platform_and_more_deflection_stays_further(scenario):
    runs = {deg: simulate(scenario(f"head-on-{deg}")) for deg in (0, 30, 45)}
    for log in runs.values():
        assert deepest_entry(log) <= VIOLATION_TOLERANCE_M
    assert runs[30].reached_target and runs[45].reached_target
    assert proximity(runs[45]) < proximity(runs[30])  # Fig 5.7


def test_head_on_without_deflection_stalls_and_ends_at_max_time(scenario):
    """The thesis's planner (its straight-line half-planes) stalls head-on. With the
    half-planes along the plan the symmetric stall is a knife edge that rounding decides: with
    numpy 2.4.6 and daqp 0.11.0 the UAV slides round the range (0.03 m clear) to the target."""
    s = scenario("head-on-0")
    s = replace(s, planner=replace(s.planner, constraints="thesis"))
    log = simulate(s)
    summary = summarise(log)
    assert summary["reached_target"] is False
    assert summary["time_s"] == pytest.approx(s.max_time)
    assert summary["end_reason"] == "max_time"


@pytest.mark.parametrize("name", ["thesis-5.1", "thesis-6.1", "thesis-6.2", "thesis-7.1",
                                  "head-on-0", "head-on-30", "head-on-45"])
def test_with_its_route_every_thesis_mission_reaches_the_target_outside_the_ranges(
    scenario, name
):
    summary = summarise(simulate(scenario(name, route=None)))
    assert summary["reached_target"] and summary["violation_steps"] == 0
