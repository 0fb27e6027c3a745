"""The true aircraft behind one interface: the unicycle (4.1-4.3), or a JSBSim aircraft.

:class:`Plant` is what the headless simulation and the simulator node fly; :func:`make_plant`
builds the scenario's (``plant.model``): :class:`UnicyclePlant` below, the thesis's, or
:class:`uav_mpc.jsbsim_plant.JsbsimPlant`.

The unicycle (4.1) is driven through the exact dynamic-extension map (4.3).

The planner commands a Cartesian acceleration u (2,) m/s^2; the plant turns it into forward
acceleration and turn rate, v' = u1 cos(th) + u2 sin(th), th' = (-u1 sin(th) + u2 cos(th)) / v,
and integrates (x, y, th, v) with RK4 sub-steps under a zero-order hold. ``v`` is the signed
forward speed: a commanded stop brakes through zero like the double integrator does. While |v|
stays above ``SPEED_FLOOR`` this reproduces the double integrator exactly (up to integration
error); below it the turn rate divides by the floor instead of |v|, so a lateral acceleration
commanded at near-zero speed is only partly achieved (the map (4.3) is singular at v = 0).
In a steady wind W the unicycle flies (x, y, th, v) relative to the air and drifts with it:
x' = v cos(th) + W_x, y' = v sin(th) + W_y (the air-relative acceleration is the ground one).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from .assumptions import FLIGHT_ALTITUDE_M, GRAVITY, PLANT_SUBSTEPS, SPEED_FLOOR
from .scenario import Scenario


class Plant(Protocol):
    """The true aircraft as the simulation flies it: a horizontal acceleration command in.

    ``position`` (2,) m and ``velocity`` (2,) m/s are ENU ground quantities; ``heading`` (rad,
    ENU from +x) and ``speed`` (m/s) the ones trajectory.csv writes; ``roll_deg``,
    ``airspeed_mps``, ``altitude_m`` its bank, airspeed and altitude.
    """

    @property
    def position(self) -> np.ndarray: ...  # noqa: D102
    @property
    def velocity(self) -> np.ndarray: ...  # noqa: D102
    @property
    def heading(self) -> float: ...  # noqa: D102
    @property
    def speed(self) -> float: ...  # noqa: D102
    @property
    def roll_deg(self) -> float: ...  # noqa: D102
    @property
    def airspeed_mps(self) -> float: ...  # noqa: D102
    @property
    def altitude_m(self) -> float: ...  # noqa: D102

    def step(self, accel: np.ndarray, dt: float) -> None:
        """Hold the acceleration command (2,) m/s^2 ENU for dt seconds."""


def mission_plant(scenario: Scenario, seed: int) -> Plant:
    """The plant of a mission of the flown scenario, with noise ``seed``.

    ``scenario`` as :func:`~uav_mpc.flight_envelope.flown_scenario` made it: a JSBSim aircraft
    with its measured envelope's loops, or the unicycle (towards the target if it starts still).
    """
    from .initial import initial_heading

    if scenario.plant.model == "jsbsim":
        from .flight_envelope import scenario_envelope

        return make_plant(scenario, seed=seed, **scenario_envelope(scenario).plant_arguments())
    return make_plant(scenario, initial_heading(scenario))


def make_plant(scenario: Scenario, heading_if_still: float = 0.0, seed: int | None = None,
               **aircraft) -> Plant:
    """The scenario's plant at its start state (``plant.model``, ``wind``).

    ``heading_if_still`` (rad): the unicycle's heading when it starts at rest. ``seed``: the
    turbulence's (default: the scenario's). ``aircraft``: further :class:`JsbsimPlant`
    arguments (speed_range, authority, bank_limit_deg), from its measured envelope.
    """
    w = scenario.wind
    if scenario.plant.model == "jsbsim":
        from .jsbsim_plant import JsbsimPlant  # JSBSim is loaded only by missions that fly it

        return JsbsimPlant(scenario.plant.aircraft, scenario.uav.position, scenario.uav.velocity,
                           w.velocity, w.turbulence, scenario.seed if seed is None else seed,
                           **aircraft)
    return UnicyclePlant(scenario.uav.position, scenario.uav.velocity - w.velocity,
                         heading_if_still, w.velocity)


def _unicycle_rhs(s: tuple[float, ...], u0: float, u1: float) -> tuple[float, ...]:
    """(4.1) with (4.3): d/dt [x, y, th, v] for Cartesian acceleration (u0, u1).

    Python floats: the plant runs PLANT_SUBSTEPS RK4 sub-steps per sample step, in the
    simulator's step of the lockstep chain (math's sin and cos are numpy's, bit for bit, here).
    """
    _, _, th, v = s
    c, sn = math.cos(th), math.sin(th)
    v_turn = max(abs(v), SPEED_FLOOR) * (1.0 if v >= 0 else -1.0)
    return v * c, v * sn, (-u0 * sn + u1 * c) / v_turn, u0 * c + u1 * sn


class UnicyclePlant:
    """Unicycle state ``s`` = [x, y, heading (rad, ENU from +x), signed forward speed (m/s)].

    ``velocity`` (2,) m/s is the air-relative velocity at t = 0, ``wind`` (2,) m/s ENU the
    steady wind it drifts with (module docstring).
    """

    altitude_m = FLIGHT_ALTITUDE_M  # the thesis's plane: one constant altitude

    def __init__(self, position: np.ndarray, velocity: np.ndarray, heading_if_still: float = 0.0,
                 wind: np.ndarray | None = None):
        speed = float(np.hypot(*velocity))
        heading = float(np.arctan2(velocity[1], velocity[0])) if speed > 0 else heading_if_still
        self.s = np.array([position[0], position[1], heading, speed], dtype=float)
        self.wind = None if wind is None or not np.any(wind) else np.asarray(wind, float)
        self._normal = 0.0  # m/s^2, the lateral (left) part of the last command: the bank

    @property
    def heading(self) -> float:
        """Heading (rad, ENU from +x)."""
        return float(self.s[2])

    @property
    def speed(self) -> float:
        """Signed forward speed relative to the air (m/s)."""
        return float(self.s[3])

    @property
    def airspeed_mps(self) -> float:
        """Airspeed (m/s): the forward speed's magnitude."""
        return abs(float(self.s[3]))

    @property
    def roll_deg(self) -> float:
        """The bank a coordinated turn would need for the last lateral command (deg, > 0 right)."""
        return math.degrees(math.atan2(-self._normal, GRAVITY))

    @property
    def position(self) -> np.ndarray:
        """Position (2,) m."""
        return self.s[:2].copy()

    @property
    def velocity(self) -> np.ndarray:
        """Cartesian ground velocity (2,) m/s."""
        v = self.s[3] * np.array([np.cos(self.s[2]), np.sin(self.s[2])])
        return v if self.wind is None else v + self.wind

    def step(self, accel: np.ndarray, dt: float, substeps: int = PLANT_SUBSTEPS) -> None:
        """Hold the Cartesian acceleration (2,) m/s^2 for dt seconds.

        Classic RK4 on :func:`_unicycle_rhs`, written out on Python floats: the same operations
        in the same order as calling it (bit for bit), at a third of the calls' cost (a fleet's
        simulator steps every UAV's plant in its step of the lockstep chain).
        """
        h = dt / substeps
        half, sixth = 0.5 * h, h / 6
        u0, u1 = float(accel[0]), float(accel[1])
        self._normal = -u0 * math.sin(self.s[2]) + u1 * math.cos(self.s[2])
        x, y, th, v = self.s.tolist()
        for _ in range(substeps):
            x1, y1, th1, v1 = _unicycle_rhs((x, y, th, v), u0, u1)
            x2, y2, th2, v2 = _unicycle_rhs(
                (x + half * x1, y + half * y1, th + half * th1, v + half * v1), u0, u1)
            x3, y3, th3, v3 = _unicycle_rhs(
                (x + half * x2, y + half * y2, th + half * th2, v + half * v2), u0, u1)
            x4, y4, th4, v4 = _unicycle_rhs(
                (x + h * x3, y + h * y3, th + h * th3, v + h * v3), u0, u1)
            x = x + sixth * (x1 + 2 * x2 + 2 * x3 + x4)
            y = y + sixth * (y1 + 2 * y2 + 2 * y3 + y4)
            th = th + sixth * (th1 + 2 * th2 + 2 * th3 + th4)
            v = v + sixth * (v1 + 2 * v2 + 2 * v3 + v4)
        state = np.array((x, y, th, v))
        state[2] = (state[2] + np.pi) % (2 * np.pi) - np.pi
        if self.wind is not None:
            state[:2] += self.wind * dt
        self.s = state
