"""The fallback: a command without solving, when a step has no usable solution.

With a last solved plan made k steps ago (states x_k..x_{k+N}, :func:`tail_states`), fly it:

    du = (u_k - u_{k-1}) - K_cl (x - x_k),

so the UAV keeps to the path that plan kept out of the ranges (past its end it holds its last
velocity). Without one, the stabilising feedback du = -K_cl e0 towards the goal (blind to the
ranges). Either is clamped to the per-axis acceleration limit, then, if the next velocity
v + dt u would exceed speed_max, to the acceleration that brings it back onto the speed circle
(clipped again): the saturated feedback alone accelerates without bound, and a speed beyond the
planner's reach leaves every later step infeasible. Zero acceleration if the estimate is not
finite or the feedback overflows.
"""

from __future__ import annotations

import time

import numpy as np

from ..model import NU, POS, UPREV, VEL
from .plan import Plan
from .setup import PlannerSetup


def tail_states(tail: np.ndarray, k: int, dt: float) -> np.ndarray:
    """States x_k..x_{k+N} (N+1, 6) of the plan ``tail`` x_0..x_N (N+1, 6), k steps after it.

    Past its end the plan continues at its last velocity (m/s) with zero input; dt in s.
    """
    N = len(tail) - 1
    last = tail[-1]
    kept = max(N + 1 - k, 0)  # x_k..x_N still in the plan: copied as slices (every step)
    out = np.empty_like(tail)
    out[:kept] = tail[k:]
    out[kept:, POS] = last[POS] + np.outer(dt * np.arange(max(k, N + 1) - N, k + 1), last[VEL])
    out[kept:, VEL] = last[VEL]
    out[kept:, UPREV] = 0.0
    return out


def fallback_plan(setup: PlannerSetup, K: np.ndarray, tail: np.ndarray | None, x: np.ndarray,
                  e0: np.ndarray, t0: float) -> Plan:
    """The fallback of the module docstring, status ``fallback``.

    Parameters
    ----------
    setup : the planner's set-up (accel_max m/s^2 per axis, speed_max m/s, dt s, horizon N).
    K : (2, 6) the feedback gain K_cl.
    tail : (N+1, 6) the last solved plan's states x_k..x_{k+N} shifted to now, or None.
    x : (6,) the state estimate;  e0 : (6,) its error about the goal.
    t0 : time.perf_counter() at the step's start (s), for ``solve_ms``.
    """
    a, dt, vmax = setup.accel_max, setup.dt, setup.speed_max
    u = np.zeros(NU)
    if np.all(np.isfinite(x)):
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is caught below
            if tail is None:
                du = -K @ e0
            else:
                du = tail[1, UPREV] - tail[0, UPREV] - K @ (x - tail[0])
            u = np.clip(x[UPREV] + du, -a, a)
        v_next = x[VEL] + dt * u
        speed = float(np.hypot(*v_next))
        if speed > vmax:
            with np.errstate(over="ignore", invalid="ignore"):
                u = np.clip((v_next * (vmax / speed) - x[VEL]) / dt, -a, a)
        if not np.all(np.isfinite(u)):  # the feedback overflowed
            u = np.zeros(NU)
    prev = x[UPREV] if np.all(np.isfinite(x[UPREV])) else np.zeros(NU)
    if tail is None:
        path, inputs = np.tile(x[POS], (setup.horizon, 1)), np.tile(u, (setup.horizon, 1))
    else:
        path, inputs = tail[1:, POS], tail[1:, UPREV]
    return Plan(u=u, du=u - prev, path=path, cost=np.nan, status="fallback",
                solve_ms=1e3 * (time.perf_counter() - t0), inputs=inputs)
