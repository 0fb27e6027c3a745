"""An aircraft's dashes onto the target, compiled (numba): banked turns at the escapes' law.

A dash flies the rate-limited, bank-limited turn law of the safety filter's escapes
(:func:`.safety._turn_step`: the normal command ramps at the roll rate towards the bank limit
and rolls out on the heading asked), but the heading asked is the target's: each step the air
velocity is aimed so that the ground velocity (air plus the steady wind) points at the target
(pure pursuit). A dash may first fly towards a *hold* heading for some steps (straight on, or
turned away): from there a target inside the turning circle, which pure pursuit would circle for
ever, is met on a loop back (a re-attack). Unlike the escapes, a dash does not hold the last
command for the roll lag first: it is made again from the estimate every step and its first
command is the one sent (held, it would never turn); the roll lag is covered as it is for the
MPC's plans (the measured bound, the filter's feedback on a committed plan).

:func:`fly_dashes` flies a set of such dashes from one state and says where each passes the
target; :mod:`.stages.aircraft_dash` certifies them with the safety filter before one is flown.
numba compiles this module on its first import in a fresh install (cached beside it); only an
aircraft's planner imports it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import float64, int64, njit

from .turns import _C1, _C2, _N1, turn_law


@njit(cache=True)
def _aim(px, py, tx, ty, wx, wy, s):
    """The unit air heading (hx, hy) whose ground velocity (at airspeed s) points at the target."""
    bx, by = tx - px, ty - py
    d = math.hypot(bx, by)
    if d < 1e-9:
        return 1.0, 0.0
    bx, by = bx / d, by / d
    cross = wy * bx - wx * by  # the wind across the bearing (along its left normal (-by, bx))
    f = cross / s
    if abs(f) >= 1.0:
        return bx, by
    along = math.sqrt(1.0 - f * f)
    return along * bx + f * by, along * by - f * bx


@njit(cache=True)
def _law(ax, ay, cx, cy, hx, hy, dt, jerk, a_n, top, cap, low, grow):
    """One step of the escapes' turn law towards the unit heading (hx, hy): the command (2,).

    From the air velocity (ax, ay) after the command (cx, cy), as :func:`.safety._turn_step`
    flies it (:func:`.turns.turn_law`), each axis clipped to ``cap`` m/s^2.
    """
    nx, ny = turn_law(ax, ay, math.hypot(ax, ay), cx, cy, hx, hy, dt, jerk, a_n, top, low,
                      grow)[:2]
    ux, uy = (nx - ax) / dt, (ny - ay) / dt
    return (-cap if ux < -cap else (cap if ux > cap else ux),
            -cap if uy < -cap else (cap if uy > cap else uy))


@njit(cache=True)
def fly_dashes(x: np.ndarray, wind: np.ndarray, target: np.ndarray, holds: np.ndarray,
               hold_steps: np.ndarray, dt: float, jerk: float, a_n: float,
               top: float, cap: float, low: float, grow: float, steps: int, least: int,
               after: int, pass_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dashes from the state x (6,) [p, v, u] onto ``target`` (2,) m: their states and passes.

    Parameters
    ----------
    x : (6,) position m, ground velocity m/s, last command m/s^2 (ENU).
    wind : (2,) m/s, the steady wind.  target : (2,) m.
    holds : (C,) x 2 unit headings (ENU) each dash flies towards first, for ``hold_steps`` (C,)
        steps (0: pure pursuit from the start).
    dt : s, the step.  jerk : m/s^3, the rate limit.  a_n : m/s^2, the normal limit.
    top, low : m/s, the law's airspeed range.  cap : m/s^2 per axis.  grow : m/s, a_f dt.
    steps : the most steps a dash flies.  least : the fewest steps a dash flies once it has
        arrived (a horizon).  after : the steps it flies on past its arrival at least.
    pass_m : m, how near the target a dash must pass to arrive.

    Returns
    -------
    X : (C, steps + 1, 6) the states x_0..x_M of each dash (u_k on x_{k+1}, as the planners'
        states carry the previous input); after its arrival a dash flies straight on.
    arrive : (C,) int, the step nearest the target of the first pass within ``pass_m``
        (-1: none within ``steps``).
    flown : (C,) int, how many steps M each dash flew (once arrived, at least ``least`` and
        ``after`` past its arrival, within ``steps``).
    """
    C = holds.shape[0]
    X = np.zeros((C, steps + 1, 6))
    arrive = np.full(C, -1, np.int64)
    flown = np.zeros(C, np.int64)
    wx, wy, tx, ty = wind[0], wind[1], target[0], target[1]
    for c in range(C):
        for i in range(6):
            X[c, 0, i] = x[i]
        px, py, vx, vy, cx, cy = x[0], x[1], x[2], x[3], x[4], x[5]
        best, hx, hy, k = math.hypot(tx - px, ty - py), 0.0, 0.0, 0
        while k < steps:
            ax, ay = vx - wx, vy - wy
            if arrive[c] >= 0:  # arrived: straight on along the air velocity
                r = max(math.hypot(ax, ay), 1e-9)
                hx, hy = ax / r, ay / r
            elif k < hold_steps[c]:
                hx, hy = holds[c, 0], holds[c, 1]
            else:
                s = min(max(math.hypot(ax, ay), low), top)
                hx, hy = _aim(px, py, tx, ty, wx, wy, s)
            cx, cy = _law(ax, ay, cx, cy, hx, hy, dt, jerk, a_n, top, cap, low, grow)
            nvx, nvy = vx + dt * cx, vy + dt * cy
            px, py = px + 0.5 * dt * (vx + nvx), py + 0.5 * dt * (vy + nvy)
            vx, vy = nvx, nvy
            k += 1
            X[c, k, 0], X[c, k, 1], X[c, k, 2], X[c, k, 3] = px, py, vx, vy
            X[c, k, 4], X[c, k, 5] = cx, cy
            d = math.hypot(tx - px, ty - py)
            if arrive[c] < 0:
                if d <= pass_m and d <= best:
                    best = d
                elif best <= pass_m:  # past the nearest point of the pass
                    arrive[c] = k - 1
                else:
                    best = min(best, d)
            if arrive[c] >= 0 and k >= least and k >= arrive[c] + after:
                break
        flown[c] = k
    return X, arrive, flown


# Compiled when imported (as .turns' entry points), for the types the dash stage calls with.
fly_dashes.compile((_C1, _C1, _C1, _C2, _N1) + (float64,) * 7 + (int64,) * 3 + (float64,))
