"""The autopilot alone: the command's split, the bank law, and step responses on a real J3Cub."""

import math

import numpy as np
import pytest

from uav_mpc.assumptions import BANK_LIMIT_DEG, GRAVITY
from uav_mpc.autopilot import bank_for, split
from uav_mpc.flight_envelope import _along, _fly
from uav_mpc.jsbsim_plant import JsbsimPlant

DT = 0.2  # s, the planner's sample period the commands are held for


def cub(speed=33.0):
    """A J3Cub trimmed level at ``speed`` m/s heading east, with the speed loop's authority."""
    return JsbsimPlant("J3Cub", np.zeros(2), np.array([speed, 0.0]), speed_range=(26.0, 46.0),
                       authority=(0.65, 0.65), stall_speed=20.0)


def test_the_command_splits_into_tangential_and_normal_parts_on_the_air_track():
    a_t, a_n = split(np.array([1.0, 2.0]), np.array([0.0, 30.0]))  # flying north
    assert (a_t, a_n) == pytest.approx((2.0, -1.0))  # +x is to the right of a northbound track


def test_the_bank_is_atan_of_the_normal_acceleration_over_g_within_the_limit():
    limit = math.radians(BANK_LIMIT_DEG)
    assert bank_for(GRAVITY * math.tan(0.3), limit) == pytest.approx(-0.3)  # left: bank left
    assert bank_for(-3.0, limit) == pytest.approx(math.atan(3.0 / GRAVITY))
    assert bank_for(50.0, limit) == -limit and bank_for(-50.0, limit) == limit


@pytest.mark.parametrize("a_n", [3.0, -6.0, 9.0])
def test_a_normal_step_is_flown_as_a_banked_level_turn(a_n):
    plant = cub()
    rows = _fly(plant, lambda q: _along(q, 0.0, a_n), 8.0, DT)
    t, _, roll, alt, _, normal, _ = rows.T
    bank = math.degrees(bank_for(a_n, math.radians(BANK_LIMIT_DEG)))
    # a first-order lag of under a second: 63 % of the bank within 1 s
    assert t[np.flatnonzero(np.abs(roll) >= 0.63 * abs(bank))[0]] <= 1.0
    settled = t >= 3.0
    assert np.abs(normal[settled] - a_n).mean() <= 0.05 * abs(a_n) + 0.1
    assert np.abs(roll[settled] - bank).max() <= 3.0
    assert np.abs(alt - alt[0]).max() <= 12.0  # the altitude loop holds the plane level


def test_a_tangential_step_changes_the_airspeed_at_the_commanded_rate_and_holds_altitude():
    plant = cub()
    rows = _fly(plant, lambda q: _along(q, 0.5, 0.0), 6.0, DT)
    _, v, roll, alt, tangential, _, _ = rows.T
    assert v[-1] - v[0] == pytest.approx(0.5 * 6.0, abs=0.6)
    assert np.abs(tangential[5:] - 0.5).mean() <= 0.15
    assert np.abs(roll).max() <= 1.0 and np.abs(alt - alt[0]).max() <= 5.0


def test_beyond_the_bank_limit_the_autopilot_banks_no_further():
    plant = cub()
    rows = _fly(plant, lambda q: _along(q, 0.0, 20.0), 6.0, DT)
    _, _, roll, _, _, normal, _ = rows.T
    assert np.abs(roll).max() <= BANK_LIMIT_DEG + 3.0
    assert normal[-10:].mean() == pytest.approx(GRAVITY, abs=0.6)  # g tan(45 deg), not 20


def test_level_flight_with_no_command_stays_trimmed():
    plant = cub()
    rows = _fly(plant, lambda q: np.zeros(2), 10.0, DT)
    assert rows[:, 6].max() <= 0.1  # |w| per step, m/s^2
    assert np.abs(rows[:, 3] - rows[0, 3]).max() <= 1.0
