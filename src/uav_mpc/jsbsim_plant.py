"""A fixed-wing aircraft of JSBSim, flown by the autopilot, as the mission's true plant.

Any fixed-wing aircraft of the ``jsbsim`` wheel by name (``J3Cub``, ``c172x``, ...). The plant
starts trimmed in level flight at the scenario's start state (position, ground velocity in the
steady wind) at ``FLIGHT_ALTITUDE_M``, and integrates at ``JSBSIM_RATE_HZ``; each sample period
it holds the planner's acceleration command through :class:`uav_mpc.autopilot.Autopilot`,
which holds the altitude (the planner's plane is horizontal).

Local metres: JSBSim's ``position/distance-from-start-*`` carry no sign, so the plant converts
latitude and longitude about an origin on the equator (``JSBSIM_ORIGIN_DEG``) with the WGS-84
meridian and equatorial radii (flat earth: under 1 mm per km over a mission's few km).

Wind: the steady wind is JSBSim's initial-condition wind (``ic/vw-mag-fps``, ``ic/vw-dir-deg``,
the direction the air moves to); turbulence is JSBSim's MIL-F-8785C model
(``atmosphere/turb-type`` 3, ``atmosphere/turbulence/milspec/severity`` and
``.../windspeed_at_20ft_AGL-fps``, ``TURBULENCE_MILSPEC``), seeded by ``atmosphere/randomseed``.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
from functools import lru_cache

import numpy as np

from .assumptions import (
    BANK_LIMIT_DEG,
    FLIGHT_ALTITUDE_M,
    JSBSIM_ORIGIN_DEG,
    JSBSIM_RATE_HZ,
    TURBULENCE_MILSPEC,
)
from .autopilot import Autopilot, Trim

FT = 0.3048  # m per ft
_LIBC = ctypes.CDLL(None)  # fflush: JSBSim's prints go through C's stdout buffer
#: WGS-84 meridian and prime-vertical radii on the equator (m), the flat-earth conversion's.
_R_NORTH, _R_EAST = 6335439.327, 6378137.0
#: What the autopilot's loops read each flight-model step, in the order of
#: :meth:`.autopilot.Autopilot.controls`'s arguments (the first three in ft, ft/s), and the
#: ground and wind velocities east and north :meth:`JsbsimPlant.air_velocity` reads.
_STATE = ("velocities/vtrue-fps", "position/h-sl-ft", "velocities/h-dot-fps", "attitude/phi-rad",
          "attitude/theta-rad", "velocities/p-rad_sec", "velocities/q-rad_sec",
          "velocities/r-rad_sec", "aero/beta-rad")
_AIR = ("velocities/v-east-fps", "velocities/v-north-fps", "atmosphere/total-wind-east-fps",
        "atmosphere/total-wind-north-fps")
#: What the plant interface's properties read (:attr:`JsbsimPlant.position` ...).
_KINEMATICS = ("position/lat-geod-deg", "position/long-gc-deg", "attitude/psi-rad")
#: The controls the autopilot sets.
_CONTROLS = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm",
             "fcs/throttle-cmd-norm")


class AircraftError(ValueError):
    """An aircraft JSBSim cannot load or trim at the asked state (the message says which)."""


@lru_cache(maxsize=None)
def aircraft_names() -> tuple[str, ...]:
    """The aircraft of the installed ``jsbsim`` wheel (folders of its ``aircraft/``)."""
    from pathlib import Path

    import jsbsim

    root = Path(jsbsim.get_default_root_dir()) / "aircraft"
    return tuple(sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()))


@contextlib.contextmanager
def _quiet():
    """Hold JSBSim's own prints to stdout (the trim's "Sorry, ... doesn't appear to be trimmable").

    JSBSim writes them from C++ to file descriptor 1, past Python's sys.stdout: the descriptor
    is pointed at /dev/null meanwhile, C's buffers flushed into it, and restored after.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                _LIBC.fflush(None)
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _open(aircraft: str, rate_hz: float):
    """A JSBSim executive with ``aircraft`` loaded, quiet, at ``rate_hz``."""
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner on stdout
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    if aircraft not in aircraft_names() or not fdm.load_model(aircraft):
        raise AircraftError(f"plant.aircraft: expected an aircraft of the jsbsim wheel "
                            f"({', '.join(aircraft_names())}), got {aircraft!r}")
    # some aircraft (c172x) log every step to a CSV file in the working directory: to nowhere,
    # and not written at all (formatting the c172x's rows cost 40 % of its flight-model step)
    n = 0
    while fdm.set_output_filename(n, os.devnull):
        n += 1
    fdm.disable_output()
    fdm.set_dt(1.0 / rate_hz)
    return fdm


