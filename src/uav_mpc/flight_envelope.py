"""An aircraft's envelope and tracking error, measured by flying it; scenarios fitted to it.

:func:`measure_envelope` flies a JSBSim aircraft through its autopilot:

1. level trims from 10 m/s up in steps of ``_TRIM_STEP`` m/s: the slowest and fastest level
   flight it trims in (``trim_speed_min``, ``trim_speed_max``);
2. the planner's airspeeds: speed_min = trim_speed_min sqrt(1/cos(bank limit)) STALL_SPEED_MARGIN
   (a turn at the bank limit does not stall), speed_max the fastest level trim, and the cruise
   CRUISE_FRACTION of the way between them;
3. at cruise: full throttle and idle for ``_PROBE_S`` (the tangential limits), and a turn at the
   bank limit (the normal acceleration it makes, the height it loses, the roll lag: the time to
   63 % of the bank);
4. random admissible commands in the wind and turbulence: a target acceleration drawn inside the
   envelope every ``_HOLD_S`` (half of the targets turn at the bank limit, as missions do in
   their hardest turns and reversals), approached at jerk_max, pushed back towards cruise near
   the speed limits; for ENVELOPE_FLIGHT_S at the planner's dt it records the per-step tracking
   error w_k = (v_{k+1} - v_k) / dt - u_k (true ground velocities, m/s^2). It flies twice: once
   with the commands made on the true air track, once made as a mission makes them, on the
   track of a Kalman estimate (:class:`~uav_mpc.estimator.StateEstimator`) fed position fixes
   with ``measurement_std`` of noise (its process noise the first flight's RMS error): the
   estimate lags the aircraft in long turns, and a command split on the estimated track asks
   the true one for thrust it does not have. The bound covers both: the largest per-axis |w|
   times DISTURBANCE_MARGIN, rounded up to 0.1 m/s^2.

:func:`fit_to_aircraft` restricts a scenario to the envelope (the ``uav`` block can only narrow
it); :func:`flown_scenario` is what a mission with the JSBSim plant flies.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .assumptions import (
    AIRCRAFT_START_SETBACK_M,
    AIRCRAFT_START_SETBACK_TRIES,
    BANK_LIMIT_DEG,
    CRUISE_FRACTION,
    DISTURBANCE_MARGIN,
    ENVELOPE_FLIGHT_S,
    FLIGHT_ALTITUDE_M,
    GRAVITY,
    INITIAL_COV,
    JERK_MAX,
    PURSUER_SPEED_FACTOR,
    SAFETY_MARGIN_M,
    STALL_SPEED_MARGIN,
)
from .autopilot import split
from .scenario import Scenario, Wind, with_plant

_TRIM_STEP = 2.0  # m/s between the level trims of the sweep
_TRIM_TOP = 120.0  # m/s, the sweep's end (no bundled light aircraft trims level beyond it)
_PROBE_S = 4.0  # s of full throttle, idle and the bank-limit turn
_HOLD_S = 2.0  # s between the random targets of step 4


@dataclass(frozen=True)
class AircraftEnvelope:
    """What an aircraft can do and how well the autopilot tracks commands (SI units).

    Speeds are airspeeds (m/s); accelerations m/s^2; ``jerk_max`` m/s^3; the tracking errors are
    the per-step infinity norms of w (module docstring) flown in ``wind_mps`` and ``turbulence``.
    """

    aircraft: str
    altitude_m: float
    trim_speed_min: float
    trim_speed_max: float
    speed_min: float
    speed_max: float
    cruise: float
    throttle_trim: float
    bank_limit_deg: float
    accel_normal_max: float
    accel_normal_flown: float
    height_lost_m: float
    roll_time_constant_s: float
    accel_forward_max: float
    accel_brake_max: float
    jerk_max: float
    dt: float
    wind_mps: float
    turbulence: str
    measurement_std: float
    tracking_rms: float
    tracking_p99: float
    tracking_max: float
    disturbance_bound: float

    def uav_block(self) -> dict:
        """The scenario ``uav`` limits of this aircraft.

        ``accel_max`` (the per-axis box) is the normal limit plus the disturbance bound: the
        envelope's rows bound the command, and the box only must not bind before them once
        minmax tightened it by the disturbance (else a turn at the bank limit, whose command
        lies near the box on one axis, could not be unwound at jerk_max: no plan at all).
        """
        return dict(speed_min=self.speed_min, speed_max=self.speed_max,
                    accel_max=round(self.accel_normal_max + self.disturbance_bound, 2),
                    accel_normal_max=self.accel_normal_max,
                    accel_forward_max=self.accel_forward_max,
                    accel_brake_max=self.accel_brake_max, jerk_max=self.jerk_max,
                    roll_lag_s=round(self.roll_time_constant_s, 2))

    def plant_arguments(self) -> dict:
        """The :class:`~uav_mpc.jsbsim_plant.JsbsimPlant` arguments the envelope fixes."""
        return dict(speed_range=(self.speed_min, self.speed_max),
                    authority=(self.accel_forward_max, self.accel_brake_max),
                    bank_limit_deg=self.bank_limit_deg, stall_speed=self.trim_speed_min)


def _plant(aircraft: str, speed: float, wind=np.zeros(2), turbulence="none", seed=0, **kw):
    from .jsbsim_plant import JsbsimPlant

    return JsbsimPlant(aircraft, np.zeros(2), np.array([speed, 0.0]) + wind, wind, turbulence,
                       seed, **kw)


def _trim_range(aircraft: str) -> tuple[float, float, float]:
    """Slowest and fastest level trim (m/s) and the throttle of the fastest's neighbour list."""
    from .jsbsim_plant import AircraftError

    trimmed: list[float] = []
    for v in np.arange(10.0, _TRIM_TOP, _TRIM_STEP):
        try:
            p = _plant(aircraft, float(v))
        except AircraftError:
            if trimmed:
                break
            continue
        if p.trim.throttle >= 0.999:
            break
        trimmed.append(float(v))
    if not trimmed:
        from .jsbsim_plant import AircraftError as Err

        raise Err(f"{aircraft}: no level trim between 10 and {_TRIM_TOP:g} m/s")
    return trimmed[0], trimmed[-1], len(trimmed)


