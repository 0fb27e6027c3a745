"""The rate-limited escape turns of :class:`.safety.Escapes`, compiled (numba).

The safety filter flies, for each of its 16 escape headings, a turn whose normal command ramps
at the roll rate towards the bank limit, holds it and ramps back to roll out on the heading
(:func:`.safety._turn_step` is its law, on arrays). Flown on Python floats this loop was most
of an aircraft's planning step (about 58 steps of 16 headings, one to two checks a step);
compiled it is the same arithmetic, in the same order, on machine floats: the same numbers.

:func:`fly_turns` flies every heading until it is settled on its heading (each step as
:func:`.safety._turn_step` flies it): the headings on one side share the first steps of the
nearer one (a heading farther round asks at least as much, so the rate and the bank grant it
the same command), and the steps of the banked arc (the turn asked is +-a_n and granted, the
airspeed within its bounds, no axis clipped) are a constant-rate turn, taken in one go with
the velocity turned by a_n dt / s a step. It stops at a done step from which every later one
is done on the heading (its command not clipped, the next last command's normal part within
the rate's step): from there the velocity is the heading's times a speed that grows at a_f.

numba compiles this module's entry points when it is first imported in a fresh install (some
seconds; the ``compile`` calls at its end) and caches the machine code beside it
(``__pycache__``); an aircraft's planner imports it when it is built
(:class:`.stages.aircraft_dash.AircraftDash`), so a mission's step never waits for it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import bool_, float64, int64, njit


@njit(cache=True)
def fly_turns(air: np.ndarray, u: np.ndarray, heads: np.ndarray, left: np.ndarray,
              right: np.ndarray, dt: float, jerk: float, a_n: float, top: float, cap: float,
              low: float, grow: float, steps: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every heading's rate-limited turn from the air velocity ``air`` (2,) after ``u`` (2,).

    Parameters
    ----------
    air : (2,) m/s, the air velocity.  u : (2,) m/s^2, the last command.
    heads : (H, 2) unit headings, ENU; heading 0 is flown alone, then ``left`` and ``right``
        (index arrays, each the nearest first), each heading from the shared steps of the one
        before it on its side.
    dt : s, the step.  jerk : m/s^3, the rate limit.  a_n : m/s^2, the normal limit.
    top : m/s, speed_max.  cap : m/s^2, accel_max per axis.  low : m/s, the least airspeed of
    the law (speed_min, at least 1e-3).  grow : m/s, a_f dt.  steps : the most steps flown.

    Returns
    -------
    V : (H, steps + 1, 2) m/s, the air velocities v_0..v_d of each heading.
    U : (H, steps, 2) m/s^2, the commands u_1..u_d (u_k flown from v_{k-1} to
        v_k = v_{k-1} + dt u_k).
    done : (H, steps) bool, whether each step is done (on the heading, rolled out).
    flown : (H,) int, how many steps d each heading flew (the rest of its rows are zeros).
    """
    H = heads.shape[0]
    V = np.zeros((H, steps + 1, 2))
    U = np.zeros((H, steps, 2))
    done = np.zeros((H, steps), np.bool_)
    flown = np.zeros(H, np.int64)
    _fly(V, U, done, flown, 0, -1, 0, air, u, heads[0, 0], heads[0, 1], dt, jerk, a_n, top,
         cap, low, grow, steps)
    for side in (left, right):
        prev, lead = -1, 0
        for i in side:
            lead = _fly(V, U, done, flown, i, prev, lead, air, u, heads[i, 0], heads[i, 1], dt,
                        jerk, a_n, top, cap, low, grow, steps)
            prev = i
    return V, U, done, flown


