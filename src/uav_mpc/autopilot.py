"""The autopilot between the planner's acceleration command and a fixed-wing aircraft's controls.

The planner commands a horizontal acceleration u (2,) m/s^2 ENU, held for one sample period.
In steady wind the ground-frame acceleration is the air-relative one, so the autopilot splits
u on the current air track, unit vector t of the air velocity a = v - W, left normal n:

    a_t = t . u          tangential: the speed loop (throttle)
    a_n = n . u          normal: the bank phi_ref = atan(-a_n / g), |phi_ref| <= bank limit
                         (a coordinated level turn of bank phi accelerates by g tan(phi),
                          to the right for phi > 0, so a left acceleration needs phi < 0)

and runs four loops at the flight model's rate (every gain in :mod:`uav_mpc.assumptions`):

- roll: aileron = K_phi (phi_ref - phi) - K_p p; the closed loop is close to a first-order lag
  of about 0.5 s (docs/aircraft.md);
- altitude: pitch reference theta_ref = theta_trim + K_h (h_ref - h) - K_hdot h' (limited),
  elevator = elevator_trim - (K_theta (theta_ref - theta) - K_q q) - K_he int(h_ref - h)
  (positive elevator pitches the nose down in JSBSim's convention; the integral finds the
  elevator of level flight away from the trim speed); near the least airspeed the height held
  gives way to the speed (:class:`Autopilot`, ``stall_speed``);
- sideslip: rudder = -K_beta beta + K_r r_washed (positive rudder yaws left and raises beta);
- speed: the airspeed reference ramps from the airspeed at the command by a_t, throttle =
  throttle_trim + a_t / authority + K_v (v_ref - V), clipped to [0, 1], the reference held in
  [speed_min, speed_max].

The autopilot is plain arithmetic on the aircraft's state (:meth:`Autopilot.controls`): no
flight model, so its step responses are tested alone (tests/test_autopilot.py) and it flies
any aircraft that reports these quantities.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .assumptions import (
    AUTOPILOT_ALTITUDE_GAINS,
    AUTOPILOT_CLIMB_BACK_MPS,
    AUTOPILOT_PITCH_GAINS,
    AUTOPILOT_PITCH_LIMIT_RAD,
    AUTOPILOT_ROLL_GAINS,
    AUTOPILOT_SPEED_GAIN,
    AUTOPILOT_SPEED_MARGIN,
    AUTOPILOT_SPEED_PITCH,
    AUTOPILOT_TURN_PITCH_RAD,
    AUTOPILOT_YAW_GAINS,
    GRAVITY,
    STALL_SPEED_MARGIN,
)


class Trim(NamedTuple):
    """The trimmed flight the loops hold about: pitch (rad), throttle, elevator, altitude (m)."""

    pitch: float
    throttle: float
    elevator: float
    altitude: float


#: The altitude integral's bound (m s): its elevator share k_he int stays within +/- 1.
_H_INT_LIMIT = 1.0 / AUTOPILOT_ALTITUDE_GAINS[2]


def _clip(v: float, lo: float, hi: float) -> float:
    """The value v clipped to [lo, hi], in scalar arithmetic (numpy's clip costs microseconds)."""
    return lo if v < lo else hi if v > hi else float(v)


def split(u: np.ndarray, air_velocity: np.ndarray) -> tuple[float, float]:
    """Tangential and normal (left) parts (a_t, a_n) m/s^2 of a command u (2,) on the air track."""
    speed = float(np.hypot(*air_velocity))
    t = air_velocity / speed if speed > 0 else np.array([1.0, 0.0])
    return float(t @ u), float(-t[1] * u[0] + t[0] * u[1])


def bank_for(a_normal: float, bank_limit: float) -> float:
    """Bank phi_ref = atan(-a_n / g) within +/- bank_limit: a left acceleration banks left."""
    return _clip(math.atan2(-a_normal, GRAVITY), -bank_limit, bank_limit)


class Autopilot:
    """Roll, altitude, sideslip and speed loops tracking an acceleration command (module doc).

    Parameters
    ----------
    trim : the trimmed flight (:class:`Trim`).
    bank_limit : rad, the largest bank the normal command may ask for.
    speed_min, speed_max : m/s, the airspeed reference's bounds.
    authority : (forward, brake) m/s^2, the tangential acceleration at full and at idle throttle
        (the feed-forward of the speed loop: throttle per m/s^2).
    stall_speed : m/s, the slowest level flight: below speed_min the bank is capped to the load
        factor the airspeed can carry, (V / stall_speed)^2 / STALL_SPEED_MARGIN^2, and below
        speed_min + AUTOPILOT_SPEED_MARGIN the pitch reference gives up height for speed
        (AUTOPILOT_SPEED_PITCH). 0: no protection.

    Example
    -------
    >>> ap = Autopilot(Trim(0.0, 0.6, 0.0, 900.0), math.radians(45), 20.0, 45.0, (0.6, 0.6))
    >>> ap.command(np.array([0.0, 9.81]), np.array([30.0, 0.0]), 30.0)  # left: bank left
    >>> round(math.degrees(ap.bank_ref))
    -45
    """

    def __init__(self, trim: Trim, bank_limit: float, speed_min: float, speed_max: float,
                 authority: tuple[float, float], stall_speed: float = 0.0):
        self.trim = trim
        self.stall_speed = stall_speed
        self.bank_limit = bank_limit
        self.speed_min, self.speed_max = speed_min, speed_max
        self.authority = authority
        self.bank_ref = 0.0
        self.altitude_ref = trim.altitude  # m, the trim's unless a downdraft pushed it down
        self.accel_t = 0.0  # m/s^2, the tangential command
        self.speed_ref = speed_min  # m/s, ramps from the airspeed at the command
        self._h_int = 0.0  # m s, the altitude error's integral
        self._r_lp = 0.0  # rad/s, the yaw rate's low-pass (the washout of the yaw damper)
        self._feed_forward = 0.0  # throttle, the speed loop's share of the tangential command
        #: what :meth:`controls` reads every flight-model step, in one tuple (one attribute)
        self._constants = (*AUTOPILOT_ROLL_GAINS, *AUTOPILOT_ALTITUDE_GAINS,
                           *AUTOPILOT_PITCH_GAINS, *AUTOPILOT_YAW_GAINS, speed_min, speed_max,
                           stall_speed, trim.pitch, trim.elevator, trim.throttle, trim.altitude)

    def command(self, u: np.ndarray, air_velocity: np.ndarray, airspeed: float) -> None:
        """Take a new command u (2,) m/s^2 at the air velocity (2,) m/s and airspeed (m/s)."""
        accel_t, a_n = split(np.asarray(u, float), np.asarray(air_velocity, float))
        self.accel_t = accel_t
        self.bank_ref = bank_for(a_n, self.bank_limit)
        self.speed_ref = _clip(airspeed, self.speed_min, self.speed_max)
        fwd, brake, throttle = *self.authority, self.trim.throttle
        self._feed_forward = ((1.0 - throttle) * accel_t / fwd if accel_t >= 0
                              else throttle * accel_t / brake)

    def controls(self, airspeed: float, altitude: float, climb_rate: float, roll: float,
                 pitch: float, p: float, q: float, r: float, sideslip: float, dt: float
                 ) -> tuple[float, float, float, float]:
        """The controls for the next flight-model step of dt seconds from the aircraft's state.

        The state (SI, angles in rad): true airspeed (m/s), altitude and climb rate (m, m/s
        up), roll phi and pitch theta (phi > 0 right wing down), body rates p, q, r (rad/s),
        sideslip beta. Returns (aileron, elevator, rudder) in [-1, 1] and throttle in [0, 1].

        Scalar arithmetic on locals and floats passed one by one (it runs at the flight
        model's rate, through Python: no record is made per call): ``_clip`` written out
        inline, ``min(a, b)`` as ``b if b < a else a`` (``max`` likewise), the same operations
        in the same order as the loops of the module docstring.
        """
        (k_phi, k_p, k_h, k_hdot, k_he, k_theta, k_q, k_beta, k_r, tau_r, lo, hi, stall_speed,
         trim_pitch, trim_elevator, trim_throttle, trim_altitude) = self._constants
        bank_ref, slow = self.bank_ref, lo - airspeed
        if slow > 0 and stall_speed > 0:  # protect the speed before the turn and the height
            n = (airspeed / (stall_speed * STALL_SPEED_MARGIN)) ** 2
            cap = math.acos(min(1.0, 1.0 / n)) if n > 1.0 else 0.0
            bank_ref = _clip(bank_ref, -cap, cap)
        aileron = k_phi * (bank_ref - roll) - k_p * p
        # within AUTOPILOT_SPEED_MARGIN of speed_min the height gives way to the speed (a
        # downdraft the throttle cannot climb out of costs height, not airspeed): the altitude
        # held follows the aircraft down, and climbs back to the trim's once the speed is back
        short = slow + AUTOPILOT_SPEED_MARGIN if stall_speed > 0 else -1.0
        ref = self.altitude_ref
        if short > 0:
            ref = altitude if altitude < ref else ref
        else:
            up = ref + AUTOPILOT_CLIMB_BACK_MPS * dt
            ref = up if up < trim_altitude else trim_altitude
        self.altitude_ref = ref
        err = ref - altitude
        # the integral trims the elevator: away from the trim speed level flight needs another
        # elevator than the trim's, whatever the pitch (the pitch reference is limited)
        h_int = self._h_int + err * dt
        h_int = -_H_INT_LIMIT if h_int < -_H_INT_LIMIT else _H_INT_LIMIT if h_int > _H_INT_LIMIT \
            else h_int
        self._h_int = h_int
        # a level turn at bank phi needs 1/cos(phi) g of lift: the pitch up that gives it
        c = math.cos(roll)
        turn = (1.0 / (0.3 if 0.3 > c else c) - 1.0) * AUTOPILOT_TURN_PITCH_RAD
        dive = AUTOPILOT_SPEED_PITCH * short if short > 0 else 0.0
        lim = AUTOPILOT_PITCH_LIMIT_RAD
        pitch_up = k_h * err - k_hdot * climb_rate + turn - dive
        theta_ref = trim_pitch + (-lim if pitch_up < -lim else lim if pitch_up > lim else pitch_up)
        elevator = trim_elevator - (k_theta * (theta_ref - pitch) - k_q * q) - k_he * h_int
        lag = dt / tau_r
        r_lp = self._r_lp = self._r_lp + (r - self._r_lp) * (1.0 if 1.0 < lag else lag)
        rudder = -k_beta * sideslip - k_r * (r - r_lp)
        speed_ref = self.speed_ref + self.accel_t * dt
        speed_ref = self.speed_ref = lo if speed_ref < lo else hi if speed_ref > hi else speed_ref
        throttle = (trim_throttle + self._feed_forward
                    + AUTOPILOT_SPEED_GAIN * (speed_ref - airspeed))
        return (-1.0 if aileron < -1.0 else 1.0 if aileron > 1.0 else aileron,
                -1.0 if elevator < -1.0 else 1.0 if elevator > 1.0 else elevator,
                -1.0 if rudder < -1.0 else 1.0 if rudder > 1.0 else rudder,
                0.0 if throttle < 0.0 else 1.0 if throttle > 1.0 else throttle)
