"""An aircraft's dash onto the target: banked turns at the escapes' law, flown once certified."""

from dataclasses import replace

import numpy as np

from uav_mpc.assumptions import AIRCRAFT_DASH_PASS_M
from uav_mpc.mission import summarise
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner
from uav_mpc.planners.dash_turns import fly_dashes
from uav_mpc.planners.safety import Reach, certify
from uav_mpc.planners.stages.aircraft_dash import AircraftDash
from uav_mpc.simulation import simulate
from uav_mpc.stress import aircraft_layouts, stress_layouts

DT, JERK, A_N, TOP, LOW, CAP = 0.2, 2.5, 0.8 * 9.81, 46.0, 26.0, 15.0
WIND = np.array([4.0, -3.0])
#: the aircraft's planner: a J3Cub-like envelope, its roll rate and roll lag, the filter on
AIRCRAFT = dict(dt=DT, horizon=20, q=1.0, r=10.0, speed_max=TOP, accel_max=CAP,
                speed_min=LOW, accel_normal_max=9.81, accel_forward_max=0.66,
                accel_brake_max=0.65, jerk_max=JERK, roll_lag_s=0.6, wind=WIND,
                safety="reachable")


def dashes(x, target, holds_deg=(0.0,), hold_s=(0.0,), steps=300):
    """fly_dashes from x (6,) onto ``target``: each hold heading (deg from the air velocity)
    for each hold time (s)."""
    air = x[2:4] - WIND
    base = np.arctan2(air[1], air[0])
    ang = np.radians([h for h in holds_deg for _ in hold_s]) + base
    holds = np.column_stack([np.cos(ang), np.sin(ang)])
    steps_held = np.array([round(t / DT) for _ in holds_deg for t in hold_s], np.int64)
    return fly_dashes(x, WIND, target, holds, steps_held, DT, JERK, A_N, TOP, CAP, LOW,
                      0.66 * DT, steps, 21, 0, AIRCRAFT_DASH_PASS_M)


def normal_part(X):
    """The normal (left) part of each command u_k (on x_k) on the air velocity at x_{k-1}."""
    air = X[:-1, 2:4] - WIND
    t = air / np.hypot(*air.T)[:, None]
    u = X[1:, 4:6]
    return t[:, 0] * u[:, 1] - t[:, 1] * u[:, 0]


def test_a_target_inside_the_turning_circle_is_met_on_a_loop_back_not_by_circling_it():
    # 33 m/s east; the target 150 m to the left, 100 m ahead: inside the 140 m turning circle
    x = np.array([0.0, 0.0, 33.0, 0.0, 0.0, 0.0])
    target = np.array([100.0, 150.0])
    X, arrive, flown = dashes(x, target, hold_s=(0.0, 3.0, 6.0))
    pursuit = np.hypot(*(X[0, 1:flown[0] + 1, :2] - target).T)
    assert pursuit[:100].min() > 2 * AIRCRAFT_DASH_PASS_M  # 20 s circling it (the wind drifts it)
    looped = arrive[1:][arrive[1:] > 0]
    assert len(looped) and looped.min() < 0.6 * (arrive[0] if arrive[0] > 0 else flown[0])
    c = 1 + int(np.argmin(np.where(arrive[1:] > 0, arrive[1:], 10**9)))
    assert np.hypot(*(X[c, arrive[c], :2] - target)) <= AIRCRAFT_DASH_PASS_M


def test_a_dash_banks_within_the_limit_and_rolls_no_faster_than_the_rate():
    x = np.array([0.0, 0.0, 20.0, 25.0, 1.0, -2.0])
    X, arrive, flown = dashes(x, np.array([-400.0, 300.0]), holds_deg=(0.0, -120.0),
                              hold_s=(0.0, 6.0))
    assert np.all(arrive > 0)
    for c in range(len(arrive)):
        states = X[c, :flown[c] + 1]
        normal = normal_part(states)
        assert np.abs(normal).max() <= A_N + 1e-6
        assert np.abs(normal).max() > 0.9 * A_N  # it turned at the bank it may
        # the normal part moves by at most the roll rate a step (the track turns by a dt / s
        # meanwhile: the normal part of the last command on the new track moves a little)
        air = x[2:4] - WIND
        before = (air[0] * x[5] - air[1] * x[4]) / np.hypot(*air)  # the last command's
        assert np.abs(np.diff(np.concatenate([[before], normal]))).max() <= JERK * DT + 0.05
        assert np.all(np.abs(states[1:, 4:6]) <= CAP + 1e-9)
        # the states are the double integrator's: p_{k+1} = p_k + dt (v_k + v_{k+1}) / 2
        assert np.allclose(np.diff(states[:, 2:4], axis=0), DT * states[1:, 4:6])
        assert np.allclose(np.diff(states[:, :2], axis=0),
                           0.5 * DT * (states[:-1, 2:4] + states[1:, 2:4]))