@njit(cache=True)
def _fly(V, U, done, flown, i, prev, lead, air, u, hx, hy, dt, jerk, a_n, top, cap, low, grow,
         steps):
    """Heading i's turn into row i of V, U, done (flown[i] its steps); returns its ``lead``.

    ``prev`` >= 0: the heading nearer on the same side, whose ``lead`` first steps this one
    shares (copied, then flown on from there); -1: flown from ``air``, ``u``. ``lead`` returned:
    how many first steps every heading farther round on this side shares with this one.
    """
    j = jerk * dt
    if prev < 0:
        lead = 0
        V[i, 0, 0], V[i, 0, 1] = air[0], air[1]
        cx, cy = u[0], u[1]
    else:
        for k in range(lead + 1):
            V[i, k, 0], V[i, k, 1] = V[prev, k, 0], V[prev, k, 1]
        for k in range(lead):
            U[i, k, 0], U[i, k, 1] = U[prev, k, 0], U[prev, k, 1]
        cx, cy = (U[i, lead - 1, 0], U[i, lead - 1, 1]) if lead > 0 else (u[0], u[1])
    d = lead
    ax, ay = V[i, d, 0], V[i, d, 1]
    shared, size = True, math.hypot(ax, ay)
    while d < steps:
        speed = size  # |(ax, ay)|
        nx, ny, s, psi, turn_left, asked, want, last, a, turn, on = turn_law(
            ax, ay, size, cx, cy, hx, hy, dt, jerk, a_n, top, low, grow)
        free = abs(nx - ax) < cap * dt and abs(ny - ay) < cap * dt  # no axis clipped
        # every heading farther round on this side asks at least as much: granted the same a,
        # and turned as much towards it (no axis clipped: the turn is a's)
        shared = shared and free and a * psi > 0 and asked >= min(
            math.copysign(1.0, psi) * last + j, a_n) + 1e-5
        cx, cy = (nx - ax) / dt, (ny - ay) / dt
        cx = -cap if cx < -cap else (cap if cx > cap else cx)
        cy = -cap if cy < -cap else (cap if cy > cap else cy)
        ax, ay = ax + dt * cx, ay + dt * cy
        V[i, d + 1, 0], V[i, d + 1, 1] = ax, ay
        U[i, d, 0], U[i, d, 1] = cx, cy
        settled = on and abs(a) <= j + 1e-9
        done[i, d] = settled
        d += 1
        lead += 1 if shared else 0
        size = math.hypot(ax, ay)
        if settled and free and abs(ax * cy - ay * cx) <= j * size:
            break  # settled: every later step on the heading, done
        if want == a and abs(a) == a_n and not on and free and low < speed < top:
            # the banked arc: while the turn left keeps the heading's want above a_n (and
            # 1e-5 m/s^2 more, so that the headings farther round share it) and the next
            # last command keeps a_n within its rate's step
            skip = int((turn_left - arc_left(a_n + 1e-5, jerk, dt, s)) / abs(turn)) - 1
            skip = min(skip, steps - d)
            held = math.copysign(1.0, a) * (ax * cy - ay * cx) / size + j >= a_n + 1e-9
            if skip >= 2 and held and 2 * s * abs(math.sin(0.5 * turn)) < cap * dt * (1 - 1e-9):
                base, px, py = math.atan2(ay, ax), ax, ay
                for m in range(1, skip + 1):
                    theta = base + turn * m
                    vx, vy = math.cos(theta) * size, math.sin(theta) * size
                    V[i, d + 1, 0], V[i, d + 1, 1] = vx, vy
                    U[i, d, 0], U[i, d, 1] = (vx - px) / dt, (vy - py) / dt
                    d += 1
                    px, py = vx, vy
                lead += skip if shared else 0
                ax, ay = px, py
                cx, cy = U[i, d - 1, 0], U[i, d - 1, 1]
                size = math.hypot(ax, ay)
    flown[i] = d
    return lead


