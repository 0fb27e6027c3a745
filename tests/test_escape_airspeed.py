"""An aircraft's escapes are certified at every airspeed it may fly them at.

Near its bank limit a J3Cub cannot brake and trades height for speed: an escape certified at
the plan's 28.2 m/s was flown at 33.5-35 m/s on a wider turn and entered a range by 13 m
(mixed-s9937-016 minmax, docs/aircraft.md). The filter now scores each escape at its start's
airspeed and at the highest the aircraft may reach flying it (:meth:`Escapes.fastest`).
"""

import numpy as np
import pytest

from uav_mpc.flight_envelope import measure_envelope
from uav_mpc.jsbsim_plant import JsbsimPlant
from uav_mpc.planners.safety import Escapes, Reach, certify, escape_command, escape_margins
from uav_mpc.scenario import Wind


@pytest.fixture(scope="module")
def j3cub():
    """The J3Cub's envelope at the missions' dt, and the filter's escapes for it (no wind)."""
    env = measure_envelope("J3Cub", dt=0.5)
    block = env.uav_block()
    escapes = Escapes(block["speed_max"], block["accel_max"], block["speed_min"],
                      block["accel_normal_max"], block["accel_forward_max"], None,
                      jerk_max=block["jerk_max"], dt=0.5, lag=block["roll_lag_s"])
    return env, escapes


def test_the_escape_is_not_certified_when_only_its_slowest_flight_keeps_clear(j3cub):
    _, escapes = j3cub
    p, v, margin = np.zeros(2), np.array([28.2, 0.0]), 13.8  # the plan state of mixed-s9937-016
    slow, w, heads = escapes.at(p, v)
    fast, w_fast, _ = escapes.at(p, escapes.fastest(v))
    h = int(np.argmax(heads @ np.array([0.0, 1.0])))  # the left turn to north
    # a static disc of 100 m east of where the faster turn of the same escape rolls out on
    # north, 3 m into its way
    i = int(np.argmax(fast[h, :, 0] >= fast[h, :, 0].max() - 0.5))
    centre = fast[h, i] + np.array([100.0 - 3.0, 0.0])
    reach = Reach(centre[None], np.array([100.0]), np.zeros(1))
    # the escape at the start's airspeed keeps 20 m more than the margin, its dash too
    dash = slow[h, -1] + np.arange(0.0, 300.0, 0.2)[:, None] * w[h]
    assert np.hypot(*(np.vstack([slow[h], dash]) - centre).T).min() - 100.0 >= margin + 20.0
    assert np.hypot(*(fast[h] - centre).T).min() - 100.0 < 0.0  # the faster one enters
    score, _ = escape_margins(p, v, 0.0, reach, escapes, margin)
    assert score[h] < margin
    # a plan ending there is not committed to with that escape
    states = np.zeros((2, 6))
    states[:, 2:4] = v
    states[1, :2] = v * 0.5
    verdict = certify(states, 0.5, Reach(centre[None] + v * 0.5, np.array([100.0]), np.zeros(1)),
                      escapes, margin)
    assert not (verdict.accepted and verdict.heading @ heads[h] > 0.999)


def test_a_plan_that_brakes_is_certified_at_the_airspeed_it_braked_from(j3cub):
    _, escapes = j3cub
    v0, v1 = np.array([32.0, 0.0]), np.array([28.2, 0.0])
    faster = np.hypot(*escapes.fastest(v1, air_top=32.0))
    assert faster == pytest.approx(min(32.0 + escapes.gain, escapes.speed_max))
    assert faster > np.hypot(*escapes.fastest(v1))
    assert np.hypot(*escapes.fastest(v0)) == pytest.approx(faster)
    # the unicycle's escapes (no roll lag, no rate limit) are the thesis's: no faster family
    assert Escapes(60.0, 20.0).fastest(v0) is None


@pytest.mark.parametrize("start, seed", [(26.2, 21), (31.0, 22), (33.1, 23), (38.0, 24)])
def test_the_j3cub_flies_its_escape_turn_no_faster_than_certified(j3cub, start, seed):
    # the filter's escape law flown by the J3Cub's autopilot, the longest turn (half round)
    # from rest of the command, in light turbulence and 8 m/s of wind: seeds the gain was not
    # measured on
    env, calm = j3cub
    wind = Wind(8.0, 70.0 * seed).velocity
    escapes = Escapes(calm.speed_max, calm.accel_max, calm.speed_min, calm.a_n_flown,
                      calm.a_f, wind, jerk_max=calm.jerk, dt=0.5, lag=calm.lag)
    plant = JsbsimPlant("J3Cub", np.zeros(2), np.array([start, 0.0]) + wind, wind, "light",
                        seed, **env.plant_arguments())
    v0 = plant.velocity
    top = float(np.hypot(*(escapes.fastest(v0) - wind)))
    heading = -(v0 - wind) / np.hypot(*(v0 - wind))
    u, fastest = np.zeros(2), 0.0
    for _ in range(60):  # 30 s: rolled in, half round and rolled out
        air = plant.velocity - wind
        if air @ heading / np.hypot(*air) > 0.99:
            break
        u = escape_command(plant.velocity, heading, 0.5, escapes, u)
        plant.step(u, 0.5)
        fastest = max(fastest, float(np.hypot(*(plant.velocity - wind))))
    else:
        pytest.fail("the escape did not turn round in 30 s")
    assert fastest <= top