class JsbsimPlant:
    """A JSBSim aircraft at constant altitude, commanded by horizontal acceleration.

    Parameters
    ----------
    aircraft : JSBSim aircraft name.
    position : (2,) m ENU at t = 0.  velocity : (2,) m/s ENU ground velocity at t = 0.
    wind : (2,) m/s ENU, where the air moves.  turbulence : none | light | moderate | severe.
    seed : the turbulence's random seed.
    speed_range : (min, max) m/s, the airspeeds the autopilot's speed loop keeps to.
    authority : (forward, brake) m/s^2, the speed loop's feed-forward (:class:`Autopilot`).
    bank_limit_deg : the autopilot's bank limit.  stall_speed : m/s, its slowest level trim
        (the autopilot's speed protection; 0: none).

    Raises
    ------
    AircraftError
        If the aircraft is unknown or does not trim at the start's airspeed.
    """

    def __init__(self, aircraft: str, position: np.ndarray, velocity: np.ndarray,
                 wind: np.ndarray = np.zeros(2), turbulence: str = "none", seed: int = 0,
                 speed_range: tuple[float, float] = (0.0, math.inf),
                 authority: tuple[float, float] = (0.6, 0.6),
                 bank_limit_deg: float = BANK_LIMIT_DEG, stall_speed: float = 0.0,
                 rate_hz: float = JSBSIM_RATE_HZ,
                 altitude: float = FLIGHT_ALTITUDE_M):
        self.aircraft = aircraft
        self.wind = np.asarray(wind, float)
        self.fdm = fdm = _open(aircraft, rate_hz)
        self.h = 1.0 / rate_hz
        ground = np.asarray(velocity, float)
        air = ground - self.wind
        self.origin = np.asarray(position, float)
        lat0, lon0 = JSBSIM_ORIGIN_DEG
        fdm["ic/h-sl-ft"] = altitude / FT
        fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = lat0, lon0
        # the order matters: wind, then the ground velocity, then the heading (of the air velocity)
        fdm["ic/vw-mag-fps"] = float(np.hypot(*self.wind)) / FT
        fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(self.wind[0], self.wind[1]))
        fdm["ic/vn-fps"], fdm["ic/ve-fps"], fdm["ic/vd-fps"] = ground[1] / FT, ground[0] / FT, 0.0
        fdm["ic/psi-true-deg"] = math.degrees(math.atan2(air[0], air[1]))
        if not fdm.run_ic():
            raise AircraftError(f"{aircraft}: JSBSim refused the initial conditions")
        fdm["propulsion/magneto_cmd"] = 3
        fdm["fcs/mixture-cmd-norm"] = 1.0
        fdm["propulsion/set-running"] = -1
        try:
            with _quiet():
                fdm["simulation/do_simple_trim"] = 1
        except RuntimeError as exc:  # jsbsim.TrimFailureError
            raise AircraftError(f"{aircraft}: no level trim at {np.hypot(*air):.1f} m/s airspeed "
                                f"({exc})") from None
        if turbulence != "none":
            severity, w20_kt = TURBULENCE_MILSPEC[turbulence]
            fdm["atmosphere/randomseed"] = int(seed) % 2**31
            fdm["atmosphere/turb-type"] = 3
            fdm["atmosphere/turbulence/milspec/severity"] = severity
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_kt * 1.68781
        self.trim = Trim(fdm["attitude/theta-rad"], fdm["fcs/throttle-cmd-norm"],
                         fdm["fcs/elevator-cmd-norm"], fdm["position/h-sl-ft"] * FT)
        # the properties read and set every flight-model step, by their nodes: setting one by
        # its name looks the name up each time, twenty times the cost of the node's setter
        # (the plant interface's reads too: a mission reads the position thrice a step)
        nodes = fdm.get_property_manager()
        self._get = {name: nodes.get_node(name).get_double_value
                     for name in _STATE + _AIR + _KINEMATICS}
        self._reads = tuple(self._get[name] for name in _STATE)
        self._air = tuple(self._get[name] for name in _AIR)
        self._writes = tuple(nodes.get_node(name).set_double_value for name in _CONTROLS)
        lo, hi = speed_range
        self.autopilot = Autopilot(self.trim, math.radians(bank_limit_deg), lo, hi, authority,
                                   stall_speed)
        self.autopilot.command(np.zeros(2), air, float(np.hypot(*air)))

    # --- the plant interface (uav_mpc.plant.Plant) ------------------------------------------

    @property
    def position(self) -> np.ndarray:
        """Position (2,) m ENU (flat earth about the start)."""
        lat0, lon0 = JSBSIM_ORIGIN_DEG
        north = math.radians(self._get["position/lat-geod-deg"]() - lat0) * _R_NORTH
        east = math.radians(self._get["position/long-gc-deg"]() - lon0) * _R_EAST
        return self.origin + np.array([east, north])

    @property
    def velocity(self) -> np.ndarray:
        """Ground velocity (2,) m/s ENU."""
        get = self._get
        return np.array([get["velocities/v-east-fps"](), get["velocities/v-north-fps"]()]) * FT

    @property
    def heading(self) -> float:
        """Heading (rad, ENU from +x): where the nose points."""
        return math.pi / 2 - self._get["attitude/psi-rad"]()

    @property
    def speed(self) -> float:
        """Ground speed (m/s)."""
        return float(np.hypot(*self.velocity))

    @property
    def roll_deg(self) -> float:
        """Bank angle (deg, > 0 right wing down)."""
        return math.degrees(self._get["attitude/phi-rad"]())

    @property
    def airspeed_mps(self) -> float:
        """True airspeed (m/s)."""
        return self._get["velocities/vtrue-fps"]() * FT

    @property
    def altitude_m(self) -> float:
        """Altitude above sea level (m)."""
        return self._get["position/h-sl-ft"]() * FT

    def air_velocity(self) -> np.ndarray:
        """Horizontal velocity (2,) m/s ENU relative to the air (ground velocity - wind)."""
        ve, vn, we, wn = [get() for get in self._air]
        return np.array([ve - we, vn - wn]) * FT

    def step(self, accel: np.ndarray, dt: float) -> None:
        """Hold the acceleration command (2,) m/s^2 for dt seconds through the autopilot.

        Each flight-model step reads the loops' state by its property nodes, straight into
        :meth:`.autopilot.Autopilot.controls`'s arguments (no record made), and sets the four
        controls: the loop runs at the model's rate, through Python, so every call it makes is
        bound once here.
        """
        ap, h = self.autopilot, self.h
        vt, alt, hdot, phi, theta, p, q, r, beta = self._reads
        aileron, elevator, rudder, throttle = self._writes
        controls, run = ap.controls, self.fdm.run
        ap.command(np.asarray(accel, float), self.air_velocity(), vt() * FT)
        for _ in range(max(1, round(dt / h))):
            a, e, ru, t = controls(vt() * FT, alt() * FT, hdot() * FT, phi(), theta(), p(), q(),
                                   r(), beta(), h)
            aileron(a)
            elevator(e)
            rudder(ru)
            throttle(t)
            if not run():
                raise AircraftError(f"{self.aircraft}: JSBSim stopped")