@njit(cache=True)
def turn_law(ax, ay, speed, cx, cy, hx, hy, dt, jerk, a_n, top, low, grow):
    """One step of :func:`.safety._turn_step`'s law towards the unit heading (hx, hy).

    From the air velocity (ax, ay) m/s (``speed`` its norm) after the command (cx, cy) m/s^2.
    Returns the new air velocity (nx, ny) before any axis is clipped, and the law's terms:
    the airspeed s (in [low, top]), the turn left psi (rad, signed) and |psi|, the normal
    command asked (unsigned) and wanted (signed, within a_n), the last command's normal part,
    the normal command granted a (within jerk dt of it and a_n), the turn a dt / s (rad) and
    whether it puts the velocity on the heading (then it speeds up by ``grow``, to ``top``).
    """
    j = jerk * dt
    r = speed if speed > 1e-9 else 1e-9
    ux, uy = ax / r, ay / r
    s = low if speed < low else (top if speed > top else speed)
    psi = math.atan2(ux * hy - uy * hx, ux * hx + uy * hy)
    turn_left = abs(psi)
    asked = jerk * (math.sqrt(0.25 * dt**2 + 2 * turn_left * s / jerk) - 0.5 * dt)
    if turn_left * s / dt < asked:
        asked = turn_left * s / dt
    want = math.copysign(asked if asked < a_n else a_n, psi)
    last = ux * cy - uy * cx  # the last command's normal part
    a = want if want > last - j else last - j
    a = a if a < last + j else last + j
    a = -a_n if a < -a_n else (a_n if a > a_n else a)
    turn = a * dt / s
    on = abs(psi - turn) <= 1e-9
    if on:
        size = min(s + grow, top)
        nx, ny = hx * size, hy * size
    else:
        c, n = math.cos(turn), math.sin(turn)
        nx, ny = (c * ux - n * uy) * s, (n * ux + c * uy) * s
    return nx, ny, s, psi, turn_left, asked, want, last, a, turn, on


@njit(cache=True)
def escape_path(x: np.ndarray, hx: float, hy: float, wx: float, wy: float, dt: float,
                jerk: float, a_n: float, top: float, cap: float, low: float, grow: float,
                steps: int) -> np.ndarray:
    """States x_0..x_steps (steps + 1, 6) [p, v, u] of an aircraft's escape from x (6,).

    :func:`.safety.escape_states` compiled, for a rate-limited aircraft (``jerk`` m/s^3): each
    step flies :func:`turn_law` towards the unit heading (hx, hy) from the air velocity
    v - (wx, wy) m/s after the last command, clipped to ``cap`` (accel_max) per axis; the
    position by the trapezoid, u_k carried on x_{k+1}. ``a_n``, ``top``, ``low``, ``grow`` as
    for :func:`fly_turns`.
    """
    out = np.empty((steps + 1, 6))
    out[0, :] = x
    for k in range(steps):
        vx, vy = out[k, 2], out[k, 3]
        ax, ay = vx - wx, vy - wy
        nx, ny, s, psi, turn_left, asked, want, last, a, turn, on = turn_law(
            ax, ay, math.hypot(ax, ay), out[k, 4], out[k, 5], hx, hy, dt, jerk, a_n, top, low,
            grow)
        cx, cy = (nx - ax) / dt, (ny - ay) / dt
        cx = -cap if cx < -cap else (cap if cx > cap else cx)
        cy = -cap if cy < -cap else (cap if cy > cap else cy)
        nvx, nvy = vx + dt * cx, vy + dt * cy
        out[k + 1, 0] = out[k, 0] + 0.5 * dt * (vx + nvx)
        out[k + 1, 1] = out[k, 1] + 0.5 * dt * (vy + nvy)
        out[k + 1, 2], out[k + 1, 3], out[k + 1, 4], out[k + 1, 5] = nvx, nvy, cx, cy
    return out


@njit(cache=True)
def arc_left(a_n: float, jerk: float, dt: float, s: float) -> float:
    """The turn left (rad) below which :func:`.safety._turn_step` asks less than a_n at speed s.

    Its want, min(jerk (sqrt(dt^2 / 4 + 2 psi s / jerk) - dt / 2), psi s / dt), is >= a_n
    exactly when psi >= max((a_n^2 / jerk + a_n dt) / (2 s), a_n dt / s).
    """
    return max((a_n**2 / jerk + a_n * dt) / (2 * s), a_n * dt / s)


