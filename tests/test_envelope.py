"""The aircraft's envelope in the planner: speed floor, bank, thrust and rate rows, every mode."""

import dataclasses

import numpy as np
import pytest

from uav_mpc.assumptions import SAFETY_ENVELOPE_DRIFT_M
from uav_mpc.model import NX, UPREV, VEL
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner
from uav_mpc.planners.step import StepData
from uav_mpc.scenario import ScenarioError, parse_scenario, scenario_dict
from uav_mpc.simulation import simulate

MODES = ("nominal", "closed_loop", "minmax")
LIMITS = dict(speed_min=22.0, accel_normal_max=9.8, accel_forward_max=0.6,
              accel_brake_max=0.6, jerk_max=5.0)


def aircraft(s, **limits):
    """The scenario ``s`` flown by an aircraft with the envelope ``limits`` (default LIMITS)."""
    uav = dataclasses.replace(s.uav, velocity=np.array([30.0, 0.0]), speed_max=45.0,
                              accel_max=10.0, **(limits or LIMITS))
    return dataclasses.replace(s, uav=uav)


def along_track(u, v):
    """Tangential and normal (left) parts of inputs u (K, 2) along velocities v (K, 2)."""
    t = v / np.hypot(*v.T)[:, None]
    return np.einsum("kd,kd->k", t, u), t[:, 0] * u[:, 1] - t[:, 1] * u[:, 0]


@pytest.mark.parametrize("mode", MODES)
def test_every_flown_command_is_within_the_envelope_on_the_current_track(scenario, mode):
    s = aircraft(scenario("thesis-7.1"))
    # no wall-clock budget: a loaded machine would end a step `deadline`, which is not the claim
    planner = make_planner(mode, PlannerSetup.from_scenario(s, time_budget=60.0))
    x = np.concatenate([s.uav.position, s.uav.velocity, np.zeros(2)])
    obs = [EnemyObservation(e.id, e.position, e.range + e.buffer) for e in s.enemies]
    banks = []
    for _ in range(40):  # the plan re-made from where it said the UAV would be
        plan = planner.plan(x, obs)
        assert plan.status == "optimal"
        states = planner._states(x - planner.x_ref, plan.v)
        (tangential,), (normal,) = along_track(plan.u[None], x[None, VEL])
        assert abs(normal) <= LIMITS["accel_normal_max"] + 1e-6
        assert -LIMITS["accel_brake_max"] - 1e-6 <= tangential
        assert tangential <= LIMITS["accel_forward_max"] + 1e-6
        # the speed floor is an inner approximation: it holds on the whole plan, whatever its track
        assert np.hypot(*states[1:, VEL].T).min() >= LIMITS["speed_min"] - 1e-6
        du = np.abs(np.diff(np.vstack([x[UPREV], plan.inputs]), axis=0))
        assert du[1:].max() <= LIMITS["jerk_max"] * s.planner.dt + 1e-6
        # the first may also take the last command back into the envelope of the turned track
        t0 = x[VEL] / np.hypot(*x[VEL])
        back = planner.rows["envelope"]._outside(x[UPREV], t0, np.array([-t0[1], t0[0]]))
        assert np.all(du[0] <= LIMITS["jerk_max"] * s.planner.dt + back + 1e-6)
        banks.append(abs(normal))
        x = states[1]
    assert max(banks) > 0.99 * LIMITS["accel_normal_max"]  # it turned to the target at the limit


def test_without_envelope_keys_the_planner_has_no_envelope_rows(scenario):
    s = scenario("thesis-7.1")
    planner = make_planner("minmax", PlannerSetup.from_scenario(s))
    assert not planner.rows["envelope"].active
    x = np.concatenate([s.uav.position, s.uav.velocity, np.zeros(NX - 4)])
    rows = planner.rows["envelope"].rows(StepData(x, [], None, 0.0, x - planner.x_ref))
    A, b = rows.A, rows.b
    assert A.shape == (0, 2 * s.planner.horizon) and b.shape == (0,)


def test_a_speed_floor_makes_waiting_an_orbit_not_a_hover(scenario):
    # No platform and the target right ahead: the thesis's double integrator stops on it; with
    # speed_min the UAV never flies slower than the floor, so it passes through and turns back.
    s = scenario("thesis-5.1")
    target = dataclasses.replace(s.target, position=np.array([1300.0, 400.0]), radius=1.0)
    s = dataclasses.replace(s, enemies=(), max_time=60.0, target=target)
    free = simulate(s, mode="nominal")
    floor = simulate(dataclasses.replace(s, uav=dataclasses.replace(s.uav, speed_min=12.0)),
                     mode="nominal")
    slowest = lambda log: min(np.hypot(r["vx"], r["vy"]) for r in log.trajectory)  # noqa: E731
    assert slowest(free) < 5.0
    assert slowest(floor) >= 12.0 - 0.2


def test_the_uav_block_takes_the_envelope_keys_and_writes_them_back(scenario):
    s = aircraft(scenario("thesis-7.1"))
    doc = scenario_dict(s)
    assert {k: doc["uav"][k] for k in LIMITS} == LIMITS
    again = parse_scenario(doc)
    assert again.uav.envelope() == s.uav.envelope()
    doc["uav"]["speed_min"] = 50.0
    with pytest.raises(ScenarioError, match=r"uav.speed_min: expected a speed < uav.speed_max"):
        parse_scenario(doc)
    doc["uav"]["speed_min"], doc["uav"]["jerk_max"] = 10.0, -1.0
    with pytest.raises(ScenarioError, match=r"uav.jerk_max: expected a finite number > 0"):
        parse_scenario(doc)


def test_a_plan_is_flyable_only_up_to_the_step_its_inputs_leave_the_envelope_on_its_own_track(
        scenario):
    s = aircraft(scenario("thesis-7.1"))
    rows = make_planner("nominal", PlannerSetup.from_scenario(s)).rows["envelope"]
    N, dt, a_n, brake = 15, s.planner.dt, LIMITS["accel_normal_max"], LIMITS["accel_brake_max"]

    def turning(braking):
        """A plan turning left at the bank limit from 30 m/s east, braking at ``braking``."""
        x = np.zeros((N + 1, NX))
        x[0, VEL] = (30.0, 0.0)
        for k in range(N):
            t = x[k, VEL] / np.hypot(*x[k, VEL])
            u = a_n * np.array([-t[1], t[0]]) - braking * t
            x[k + 1, VEL], x[k + 1, UPREV] = x[k, VEL] + dt * u, u
            x[k + 1, :2] = x[k, :2] + 0.5 * dt * (x[k, VEL] + x[k + 1, VEL])
        return x

    assert rows.flyable(turning(brake)) == N  # at the limits: all of it
    cut = rows.flyable(turning(3 * brake))  # braking at three times the drag
    assert 1 <= cut < N
    # the steps kept drift by at most SAFETY_ENVELOPE_DRIFT_M, the excess 2 brake integrated twice
    def drift(k):
        return 0.5 * (2 * brake) * (k * dt) ** 2

    assert drift(cut) <= SAFETY_ENVELOPE_DRIFT_M + 1e-9 < drift(cut + 1)