def _fly(plant, command, seconds: float, dt: float) -> np.ndarray:
    """Fly ``command(plant) -> u (2,)`` each dt; rows t, V, roll, alt, a_t, a_n, |w|_inf."""
    rows = []
    for k in range(int(round(seconds / dt))):
        v = plant.velocity
        u = command(plant)
        plant.step(u, dt)
        acc = (plant.velocity - v) / dt
        a_t, a_n = split(acc, v - plant.wind)
        rows.append((k * dt, plant.airspeed_mps, plant.roll_deg, plant.altitude_m, a_t, a_n,
                     float(np.max(np.abs(acc - u)))))
    return np.array(rows)


def _along(plant, a_t: float, a_n: float) -> np.ndarray:
    """The ENU command of tangential a_t and normal (left) a_n on the plant's air track."""
    return _on_track(plant.velocity - plant.wind, a_t, a_n)


def _on_track(air: np.ndarray, a_t: float, a_n: float) -> np.ndarray:
    """The ENU command of tangential a_t and normal (left) a_n on the air track ``air`` (2,)."""
    t = air / np.hypot(*air)
    return a_t * t + a_n * np.array([-t[1], t[0]])


@lru_cache(maxsize=32)
def measure_envelope(aircraft: str, dt: float = 0.2, wind_mps: float = 0.0,
                     turbulence: str = "none", seed: int = 0, cruise: float | None = None,
                     bank_limit_deg: float = BANK_LIMIT_DEG,
                     flight_s: float = ENVELOPE_FLIGHT_S,
                     wind_from_deg: float = 0.0,
                     measurement_std: float = 0.0) -> AircraftEnvelope:
    """Measure ``aircraft``'s envelope and tracking error (module docstring).

    Parameters
    ----------
    aircraft : JSBSim aircraft name.  dt : the planner's sample period (s).
    wind_mps, wind_from_deg : steady wind of step 4 (m/s, from deg).  turbulence : its level.
    seed : the random commands' and the turbulence's seed.  cruise : m/s, default the
        CRUISE_FRACTION point of the speed range.  bank_limit_deg : the autopilot's.
    flight_s : seconds of random commands.  measurement_std : m, the noise of the position
        fixes of the estimator in the second flight's loop (the mission's).

    Example
    -------
    >>> env = measure_envelope("J3Cub")  # doctest: +SKIP
    >>> round(env.accel_normal_max, 1)   # doctest: +SKIP
    9.8
    """
    lo, hi, _ = _trim_range(aircraft)
    bank = math.radians(bank_limit_deg)
    speed_min = lo * math.sqrt(1.0 / math.cos(bank)) * STALL_SPEED_MARGIN
    speed_max = hi
    cruise = cruise or speed_min + CRUISE_FRACTION * (speed_max - speed_min)
    limits = dict(speed_range=(speed_min, speed_max), bank_limit_deg=bank_limit_deg,
                  stall_speed=lo)
    p = _plant(aircraft, cruise, **limits)
    throttle_trim = p.trim.throttle
    full = _fly(p, lambda q: _along(q, 10.0, 0.0), _PROBE_S, dt)
    idle = _fly(_plant(aircraft, cruise, **limits), lambda q: _along(q, -10.0, 0.0),
                _PROBE_S, dt)
    late = slice(len(full) // 4, None)
    forward, brake = float(np.mean(full[late, 4])), float(-np.mean(idle[late, 4]))
    authority = (max(forward, 0.05), max(brake, 0.05))
    limits["authority"] = authority
    a_bank = GRAVITY * math.tan(bank)
    p = _plant(aircraft, cruise, **limits)
    turn = _fly(p, lambda q: _along(q, 0.0, a_bank), 2 * _PROBE_S, dt)
    flown = float(np.mean(turn[len(turn) // 2:, 5]))
    reached = np.flatnonzero(np.abs(turn[:, 2]) >= 0.63 * bank_limit_deg)
    tau = float(turn[reached[0], 0] + dt) if reached.size else math.inf
    height = float(FLIGHT_ALTITUDE_M - turn[:, 3].min())
    a_n_max = min(a_bank, flown)
    jerk = JERK_MAX
    rng = np.random.default_rng(seed)
    wind = Wind(wind_mps, wind_from_deg).velocity
    p = _plant(aircraft, cruise, wind, turbulence, seed, **limits)
    commands = _RandomCommands(rng, dt, jerk, (speed_min, speed_max), (forward, brake), a_n_max)
    w = _fly(p, commands, flight_s, dt)[:, 6]
    rms = float(np.sqrt(np.mean(w ** 2)))
    p = _plant(aircraft, cruise, wind, turbulence, seed, **limits)
    estimated = _RandomCommands(rng, dt, jerk, (speed_min, speed_max), (forward, brake), a_n_max,
                                _Estimate(p, dt, rms, measurement_std, rng))
    w = np.concatenate([w, _fly(p, estimated, flight_s, dt)[:, 6]])
    bound = math.ceil(10.0 * DISTURBANCE_MARGIN * float(w.max())) / 10.0
    return AircraftEnvelope(
        aircraft=aircraft, altitude_m=FLIGHT_ALTITUDE_M, trim_speed_min=lo, trim_speed_max=hi,
        speed_min=round(speed_min, 2), speed_max=round(speed_max, 2), cruise=round(cruise, 2),
        throttle_trim=throttle_trim, bank_limit_deg=bank_limit_deg,
        accel_normal_max=round(a_n_max, 2), accel_normal_flown=flown, height_lost_m=height,
        roll_time_constant_s=tau, accel_forward_max=round(authority[0], 3),
        accel_brake_max=round(authority[1], 3), jerk_max=jerk, dt=dt, wind_mps=wind_mps,
        turbulence=turbulence, measurement_std=measurement_std,
        tracking_rms=float(np.sqrt(np.mean(w ** 2))),
        tracking_p99=float(np.percentile(w, 99)), tracking_max=float(w.max()),
        disturbance_bound=bound)


class _Estimate:
    """A mission's view of the plant: the Kalman estimate of its ground velocity (2,) m/s.

    Call once per step before the command: it predicts with the last command's increment and
    fuses the fix of the plant's position with ``measurement_std`` (m) of noise, as
    :func:`uav_mpc.simulation.simulate` does; the process noise is ``process_std`` (m/s^2).
    """

    def __init__(self, plant, dt: float, process_std: float, measurement_std: float,
                 rng: np.random.Generator):
        from .estimator import StateEstimator

        x0 = np.concatenate([plant.position, plant.velocity, np.zeros(2)])
        self.kf = StateEstimator(dt, x0, process_std, measurement_std)
        self.std, self.rng, self.u, self.k = measurement_std, rng, np.zeros(2), 0

    def __call__(self, plant, u: np.ndarray) -> np.ndarray:
        """The estimated ground velocity (2,) now, ``u`` (2,) the command applied last step."""
        if self.k:
            self.kf.predict(u - self.u)
            self.kf.update(plant.position + self.std * self.rng.standard_normal(2))
        self.u, self.k = u.copy(), self.k + 1
        return self.kf.x[2:4]


class _RandomCommands:
    """Random admissible commands (module docstring, step 4): call with the plant, get u (2,).

    The targets are split on the air track: the true one, or with ``estimate`` the track of
    the estimated ground velocity (as the planner sees it).
    """

    def __init__(self, rng: np.random.Generator, dt: float, jerk: float,
                 speeds: tuple[float, float], tangential: tuple[float, float], normal: float,
                 estimate: _Estimate | None = None):
        self.rng, self.dt, self.jerk = rng, dt, jerk
        self.speeds, self.tangential, self.normal = speeds, tangential, normal
        self.hold = max(1, int(round(_HOLD_S / dt)))
        self.u, self.goal, self.k = np.zeros(2), (0.0, 0.0), 0
        self.estimate = estimate

    def __call__(self, q) -> np.ndarray:
        forward, brake = self.tangential
        if self.k % self.hold == 0:
            g_n = float(self.rng.uniform(-self.normal, self.normal))
            if self.rng.random() < 0.5:  # a turn at the bank limit
                g_n = math.copysign(self.normal, g_n)
            self.goal = (float(self.rng.uniform(-brake, forward)), g_n)
        self.k += 1
        g_t, g_n = self.goal
        v, (lo, hi) = q.airspeed_mps, self.speeds
        if v < lo + 2.0:
            g_t = forward
        elif v > hi - 2.0:
            g_t = -brake
        air = (q.velocity if self.estimate is None else self.estimate(q, self.u)) - q.wind
        step = self.jerk * self.dt
        u = self.u + np.clip(_on_track(air, g_t, g_n) - self.u, -step, step)
        a_t, a_n = split(u, air)
        self.u = _on_track(air, float(np.clip(a_t, -brake, forward)),
                        float(np.clip(a_n, -self.normal, self.normal)))
        return self.u


def _lower(file_value: float | None, aircraft: float) -> float:
    return aircraft if file_value is None else min(file_value, aircraft)


def fit_to_aircraft(s: Scenario, env: AircraftEnvelope) -> Scenario:
    """``s`` restricted to the envelope ``env``: the uav block can only narrow the aircraft's.

    Limits: the larger speed floor, the smaller of every other limit. The start's airspeed is
    clipped into [speed_min, speed_max] along its heading (the ground velocity is the airspeed
    plus the wind). The robust planner's bound is the measured one unless the file sets
    ``planner.disturbance_bound``. The process noise becomes the measured tracking error (RMS
    and bound: what the estimator's model assumes); the simulation draws none for the JSBSim
    plant (the aircraft's own tracking error is the disturbance); the measurement noise stays.
    """
    u = s.uav
    wind = s.wind.velocity
    air = u.velocity - wind
    speed = float(np.hypot(*air))
    heading = air / speed if speed > 0 else (s.target.position - u.position) / max(
        float(np.hypot(*(s.target.position - u.position))), 1e-9)
    speed_min = max(u.speed_min, env.speed_min)
    speed_max = min(u.speed_max, env.speed_max)
    start = float(np.clip(speed, speed_min, speed_max))
    uav = dataclasses.replace(
        u, velocity=heading * start + wind, speed_min=speed_min, speed_max=speed_max,
        accel_max=min(u.accel_max, env.uav_block()["accel_max"]),
        accel_normal_max=_lower(u.accel_normal_max, env.accel_normal_max),
        accel_forward_max=_lower(u.accel_forward_max, env.accel_forward_max),
        accel_brake_max=_lower(u.accel_brake_max, env.accel_brake_max),
        jerk_max=_lower(u.jerk_max, env.jerk_max),
        roll_lag_s=max(u.roll_lag_s or 0.0, env.uav_block()["roll_lag_s"]))  # the longer lag
    bound = s.planner.disturbance_bound
    planner = dataclasses.replace(
        s.planner, disturbance_bound=env.disturbance_bound if bound is None else bound)
    noise = dataclasses.replace(s.noise, process_std=round(env.tracking_rms, 3),
                                process_bound=env.disturbance_bound)
    return dataclasses.replace(s, uav=uav, planner=planner, noise=noise)


def scenario_envelope(s: Scenario) -> AircraftEnvelope:
    """The envelope of the aircraft ``s`` flies, measured in its wind and turbulence (cached)."""
    return measure_envelope(s.plant.aircraft, float(s.planner.dt), float(s.wind.speed_mps),
                            s.wind.turbulence, 0, wind_from_deg=float(s.wind.from_deg),
                            measurement_std=float(s.noise.measurement_std))


def flown_scenario(s: Scenario) -> Scenario:
    """The scenario a mission flies: with the JSBSim plant fitted to its aircraft, else ``s``."""
    return fit_to_aircraft(s, scenario_envelope(s)) if s.plant.model == "jsbsim" else s


def aircraft_layout(s: Scenario, aircraft: str, wind: tuple[float, float] = (0.0, 0.0),
                    turbulence: str = "none") -> Scenario:
    """A layout drawn for the thesis's UAV, fitted to ``aircraft`` (stress --plant jsbsim).

    The plant is the JSBSim ``aircraft`` in ``wind`` (speed m/s, from deg) and ``turbulence``;
    the UAV starts at the aircraft's cruise airspeed along the layout's start heading; every
    pursuer's top speed is PURSUER_SPEED_FACTOR of the layout's (slower than the aircraft, as
    the thesis's pursuers are slower than its UAV); static platforms, ranges and target stay,
    and the start moves back only if the aircraft could not leave it (:func:`certified_start`).
    """
    s = with_plant(s, "jsbsim", aircraft, wind, turbulence)
    env = scenario_envelope(s)
    v = s.uav.velocity
    d = v if np.hypot(*v) > 0 else s.target.position - s.uav.position
    heading = d / np.hypot(*d)
    uav = dataclasses.replace(s.uav, velocity=np.round(heading * env.cruise + s.wind.velocity, 3))
    enemies = tuple(dataclasses.replace(e, speed_max=round(PURSUER_SPEED_FACTOR * e.speed_max, 2))
                    for e in s.enemies)
    return certified_start(dataclasses.replace(s, uav=uav, enemies=enemies))


def start_certified(s: Scenario) -> bool:
    """Whether the safety filter certifies an escape from ``s``'s start, as flown.

    The escapes are the ones the planner of the flown scenario (:func:`flown_scenario`) flies
    (:class:`~uav_mpc.planners.safety.Escapes`: its envelope, command rate, roll lag and wind,
    from rest of the command), checked against every platform's reachable disc (range plus
    buffer, top speed) with the filter's SAFETY_MARGIN_M plus the estimate's kappa sigma one
    step after the start (INITIAL_COV).
    """
    from .planners.safety import Escapes, Reach, best_escape
    from .planners.setup import PlannerSetup

    if not s.enemies:
        return True
    f = flown_scenario(s)
    u = PlannerSetup.from_scenario(f)
    escapes = Escapes(u.speed_max, u.accel_max, u.speed_min, u.accel_normal_max,
                      u.accel_forward_max, u.wind, jerk_max=u.jerk_max, dt=u.dt,
                      lag=u.roll_lag_s or 0.0)
    reach = Reach(np.array([e.position for e in f.enemies], float),
                  np.array([e.range + e.buffer for e in f.enemies], float),
                  np.array([e.speed_max for e in f.enemies], float))
    pos_var, vel_var, _ = INITIAL_COV
    margin = SAFETY_MARGIN_M + u.estimation_kappa * math.sqrt(pos_var + vel_var * u.dt ** 2)
    _, certified = best_escape(f.uav.position, f.uav.velocity, reach, escapes, margin,
                               f.target.position)
    return certified


def certified_start(s: Scenario) -> Scenario:
    """``s`` with its start moved back from the target until an escape from it is certified.

    A layout drawn for the thesis's UAV keeps its start a corridor clear of every range, which
    that UAV (20 m/s^2 in any direction) can always leave; an aircraft flying at its cruise
    towards a range may already be past the point where its rate-limited banked turn clears it,
    and no planner can then keep it out (the safety filter covers no first state that is
    already uncertified). Such a start moves back along the start heading by
    AIRCRAFT_START_SETBACK_M at a time (at most AIRCRAFT_START_SETBACK_TRIES times) until
    :func:`start_certified`; a start already certified stays where it is. Raises ValueError
    if no setback certifies it.
    """
    u = s.uav
    back = -u.velocity / max(float(np.hypot(*u.velocity)), 1e-9)
    for k in range(AIRCRAFT_START_SETBACK_TRIES + 1):
        moved = dataclasses.replace(
            s, uav=dataclasses.replace(
                u, position=np.round(u.position + k * AIRCRAFT_START_SETBACK_M * back, 1)))
        if start_certified(moved):
            return moved
    raise ValueError(f"{s.name}: no start within "
                     f"{AIRCRAFT_START_SETBACK_TRIES * AIRCRAFT_START_SETBACK_M:g} m behind the "
                     f"drawn one from which the aircraft's escape is certified")