@njit(cache=True)
def positions(P: np.ndarray, V: np.ndarray, U: np.ndarray, heads: np.ndarray,
              times: np.ndarray, M: int, dt: float, a_f: float, top: float) -> np.ndarray:
    """Where the turns (H, K, 2) m are at ``times`` (K,) s, sorted, from the origin.

    P, V (H, M + 1, 2) the positions (m) and velocities (m/s) at the M steps, U (H, M, 2) the
    commands (m/s^2) between them; ``heads`` (H, 2) the headings. Within the steps (t <= M dt)
    p(t) = P_m + V_m tau + U_m tau^2 / 2 (m = floor(t / dt) within 0..M-1, tau = t - m dt);
    after them each runs along its heading from its speed sigma, speeding up at ``a_f`` to
    ``top``: p(t) = P_M + (sigma tau + a_f tau^2 / 2 + top (t' - tau)) h with t' = t - M dt
    and tau = min(t', (top - sigma) / a_f). numpy's arithmetic in numpy's order, per element.
    """
    H, K = heads.shape[0], times.shape[0]
    pos = np.empty((H, K, 2))
    end = M * dt
    half = 0.5 * a_f
    for i in range(H):
        sigma = math.hypot(V[i, M, 0], V[i, M, 1])
        T2 = max(top - sigma, 0.0) / a_f
        for k in range(K):
            t = times[k]
            if t <= end:
                m = min(max(int(t / dt), 0), M - 1)
                tau = t - m * dt
                for d in range(2):
                    pos[i, k, d] = P[i, m, d] + V[i, m, d] * tau + 0.5 * U[i, m, d] * (tau * tau)
            else:
                after = t - end
                tau = min(after, T2)
                run = sigma * tau + half * (tau * tau) + top * (after - tau)
                for d in range(2):
                    pos[i, k, d] = P[i, M, d] + run * heads[i, d]
    return pos


@njit(cache=True)
def least_clearance(points: np.ndarray, times: np.ndarray, centres: np.ndarray,
                    radii: np.ndarray, speeds: np.ndarray, sampling: np.ndarray) -> np.ndarray:
    """Each path's least clearance (B,) m to the reachable discs, less the sampling allowance.

    min over k, j of |points[b, k] - c_j| - (r_j + s_j times[k]) - sampling_j for points
    (B, K, 2) m at ``times`` (K,) s (sorted), the discs' centres (n, 2) m, radii (n,) m and
    speeds (n,) m/s, ``sampling`` (n,) m: ``(_gaps(points, times, reach) - sampling).min(axis=
    (1, 2))`` of :mod:`.safety`, the same numbers. Samples that cannot be the least are
    skipped: from one sample to the next a clearance falls by at most the path's step
    (its longest, each path's) plus the disc's growth s_j (t_{k+1} - t_k), so from a sample
    q such steps above the least so far the next q - 1 samples are above it too (the bound is
    taken 1 % and 1e-6 m larger against rounding; the steps compared squared).
    """
    B, K, n = points.shape[0], points.shape[1], centres.shape[0]
    out = np.full(B, np.inf)
    tick = 0.0
    for k in range(K - 1):
        tick = max(tick, times[k + 1] - times[k])
    for b in range(B):
        step, bad = 0.0, False
        for k in range(K - 1):
            dx, dy = points[b, k + 1, 0] - points[b, k, 0], points[b, k + 1, 1] - points[b, k, 1]
            d = dx * dx + dy * dy
            if d != d and (math.isinf(dx) or math.isinf(dy)):
                d = math.inf  # as hypot: infinite when either is
            step = max(step, d)
            bad = bad or not d >= 0.0  # a NaN point: its clearance is NaN, so is the least
        step = math.sqrt(step)
        least = np.inf
        for j in range(n):
            cx, cy, r, s = centres[j, 0], centres[j, 1], radii[j], speeds[j]
            allowance = sampling[j]
            fall = 1.01 * (step + s * tick) + 1e-6  # m, the most a clearance falls a sample
            k = 0
            while k < K:
                dx, dy = points[b, k, 0] - cx, points[b, k, 1] - cy
                gap = math.sqrt(dx * dx + dy * dy) - (r + s * times[k]) - allowance
                if gap < least:
                    least = gap
                elif not gap >= least:
                    bad = True  # NaN: so is the least, as numpy's min says
                jump = (gap - least) / fall  # NaN (never a skip) on a path with a NaN or inf
                k += int(jump) if 2.0 <= jump < K else (K if jump >= K else 1)
        out[b] = np.nan if bad and n > 0 else least
    return out