def test_in_a_crosswind_the_dash_aims_its_ground_track_through_the_target():
    x = np.array([0.0, 0.0, 0.0, 33.0, 0.0, 0.0])
    target = np.array([0.0, 700.0])
    X, arrive, _ = dashes(x, target)
    assert arrive[0] > 0 and np.hypot(*(X[0, arrive[0], :2] - target)) <= AIRCRAFT_DASH_PASS_M
    assert abs(X[0, arrive[0], 0]) <= 0.1  # across the track; along it, the step's sampling


def planner_at(x, enemies):
    """A minmax aircraft planner's step from x (6,) among ``enemies``, the target at (300, 0)."""
    setup = PlannerSetup(target=np.array([300.0, 0.0]), disturbance_bound=2.0, **AIRCRAFT)
    planner = make_planner("minmax", setup)
    return planner, planner.plan(x, enemies)


def test_an_aircraft_dashes_onto_the_target_only_when_the_filter_certifies_the_whole_dash():
    # 260 m short of the target, flying past it: the dash turns onto it
    x = np.array([40.0, -60.0, 33.0, 8.0, 0.0, 0.0])
    far = [EnemyObservation("s", np.array([2000.0, 2000.0]), 300.0)]
    planner, plan = planner_at(x, far)
    assert plan.status == "dash"
    stage = next(s for s in planner.stages if isinstance(s, AircraftDash))
    X, arrive, flown = stage._run(x, planner.setup.target)
    first = X[int(np.argmin(np.where(arrive > 0, arrive, 10**9)))]
    assert np.allclose(plan.path, first[1:planner.setup.horizon + 1, :2])
    assert stage.safety.filter.last.accepted  # and the filter took it as it takes a plan
    # a pursuer at 12 m/s, 420 m beyond the target: its reachable disc (160 m + 12 m/s t)
    # reaches every dash's way before it arrives: none is certified, the MPC plans the step
    near = far + [EnemyObservation("p", np.array([720.0, 0.0]), 160.0, 0.0, 0.1, 12.0)]
    reach = Reach(np.array([[2000.0, 2000.0], [720.0, 0.0]]), np.array([300.0, 160.0]),
                  np.array([0.0, 12.0]))
    for c in np.flatnonzero(arrive > 0):
        k = int(arrive[c])
        verdict = certify(X[c, :k + 1], DT, reach, stage.escapes, 10.0)
        assert not (verdict.accepted and verdict.steps == k)
    _, refused = planner_at(x, near)
    assert refused.status != "dash"


def test_the_j3cub_whose_first_pass_was_pushed_off_the_target_reaches_it_on_a_dash():
    """mixed-s7302-001 (stress --seed 7302 --plant jsbsim --wind-max 8 --turbulence light):
    minmax's first pass went by 92 m off the target and the aircraft never got back in
    (no_safe_path at 300 s); the certified dash takes it onto the target, entering no range."""
    layouts = aircraft_layouts(stress_layouts(2, 7302, "mixed"), "J3Cub", turbulence="light",
                               wind_max=8.0, seed=7302)
    s = layouts[1]
    s = replace(s, planner=replace(s.planner, mode="minmax", time_budget=10.0))  # no deadline
    log = simulate(s)
    summary = summarise(log)
    assert summary["reached_target"] and summary["violation_steps"] == 0
    statuses = [row["status"] for row in log.trajectory]
    assert "dash" in statuses and statuses[-2] == "dash"  # it arrived on the dash
