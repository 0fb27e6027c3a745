"""The JSBSim plant, its measured envelope, wind, and a short mission flown by a real J3Cub."""

import dataclasses

import numpy as np
import pytest

from uav_mpc.assumptions import FLIGHT_ALTITUDE_M, GRAVITY
from uav_mpc.flight_envelope import (
    _Estimate,
    _plant,
    aircraft_layout,
    fit_to_aircraft,
    measure_envelope,
    start_certified,
)
from uav_mpc.jsbsim_plant import AircraftError, JsbsimPlant
from uav_mpc.mission import TRAJECTORY_COLUMNS, summarise
from uav_mpc.plant import UnicyclePlant, make_plant
from uav_mpc.scenario import Wind, with_plant
from uav_mpc.simulation import simulate
from uav_mpc.stress import aircraft_layouts, stress_layouts


@pytest.mark.parametrize("aircraft, speed", [("J3Cub", 33.0), ("c172x", 45.0)])
def test_an_aircraft_of_the_wheel_starts_trimmed_at_the_start_state_in_the_wind(
        aircraft, speed, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    wind = np.array([3.0, -4.0])
    start = np.array([speed * 0.6, speed * 0.8]) + wind  # ground velocity
    plant = JsbsimPlant(aircraft, np.array([100.0, -50.0]), start, wind)
    np.testing.assert_allclose(plant.velocity, start, atol=0.05)
    assert plant.airspeed_mps == pytest.approx(speed, abs=0.05)
    np.testing.assert_allclose(plant.position, [100.0, -50.0], atol=1e-6)
    assert plant.altitude_m == pytest.approx(FLIGHT_ALTITUDE_M, abs=0.1)
    plant.step(np.zeros(2), 5.0)
    # it flies on at its trimmed airspeed: the ground track moves by (air + wind) t
    np.testing.assert_allclose(plant.position, [100.0, -50.0] + 5.0 * start, atol=3.0)
    assert not list(tmp_path.iterdir())  # no JSBSim log file (c172x asks for one) left behind


def test_an_unknown_aircraft_is_refused_with_the_names_of_the_wheels():
    with pytest.raises(AircraftError, match=r"plant.aircraft: expected an aircraft of the jsbsim "
                                            r"wheel \(.*J3Cub.*\), got 'Cessna9'"):
        JsbsimPlant("Cessna9", np.zeros(2), np.array([30.0, 0.0]))


def test_the_unicycle_drifts_with_the_steady_wind(scenario):
    s = with_plant(scenario("thesis-5.1"), wind=(5.0, 90.0))  # from the east: drift to -x
    plant = make_plant(s)
    assert isinstance(plant, UnicyclePlant)
    np.testing.assert_allclose(plant.velocity, s.uav.velocity)  # the ground velocity at t = 0
    plant.step(np.zeros(2), 10.0)
    np.testing.assert_allclose(plant.position, s.uav.position + 10.0 * s.uav.velocity, atol=1e-9)
    assert plant.airspeed_mps == pytest.approx(np.hypot(*(s.uav.velocity - [-5.0, 0.0])))


def test_the_envelope_is_measured_by_flying_the_aircraft():
    env = measure_envelope("J3Cub")
    assert 18.0 <= env.trim_speed_min < env.speed_min < env.cruise < env.speed_max <= 60.0
    assert env.accel_normal_max == pytest.approx(GRAVITY, abs=0.3)  # 45 deg bank
    assert 0.3 <= env.accel_forward_max <= 1.2 and 0.3 <= env.accel_brake_max <= 1.2
    assert env.roll_time_constant_s <= 1.0
    # the bound covers every tracking error flown with random admissible commands
    assert env.tracking_p99 <= env.tracking_max < env.disturbance_bound
    # and the errors of random commands it was not measured on (the bound is made from the max)
    for seed in (1, 2, 3):
        assert measure_envelope("J3Cub", seed=seed).tracking_max <= env.disturbance_bound
    block = env.uav_block()
    assert block["accel_max"] == pytest.approx(env.accel_normal_max + env.disturbance_bound)
    assert block["jerk_max"] == env.jerk_max


def test_the_bound_covers_turns_at_the_bank_limit_commanded_on_an_estimated_track():
    env = measure_envelope("J3Cub", 0.5, 8.0, "light", measurement_std=2.0)
    assert env.measurement_std == 2.0
    # a mission's long turns at the bank limit and their reversals: 12 s each way, commands
    # within the envelope split on the track of a Kalman estimate fed 2 m fixes, in the wind
    dt, n = 0.5, np.array([[0.0, -1.0], [1.0, 0.0]])
    for seed in (7, 8):
        plant = _plant("J3Cub", env.cruise, Wind(8.0, 0.0).velocity, "light", seed,
                       **env.plant_arguments())
        estimate = _Estimate(plant, dt, env.tracking_rms, 2.0, np.random.default_rng(seed))
        u, w = np.zeros(2), []
        for k in range(240):
            v = plant.velocity
            air = estimate(plant, u) - plant.wind
            t = air / np.hypot(*air)
            slow = plant.airspeed_mps < env.speed_min + 2.0  # the rows' speed floor
            goal = (env.accel_forward_max if slow else 0.0) * t + (
                1.0 if (k // 24) % 2 else -1.0) * env.accel_normal_max * (n @ t)
            u = u + np.clip(goal - u, -env.jerk_max * dt, env.jerk_max * dt)
            a_t, a_n = float(t @ u), float((n @ t) @ u)
            u = (np.clip(a_t, -env.accel_brake_max, env.accel_forward_max) * t
                 + np.clip(a_n, -env.accel_normal_max, env.accel_normal_max) * (n @ t))
            plant.step(u, dt)
            w.append(np.abs((plant.velocity - v) / dt - u).max())
        assert max(w) <= env.disturbance_bound


def test_the_scenario_can_only_narrow_the_aircraft_envelope(scenario):
    env = measure_envelope("J3Cub")
    s = with_plant(scenario("thesis-7.1"), "jsbsim")
    narrow = dataclasses.replace(s.uav, speed_max=40.0, accel_max=5.0)
    fitted = fit_to_aircraft(dataclasses.replace(s, uav=narrow), env)
    assert fitted.uav.speed_max == 40.0 and fitted.uav.accel_max == 5.0
    wide = fit_to_aircraft(s, env)  # the thesis's 60 m/s and 20 m/s^2 are beyond the Cub
    assert wide.uav.speed_max == env.speed_max
    assert wide.uav.accel_normal_max == env.accel_normal_max
    assert wide.uav.speed_min == env.speed_min
    assert np.hypot(*wide.uav.velocity) == pytest.approx(env.speed_min)  # 20 m/s raised
    assert wide.planner.disturbance_bound == env.disturbance_bound


def test_a_short_mission_on_a_j3cub_in_wind_and_turbulence_banks_and_keeps_out(scenario):
    s = aircraft_layout(scenario("thesis-7.1"), "J3Cub", (6.0, 135.0), "light")
    s = dataclasses.replace(s, max_time=40.0)
    log = simulate(s, mode="minmax")
    summary = summarise(log)
    assert summary["plant"] == "jsbsim:J3Cub"
    assert summary["violation_steps"] == 0
    assert summary["disturbance_bound_mps2"] > 0
    assert summary["tracking_error_p99_mps2"] <= summary["disturbance_bound_mps2"]
    assert {"roll_deg", "airspeed_mps", "altitude_m"} <= set(TRAJECTORY_COLUMNS)
    roll = np.array([r["roll_deg"] for r in log.trajectory])
    airspeed = np.array([r["airspeed_mps"] for r in log.trajectory])
    altitude = np.array([r["altitude_m"] for r in log.trajectory])
    # it turns by banking: the bank follows the commands' atan(a_n / g) on the track (with lag)
    u = np.array([[r["ux"], r["uy"]] for r in log.trajectory[:-1]])
    v = np.array([[r["vx"], r["vy"]] for r in log.trajectory[:-1]]) - s.wind.velocity
    t = v / np.hypot(*v.T)[:, None]
    asked = np.degrees(np.arctan2(-(t[:, 0] * u[:, 1] - t[:, 1] * u[:, 0]), GRAVITY))
    assert np.abs(roll).max() > 5.0
    assert np.corrcoef(asked, roll[1:])[0, 1] > 0.9  # at the end of each command's step
    assert airspeed.min() >= 20.0  # above the Cub's slowest level flight
    assert np.abs(altitude - FLIGHT_ALTITUDE_M).max() <= 25.0


def test_a_committed_turn_the_aircraft_lags_behind_is_flown_back_onto_the_states_certified():
    # mixed-s23-004 on a J3Cub (wind 2.3 m/s, light turbulence): nothing new certified, the
    # filter flew its committed plan and escape open loop, and its roll lag carried it 45 m
    # off them into a 12 m/s pursuer's range (34 m deep, 9 steps)
    layouts = aircraft_layouts(stress_layouts(12, 23, "mixed"), "J3Cub", turbulence="light",
                               wind_max=8.0, seed=23)
    s = layouts[4]
    assert s.name == "mixed-s23-004"
    summary = summarise(simulate(s, mode="nominal"))
    assert summary["escape_steps"] > 0  # the filter flew what it had committed to
    assert summary["violation_steps"] == 0
    assert summary["reached_target"]


def test_a_start_the_aircraft_cannot_turn_away_from_moves_back_until_its_escape_is_certified():
    # mixed-s5101-005 on a J3Cub (wind 6.8 m/s, light turbulence): the layout drawn for the
    # thesis's UAV starts 171 m short of a pursuer's range, heading for it at 40 m/s over the
    # ground; no escape was certified from the start and every mode entered the range by 13 m
    drawn = stress_layouts(6, 5101, "mixed")
    fitted = aircraft_layouts(drawn, "J3Cub", turbulence="light", wind_max=8.0, seed=5101)
    s = fitted[5]
    assert s.name == "mixed-s5101-005"
    there = dataclasses.replace(s, uav=dataclasses.replace(s.uav, position=drawn[5].uav.position))
    assert not start_certified(there)
    assert start_certified(s)
    back = s.uav.position - drawn[5].uav.position
    assert np.hypot(*back) > 0 and back @ s.uav.velocity < 0  # moved back along its heading
    for d, f in zip(drawn[:5], fitted[:5]):  # a start the aircraft can leave stays put
        np.testing.assert_array_equal(f.uav.position, d.uav.position)


@pytest.mark.slow
def test_from_the_start_moved_back_the_aircraft_keeps_out_where_from_the_drawn_one_it_entered():
    drawn = stress_layouts(6, 5101, "mixed")
    s = aircraft_layouts(drawn, "J3Cub", turbulence="light", wind_max=8.0, seed=5101)[5]
    there = dataclasses.replace(s, uav=dataclasses.replace(s.uav, position=drawn[5].uav.position))
    assert summarise(simulate(there, mode="nominal"))["violation_steps"] > 0
    summary = summarise(simulate(s, mode="nominal"))
    assert summary["violation_steps"] == 0
    assert summary["reached_target"]