@njit(cache=True)
def settled(Vs: np.ndarray, Us: np.ndarray, dones: np.ndarray, flown: np.ndarray,
            heads: np.ndarray, times: np.ndarray, steps: int, dt: float, a_f: float,
            top: float, low: float) -> np.ndarray:
    """The turns of :func:`fly_turns` (its V, U, done, flown) at ``times`` (K,) s: (H, K, 2) m.

    The M steps are those of all the headings together, up to the first step where every one
    is done (on its heading, rolled out; a heading's steps after its ``flown`` are done), at
    most ``steps``; a heading settled before step M speeds up along itself meanwhile, from its
    airspeed (clipped into [``low``, ``top``]) by a_f dt a step to ``top``, its commands the
    velocity's differences over dt. The positions between steps are the trapezoid's sums, then
    :func:`positions`. numpy's arithmetic of :meth:`.safety.Escapes._ramped` in numpy's order,
    per element (the code it replaces: the same numbers).
    """
    H = heads.shape[0]
    length = 0
    for i in range(H):
        length = max(length, flown[i])
    M = steps
    for k in range(length):
        every = True
        for i in range(H):
            if not (dones[i, k] or k >= flown[i]):
                every = False
                break
        if every:
            M = k + 1
            break
    V = np.empty((H, M + 1, 2))
    U = np.empty((H, M, 2))
    P = np.zeros((H, M + 1, 2))
    step = a_f * dt
    half = 0.5 * dt
    for i in range(H):
        d = min(flown[i], M)
        for k in range(M + 1):
            V[i, k, 0], V[i, k, 1] = Vs[i, k, 0], Vs[i, k, 1]
        for k in range(M):
            U[i, k, 0], U[i, k, 1] = Us[i, k, 0], Us[i, k, 1]
        s = math.hypot(V[i, d, 0], V[i, d, 1])
        s = min(max(s, low), top)
        for k in range(d + 1, M + 1):
            size = min(s + step * (k - d), top)
            V[i, k, 0], V[i, k, 1] = size * heads[i, 0], size * heads[i, 1]
        for k in range(d, M):
            U[i, k, 0] = (V[i, k + 1, 0] - V[i, k, 0]) / dt
            U[i, k, 1] = (V[i, k + 1, 1] - V[i, k, 1]) / dt
        for k in range(M):
            for e in range(2):
                P[i, k + 1, e] = P[i, k, e] + half * (V[i, k, e] + V[i, k + 1, e])
    return positions(P, V, U, heads, times, M, dt, a_f, top)


@njit(cache=True)
def drifted(pos: np.ndarray, p: np.ndarray, wind: np.ndarray, times: np.ndarray) -> None:
    """The escapes ``pos`` (H, K, 2) m from the origin moved to start at ``p``, in place.

    ``p`` (2,) m; they drift with the ``wind`` (2,) m/s at ``times`` (K,) s: (pos + p) + wind t,
    numpy's order per element (:meth:`.safety.Escapes._after`'s in-place sums, in one pass).
    """
    for i in range(pos.shape[0]):
        for k in range(pos.shape[1]):
            t = times[k]
            for d in range(2):
                pos[i, k, d] = (pos[i, k, d] + p[d]) + wind[d] * t


@njit(cache=True)
def _least(a: float, b: float) -> float:
    """np.minimum of two floats: NaN when either is."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@njit(cache=True)
def escape_scores(pos: np.ndarray, w: np.ndarray, times: np.ndarray, p: np.ndarray, t0: float,
                  centres: np.ndarray, radii: np.ndarray, speeds: np.ndarray, margin: float,
                  speed_max: float, dt: float, caught: float) -> np.ndarray:
    """The escapes' scores (H,) of :func:`.safety._scores` for an aircraft's turns, compiled.

    ``pos`` (H, K, 2) m the escapes at ``times`` (K,) s (t0 + the escapes' times), ``w`` (H, 2)
    m/s their dashes, from ``p`` (2,) m at ``t0`` s; the discs' centres (n, 2) m, radii (n,) m
    and speeds (n,) m/s (:class:`.safety.Reach`), ``margin`` m, ``speed_max`` m/s, ``dt`` s the
    sampling step (SAFETY_CHECK_DT), ``caught`` the score lost by an escape whose dash a disc
    catches (:data:`.safety.CAUGHT`). The turns are checked against the discs within reach of
    the flight (:func:`.safety._within_reach`) by :func:`least_clearance`, the start too, each
    sample less the sampling allowance; every dash against every disc (:func:`.safety.dash_clear`).
    numpy's arithmetic of :func:`.safety._scores`, in its order: the same numbers.
    """
    H, K, n = pos.shape[0], pos.shape[1], centres.shape[0]
    duration = times[K - 1] - t0 + dt
    keep = np.zeros(n, np.bool_)
    for j in range(n):
        d = math.hypot(centres[j, 0] - p[0], centres[j, 1] - p[1])
        keep[j] = d - radii[j] - speeds[j] * (t0 + duration) - speed_max * duration <= 0.0
    idx = np.flatnonzero(keep)
    m = idx.shape[0]
    near_c, near_r, near_s = np.empty((m, 2)), np.empty(m), np.empty(m)
    sampling = np.empty(m)
    start = np.inf
    for q in range(m):
        j = idx[q]
        near_c[q, 0], near_c[q, 1], near_r[q], near_s[q] = (centres[j, 0], centres[j, 1],
                                                            radii[j], speeds[j])
        sampling[q] = 0.5 * dt * (speed_max + speeds[j])
        dx, dy = p[0] - centres[j, 0], p[1] - centres[j, 1]
        start = _least(start, math.sqrt(dx * dx + dy * dy) - (radii[j] + speeds[j] * t0)
                       - sampling[q])
    turn = least_clearance(pos, times, near_c, near_r, near_s, sampling)
    end = times[K - 1]
    out = np.empty(H)
    for h in range(H):
        clear = True
        for j in range(n):
            a0, a1 = pos[h, K - 1, 0] - centres[j, 0], pos[h, K - 1, 1] - centres[j, 1]
            rho = radii[j] + speeds[j] * end + margin
            s = speeds[j]
            lead = w[h, 0] * w[h, 0] + w[h, 1] * w[h, 1] - s * s
            slope = a0 * w[h, 0] + a1 * w[h, 1] - rho * s
            const = a0 * a0 + a1 * a1 - rho * rho
            if not (const >= 0 and lead >= 0 and (slope >= 0 or slope * slope <= lead * const)):
                clear = False
                break
        least = _least(_least(turn[h], start), caught)
        out[h] = least if clear else least - 2 * caught
    return out


# Compiled (or loaded from numba's cache) when this module is imported, for the argument types the
# filter calls with (contiguous float64 arrays): not inside a mission's first step, where the
# compilation of a fresh install (seconds) would make the command late.
_C1, _C2, _C3, _N1 = float64[::1], float64[:, ::1], float64[:, :, ::1], int64[::1]
fly_turns.compile((_C1, _C1, _C2, _N1, _N1) + (float64,) * 7 + (int64,))
positions.compile((_C3, _C3, _C3, _C2, _C1, int64, float64, float64, float64))
least_clearance.compile((_C3, _C1, _C2, _C1, _C1, _C1))
settled.compile((_C3, _C3, bool_[:, ::1], _N1, _C2, _C1, int64) + (float64,) * 4)
drifted.compile((_C3, _C1, _C1, _C1))
escape_scores.compile((_C3, _C2, _C1, _C1, float64, _C2, _C1, _C1) + (float64,) * 4)
