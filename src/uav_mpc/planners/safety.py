"""A safety filter: fly a plan only while an escape is known from where it leads.

The MPC keeps its plan out of the platforms' ranges as it predicts them (pursuit law (4.2) and a
reach margin); a pursuer that does not follow that law, or a plan that runs into a pocket two
pursuers can close, is not covered. This filter is a backup-policy check (a "gatekeeper", as
in Agrawal & Sreenath's safety filters): a plan is accepted when a *committed trajectory*, the
plan's first k steps followed by an escape from its state k, stays outside every platform's
**reachable range** for ever:

    |p(t) - c_j| >= r_j + s_j t + margin   for all t >= 0 and every platform j,

with c_j where platform j is now, r_j its planning radius and s_j its top speed (a mobile
platform's, pursuing or dormant; 0 for a static one): the disc every motion of platform j
within its top speed stays in, whatever law it follows. The escape (:class:`Escapes`) is a
turn within the UAV's envelope towards one of ESCAPE_HEADINGS headings (the first straight
on; the unicycle's full-acceleration change of velocity, an aircraft's banked turn at its
airspeed, rolled in and out at its command rate limit after its roll lag), then a dash at
speed_max; the dash is checked in closed form to t = infinity (:func:`dash_clear`: the
quadratic |a + w t|^2 - (rho + s t)^2 >= 0 for all t >= 0), the turn and the plan's prefix
every SAFETY_CHECK_DT with the distance either can cover between two samples added to the
margin.
The largest k (the whole plan first: "the plan ends where an escape is known") is taken.

When no k passes, the UAV flies the escape itself: a certified escape from the current state if
there is one, else the rest of the last committed trajectory (its plan, then its escape; an
aircraft flies both with state feedback towards the states certified, :func:`follow_command`,
:class:`EscapePath`, and commits to a plan only as far as it can fly it). Every
committed trajectory stays certified at the next step, because each platform is then inside
the disc it could reach in one step, so its reachable discs from there lie inside the ones
checked (up to one step's disturbance and estimation error, which the margin covers):
**once a step is certified, every later step is** - the UAV never enters a pocket it cannot
leave against any pursuer motion within the top speeds. What it does not cover: a pursuer
faster than the UAV's dash (it is never clear of it: no escape is certified, the filter flies
the best one it has), disturbances beyond the scenario's bound, and a first state that is
already uncertified.

Units m, s, m/s; positions (2,) ENU.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..assumptions import (
    ESCAPE_AIRSPEED_FLOOR_MPS,
    ESCAPE_AIRSPEED_GAIN_MPS,
    ESCAPE_HEADINGS,
    ESCAPE_NORMAL_FRACTION,
    SAFETY_CHECK_DT,
    SAFETY_TRACKING_GAINS,
)
from .apart import Apart

#: What an escape whose dash a disc catches loses in its score (m): more than any clearance.
CAUGHT = 1e7


@dataclass(frozen=True)
class Reach:
    """The platforms as the filter sees them, now.

    centres (n, 2) m, planning radii (n,) m and top speeds (n,) m/s (0: static).
    """

    centres: np.ndarray
    radii: np.ndarray
    speeds: np.ndarray


class Escapes:
    """The escape manoeuvres of one UAV: a turn within its envelope, then a dash.

    Escape h turns the velocity to the heading h (one of ``headings`` evenly spaced from the
    velocity's, the first straight on) and dashes on at speed_max:

    - a UAV that may fly at any speed (``speed_min`` 0, no normal limit: the unicycle of the
      thesis) steers its velocity straight to w = speed_max h at accel_max, reaching it after
      T = |w - v| / accel_max (<= 2 speed_max / accel_max): the quickest change of velocity,
      on a chord of the speed disc;
    - an aircraft (``speed_min`` > 0 or a normal limit: its envelope, :mod:`.envelope`) turns
      at its airspeed (clipped into [speed_min, speed_max]) with the normal acceleration
      a_n = min(accel_normal_max, accel_max) the shorter way round (an arc of radius s^2 / a_n),
      then speeds up along h at min(accel_forward_max, accel_max) to speed_max; the steady
      wind carries it meanwhile;
    - an aircraft with a command rate limit (``jerk_max`` and the planner's step ``dt``) does
      not bank at once: the normal part of its command ramps from the last command's at
      jerk_max (the roll rate) towards +-a_n and back to 0 in time to roll out on h
      (:func:`_turn_step`), step by step at ``dt`` as it is flown.

    Each is the same law from every state along it (:func:`escape_command`), so flying on an
    escape is flying the one checked.
    """

    def __init__(self, speed_max: float, accel_max: float, speed_min: float = 0.0,
                 accel_normal_max: float | None = None, accel_forward_max: float | None = None,
                 wind: np.ndarray | None = None, headings: int = ESCAPE_HEADINGS,
                 jerk_max: float | None = None, dt: float | None = None, lag: float = 0.0):
        self.speed_max, self.accel_max, self.speed_min = speed_max, accel_max, speed_min
        self.arc = speed_min > 0 or accel_normal_max is not None
        self.a_n = min(accel_normal_max or accel_max, accel_max)
        self.lag = float(lag) if self.arc else 0.0
        self.a_n_flown = self.a_n  # the normal limit a command may take (the feedback's)
        if self.lag > 0:  # a known lag: the turn keeps headroom for the feedback
            self.a_n = ESCAPE_NORMAL_FRACTION * self.a_n
        self.a_f = min(accel_forward_max or accel_max, accel_max)
        self.wind = np.zeros(2) if wind is None else np.asarray(wind, float)
        self.jerk = jerk_max if self.arc and jerk_max is not None and dt else None
        self.dt = float(dt or 0.0)
        # the last escape_margins asked of these escapes: (its arguments, its scores, headings)
        self.last_margins: tuple[tuple, np.ndarray, np.ndarray] | None = None
        # an aircraft (its roll lag known) may fly its escape faster than certified: it does
        # not brake in a steep turn, and trades height for speed (:meth:`fastest`)
        self.gain = ESCAPE_AIRSPEED_GAIN_MPS if self.lag > 0 and self.jerk is not None else 0.0
        ang = 2 * np.pi * np.arange(headings) / headings
        self.headings = np.column_stack([np.cos(ang), np.sin(ang)])  # (H, 2), frame of v
        if self.arc:  # the longest turn: half round at the top speed, then nothing to speed up
            longest = np.pi * speed_max / self.a_n + (speed_max - speed_min) / self.a_f
            if self.jerk is not None:  # rolling in and out, and the steps that round it
                self.turn_steps = int(np.ceil((np.pi * speed_max / self.a_n
                                               + 4 * self.a_n / self.jerk) / self.dt)) + 4
                longest += (self.turn_steps + 1) * self.dt
        else:
            longest = 2 * speed_max / accel_max
        longest += self.lag
        self.times = SAFETY_CHECK_DT * np.arange(1, int(np.ceil(longest / SAFETY_CHECK_DT)) + 1)
        # after the roll lag (:meth:`at`): the times from its end, and those before it
        self._lagged = self.times - self.lag
        self._held = self.times[:int(np.searchsorted(self.times, self.lag, side="right"))]
        if self.jerk is not None:  # compiled once per install, loaded now: not at a first check
            self._ramped(np.array([speed_max, 0.0]), np.zeros(2), self.headings, self.jerk,
                         self.times[:1])
            self.path(np.array([0.0, 0.0, speed_max, 0.0, 0.0, 0.0]), self.headings[0], 1)

    def path(self, x: np.ndarray, heading: np.ndarray, steps: int) -> np.ndarray:
        """States (steps + 1, 6) [p, v, u] of an aircraft's escape towards ``heading`` from x.

        :func:`escape_states` compiled for a rate-limited aircraft (:func:`.turns.escape_path`).
        """
        from .turns import escape_path  # numba: imported by an aircraft's filter only

        if self.jerk is None:
            raise ValueError("Escapes.path: only a rate-limited aircraft's escape is compiled")
        return escape_path(np.asarray(x, float), float(heading[0]), float(heading[1]),
                           float(self.wind[0]), float(self.wind[1]), self.dt, float(self.jerk),
                           float(self.a_n), float(self.speed_max), float(self.accel_max),
                           float(max(self.speed_min, 1e-3)), float(self.a_f * self.dt), steps)

    def fastest(self, v: np.ndarray, air_top: float | None = None) -> np.ndarray | None:
        """The ground velocity (2,) m/s of the fastest escape an aircraft may fly from ``v``.

        An aircraft near its bank limit cannot brake and cannot hold its height: the autopilot
        gives the height away for speed near the least airspeed, and the height it loses in a
        steep turn becomes speed. So the escape from a state of airspeed s may be flown at any
        airspeed up to s_hi = min(max(s, ``air_top``, speed_min + floor) + gain, speed_max)
        (``air_top`` m/s: the highest airspeed of the plan's steps before it, which the
        aircraft may not have braked from; gain ESCAPE_AIRSPEED_GAIN_MPS and floor
        ESCAPE_AIRSPEED_FLOOR_MPS, measured). Its turn's radius grows with the airspeed
        squared: the escapes at s and at s_hi bound the family flown, and the filter certifies
        both (:func:`escape_margins`). Returns ``v`` with its air velocity scaled to s_hi, or
        None when no faster escape is to be certified (the unicycle; s_hi <= s).
        """
        if self.gain <= 0:
            return None
        air = np.asarray(v, float) - self.wind
        speed = float(np.hypot(*air))
        top = min(max(speed, air_top or 0.0, self.speed_min + ESCAPE_AIRSPEED_FLOOR_MPS)
                  + self.gain, self.speed_max)
        if speed <= 1e-9 or top <= speed + 1e-9:
            return None
        return self.wind + air * (top / speed)

    def at(self, p: np.ndarray, v: np.ndarray, u: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The escapes from ``p``, ``v`` (2,) after the command ``u`` (2,): where each is.

        Returns positions (H, K, 2) m at ``times`` (K,) s, the dash velocities (H, 2) m/s
        (reached by then) and the headings (H, 2) (unit, ENU). ``u`` (m/s^2, the last command:
        where a rate-limited turn ramps from; default 0) matters only with ``jerk_max``.
        """
        if self.lag > 0:  # the aircraft answers after its roll lag: the last command held
            last = np.zeros(2) if u is None else np.asarray(u, float)
            p, v = np.asarray(p, float), np.asarray(v, float)
            pos, w, heads = self._after(p + v * self.lag + 0.5 * last * self.lag**2,
                                        v + last * self.lag, last, self._lagged)
            t = self._held
            pos[:, :len(t)] = p + v * t[:, None] + 0.5 * last * t[:, None]**2  # held (K', 2)
            return pos, w, heads
        return self._after(p, v, u, self.times)

    def _after(self, p: np.ndarray, v: np.ndarray, u: np.ndarray | None, times: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`at` without the lag, at ``times`` (K,) s (those < 0 are any positions)."""
        p, air = np.asarray(p, float), np.asarray(v, float) - self.wind
        speed = float(np.hypot(*air))
        c, s = (air / speed) if speed > 1e-9 else (1.0, 0.0)
        heads = self.headings @ np.array([[c, s], [-s, c]])  # the velocity's frame to ENU
        w = self.speed_max * heads
        t = times[None, :, None]
        if self.jerk is not None:
            from .turns import drifted  # numba: imported by an aircraft's filter only

            last = np.zeros(2) if u is None else np.asarray(u, float)
            pos = self._ramped(air, last, heads, self.jerk, times)
            drifted(pos, np.ascontiguousarray(p), np.ascontiguousarray(self.wind),
                    np.ascontiguousarray(times, float))  # (pos + p) + wind t, compiled
            return pos, w + self.wind, heads
        if self.arc:
            local = self._arcs(speed, times)
            pos = np.einsum("hkd,ed->hke", local, np.array([[c, -s], [s, c]]))
        else:
            dv = w - air
            T = np.hypot(dv[:, 0], dv[:, 1]) / self.accel_max  # (H,) s
            accel = dv / np.maximum(T, 1e-12)[:, None]  # accel_max towards w
            t_a = np.minimum(times[None, :], T[:, None])[..., None]  # accelerating
            pos = air * t_a + 0.5 * accel[:, None] * t_a**2 + w[:, None] * (t - t_a)
        for d in (0, 1):  # in place, the same numbers as (pos + p) + wind t, one axis at a time:
            pos[..., d] += p[d]  # broadcast over the last axis (2), numpy's inner loop would
            pos[..., d] += self.wind[d] * times  # run two elements long
        return pos, w + self.wind, heads

    def _arcs(self, speed: float, times: np.ndarray) -> np.ndarray:
        """The aircraft's escapes (H, K, 2) m at ``times`` (K,) s, in its air velocity's frame."""
        s0 = float(np.clip(speed, max(self.speed_min, 1e-3), self.speed_max))
        omega = self.a_n / s0
        turn = np.arctan2(self.headings[:, 1], self.headings[:, 0])  # (H,) signed, <= pi
        T1 = np.abs(turn) / omega
        T2 = (self.speed_max - s0) / self.a_f
        t = times[None, :]
        tt = np.minimum(t, T1[:, None])
        side = np.sign(turn)[:, None]
        x, y = s0 / omega * np.sin(omega * tt), side * s0 / omega * (1 - np.cos(omega * tt))
        tau = np.minimum(np.maximum(t - T1[:, None], 0.0), T2)  # speeding up along h
        run = s0 * tau + 0.5 * self.a_f * tau**2 + self.speed_max * np.maximum(
            t - T1[:, None] - T2, 0.0)
        return np.stack([x, y], -1) + run[..., None] * self.headings[:, None]

    def _ramped(self, air: np.ndarray, u: np.ndarray, heads: np.ndarray, jerk: float,
                times: np.ndarray) -> np.ndarray:
        """The rate-limited turns (H, K, 2) m at ``times`` (K,) s from the origin, in ENU.

        The wind's drift aside.

        Flies :func:`_turn_step` at ``dt`` from the air velocity ``air`` (2,) after the command
        ``u`` (2,) (``jerk`` m/s^3 its rate limit) for every heading until each is on its
        heading and rolled out, then runs each along its heading, speeding up at a_f to
        speed_max (the steps' last, partial speed-up taken as continuous: a difference below
        a_f dt^2 / 8). Between steps the command is constant: p(t) = p_k + v_k tau + u_k
        tau^2 / 2.

        The headings are flown by :func:`.turns.fly_turns` (compiled: each heading on its own,
        its banked arc in closed form, only until it is settled); the M steps are those of all
        the headings together, up to the first step where every one is done, a settled heading
        speeding up along itself meanwhile as :func:`_turn_step` flies it there
        (:func:`.turns.settled`, compiled too, with the positions at ``times``).
        """
        dt, H = self.dt, len(heads)
        behind_left = True  # the side the one straight behind is flown on (_sides)
        if H % 2 == 0 and H > 1:
            unit = air / max(float(np.hypot(*air)), 1e-9)
            behind = float(unit[0] * heads[H // 2, 1] - unit[1] * heads[H // 2, 0])
            behind_left = math.copysign(1.0, behind) > 0
        left, right = _sides(H, behind_left)
        from .turns import fly_turns, settled  # numba: imported by an aircraft's filter only

        heads = np.ascontiguousarray(heads)
        Vs, Us, dones, ds = fly_turns(
            np.asarray(air, float), np.asarray(u, float), heads, left, right, dt, float(jerk),
            float(self.a_n), float(self.speed_max), float(self.accel_max),
            float(max(self.speed_min, 1e-3)), float(self.a_f * dt), int(self.turn_steps))
        return settled(Vs, Us, dones, ds, heads, np.ascontiguousarray(times, float),
                       int(self.turn_steps), dt, float(self.a_f), float(self.speed_max),
                       float(max(self.speed_min, 1e-3)))


@functools.lru_cache(maxsize=None)
def _sides(H: int, behind_left: bool) -> tuple[np.ndarray, np.ndarray]:
    """The order :func:`.turns.fly_turns` flies H headings in: left, then right (int arrays).

    Heading 0 (straight on) alone, then each side the nearest first, each sharing the first
    steps of the one before; the one straight behind (H even) last on the side the turn starts
    to (``behind_left``): where its steps are those of the others, they are the same numbers.
    Kept per (H, side): not to be written to.
    """
    left, right = list(range(1, (H + 1) // 2)), list(range(H - 1, H // 2, -1))
    if H % 2 == 0 and H > 1:
        (left if behind_left else right).append(H // 2)
    return np.array(left, np.int64), np.array(right, np.int64)


def _turn_step(air: np.ndarray, u: np.ndarray, heads: np.ndarray, dt: float, e: Escapes,
               jerk: float) -> tuple[np.ndarray, np.ndarray]:
    """One step of rate-limited escape turns: the commands (H, 2) m/s^2 and whether each is done.

    From the air velocities ``air`` (H, 2) after the commands ``u`` (H, 2), towards the unit
    headings ``heads`` (H, 2), ``jerk`` (m/s^3) the rate limit. At the airspeed s (clipped
    into [speed_min, speed_max]) the normal command a moves from the last one's normal part
    by at most jerk dt towards the largest value (within +-a_n, and no more than the turn
    left in one step) from which a ramp down at jerk still rolls out on the heading: the
    turn left psi bounds a dt / s + (a^2 / (2 jerk) - a dt / 2) / s (the turn while rolling
    out). The tangential part is not rate-limited (the speed loop's, small on an aircraft).
    The velocity turns by a dt / s; on the heading, it speeds up at a_f to speed_max.
    Clipped to accel_max per axis. ``done``: on the heading with a normal command a
    roll-out step takes to 0.
    """
    # np.minimum / np.maximum for np.clip, the products written out: the same numbers, a
    # third of the time on these (H,) arrays (the escapes fly ~100 of these steps per check)
    j = jerk * dt
    ax, ay, hx, hy = air[:, 0], air[:, 1], heads[:, 0], heads[:, 1]
    speed = np.hypot(ax, ay)
    r = np.maximum(speed, 1e-9)
    ux, uy = ax / r, ay / r
    s = np.minimum(np.maximum(speed, max(e.speed_min, 1e-3)), e.speed_max)
    psi = np.arctan2(ux * hy - uy * hx, ux * hx + uy * hy)
    left = np.abs(psi)
    want = jerk * (np.sqrt(0.25 * dt**2 + 2 * left * s / jerk) - 0.5 * dt)
    want = np.sign(psi) * np.minimum(np.minimum(want, left * s / dt), e.a_n)
    last = ux * u[:, 1] - uy * u[:, 0]  # the last command's normal part
    a = np.minimum(np.maximum(np.minimum(np.maximum(want, last - j), last + j), -e.a_n), e.a_n)
    turn = a * dt / s
    on = np.abs(psi - turn) <= 1e-9
    c, n = np.cos(turn), np.sin(turn)
    size = np.where(on, np.minimum(s + e.a_f * dt, e.speed_max), s)
    new = np.empty_like(air)
    new[:, 0] = np.where(on, hx, c * ux - n * uy) * size
    new[:, 1] = np.where(on, hy, n * ux + c * uy) * size
    cmd = np.minimum(np.maximum((new - air) / dt, -e.accel_max), e.accel_max)
    return cmd, on & (np.abs(a) <= j + 1e-9)


def dash_clear(a: np.ndarray, w: np.ndarray, rho: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Whether |a + w t| >= rho + s t for all t >= 0: a straight dash outruns a growing disc.

    ``a`` (..., 2) m the dash's start minus the disc's centre, ``w`` (..., 2) m/s its
    velocity, ``rho`` (...) m the disc's radius then, ``s`` (...) m/s how fast it grows.
    The difference of squares is (|w|^2 - s^2) t^2 + 2 (a.w - rho s) t + |a|^2 - rho^2; it
    stays >= 0 when it is at t = 0 and either its slope there is >= 0 or it has no real root,
    and its leading coefficient is >= 0 (a disc growing faster than the dash catches it).
    """
    aa = a[..., 0] ** 2 + a[..., 1] ** 2
    lead = w[..., 0] ** 2 + w[..., 1] ** 2 - s**2
    slope = a[..., 0] * w[..., 0] + a[..., 1] * w[..., 1] - rho * s
    const = aa - rho**2
    return (const >= 0) & (lead >= 0) & ((slope >= 0) | (slope**2 <= lead * const))


def _gaps(points: np.ndarray, times: np.ndarray, reach: Reach) -> np.ndarray:
    """Clearance (..., K, n) m of points (..., K, 2) at times (K,) s to each reachable disc."""
    dx = points[..., 0, None] - reach.centres[:, 0]
    dy = points[..., 1, None] - reach.centres[:, 1]
    dx *= dx  # in place: the same numbers as sqrt(dx * dx + dy * dy), fewer arrays made
    dy *= dy
    dx += dy
    np.sqrt(dx, out=dx)
    dx -= reach.radii + reach.speeds * times[:, None]
    return dx


def _within_reach(p: np.ndarray, t0: float, duration: float, reach: Reach, speed: float
                  ) -> Reach:
    """The platforms whose reachable disc a flight of ``duration`` s from ``p`` may touch.

    The others' discs at t0 + duration are farther than the UAV flies at ``speed`` meanwhile.
    """
    d = np.hypot(*(reach.centres - p).T)
    near = d - reach.radii - reach.speeds * (t0 + duration) - speed * duration <= 0.0
    return Reach(reach.centres[near], reach.radii[near], reach.speeds[near])


def escape_margins(p: np.ndarray, v: np.ndarray, t0: float, reach: Reach,
                   escapes: Escapes, margin: float, u: np.ndarray | None = None,
                   air_top: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each escape's score (H,) and heading (H, 2): its least clearance (m) if its dash is clear.

    The escapes (:class:`Escapes`) from ``p``, ``v`` after the command ``u`` at ``t0`` s from
    now (the platforms' discs have grown by s t0 then). The turn is sampled every
    SAFETY_CHECK_DT: each sample's clearance counts less what the UAV and the disc can close
    between two samples; the dash must outrun every disc grown by ``margin`` m
    (:func:`dash_clear`), else the score is the clearance (at most CAUGHT) less 2 CAUGHT (an
    escape whose dash is clear ranks first). An
    escape is certified when its score is >= ``margin``. An aircraft's escape is scored at
    both ends of the airspeeds it may fly it at (:meth:`Escapes.fastest`, ``air_top`` m/s the
    highest airspeed of the plan before it): the lesser score counts.

    The same question asked twice in a row (an aircraft's dash, certified at its arrival when
    it is chosen, then checked by the safety stage as every plan is) is answered from the last
    answer (``escapes.last_margins``), the same arrays copied.
    """
    key = (*(np.asarray(a, float).tobytes() for a in (p, v, t0, margin, reach.centres,
                                                       reach.radii, reach.speeds)),
           None if u is None else np.asarray(u, float).tobytes(), air_top)
    last = escapes.last_margins
    if last is not None and last[0] == key:
        return last[1].copy(), last[2].copy()
    score, heads = _scores(p, v, t0, reach, escapes, margin, u)
    fast = escapes.fastest(v, air_top)
    if fast is not None:
        score = np.minimum(score, _scores(p, fast, t0, reach, escapes, margin, u)[0])
    escapes.last_margins = (key, score.copy(), heads.copy())
    return score, heads


def _scores(p: np.ndarray, v: np.ndarray, t0: float, reach: Reach, escapes: Escapes,
            margin: float, u: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`escape_margins` of the escapes from ``v`` alone."""
    dt = SAFETY_CHECK_DT
    pos, w, heads = escapes.at(p, v, u)
    times = t0 + escapes.times
    if escapes.jerk is not None:  # an aircraft's long turns: compiled, the same numbers
        from .turns import escape_scores

        c = [np.ascontiguousarray(a, float) for a in (w, p, reach.centres, reach.radii,
                                                       reach.speeds)]
        return escape_scores(pos, c[0], times, c[1], float(t0), c[2], c[3], c[4], float(margin),
                             float(escapes.speed_max), dt, CAUGHT), heads
    near = _within_reach(np.asarray(p, float), t0, times[-1] - t0 + dt, reach, escapes.speed_max)
    sampling = 0.5 * dt * (escapes.speed_max + near.speeds)
    turn = (_gaps(pos, times, near) - sampling).min(axis=(1, 2), initial=np.inf)
    start = (_gaps(np.asarray(p, float)[None, None], np.array([t0]), near)[0, 0]
             - sampling).min(initial=np.inf)
    a = pos[:, -1, None, :] - reach.centres  # (H, n, 2)
    rho = reach.radii + reach.speeds * times[-1] + margin
    clear = dash_clear(a, w[:, None, :], rho, reach.speeds).all(axis=1)
    least = np.minimum(np.minimum(turn, start), CAUGHT)
    return np.where(clear, least, least - 2 * CAUGHT), heads


def prefix_ok(path: np.ndarray, p0: np.ndarray, dt: float, reach: Reach, speed_max: float,
              margin: float) -> int:
    """How many steps k of a plan stay certified-clear: path (N, 2) m at dt, 2 dt, ...

    Each segment p_{i-1} p_i (p_0 = ``p0``) is sampled every SAFETY_CHECK_DT at most and must
    keep ``margin`` m plus the sampling allowance outside every reachable disc. Returns the
    number of leading steps that do.
    """
    dense, times, sub = densified(path, p0, dt)
    sampling = 0.5 * (dt / sub) * (speed_max + reach.speeds)
    ok = ((_gaps(dense, times, reach) - sampling).min(axis=1, initial=np.inf) >= margin)
    ok = ok.reshape(len(path), sub).all(axis=1)
    return len(path) if ok.all() else int(np.argmin(ok))


def densified(path: np.ndarray, p0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, int]:
    """A plan's path (N, 2) m at dt, 2 dt, ... from ``p0`` (2,), every SAFETY_CHECK_DT at most.

    Returns the points (N sub, 2) m on each segment p_{i-1} p_i, their times (N sub,) s from
    now and ``sub``, the samples per step.
    """
    sub = max(int(np.ceil(dt / SAFETY_CHECK_DT)), 1)
    pts = np.vstack([p0, path])
    f = np.arange(1, sub + 1) / sub
    dense = (pts[:-1, None] + f[:, None] * np.diff(pts, axis=0)[:, None]).reshape(-1, 2)
    times = dt * (np.repeat(np.arange(len(path)), sub) + np.tile(f, len(path)))
    return dense, times, sub


@dataclass(frozen=True)
class Verdict:
    """What the filter decided for one step.

    ``steps``: how many steps of the plan the commitment flies before its escape (0: the escape
    from the current state; -1: nothing certified, the best escape flown uncertified);
    ``heading`` (2,) the escape's heading; ``accepted``: the plan's first command is flown.
    """

    accepted: bool
    steps: int
    heading: np.ndarray


def certify(states: np.ndarray, dt: float, reach: Reach, escapes: Escapes, margin: float,
            apart: Apart | None = None) -> Verdict:
    """The longest committed trajectory of a plan: its first k steps, then a certified escape.

    ``states`` (N+1, >= 4) the plan's states x_0..x_N (position, velocity first). Tries
    k = N, then fewer steps, halving, down to 1; Verdict(False, ...) when none is certified
    (the caller then flies the escape: :func:`best_escape`). In a fleet (``apart``,
    :func:`.apart.escape_apart`) the whole committed trajectory, the plan's first k steps
    (every SAFETY_CHECK_DT) and the escape from x_k, must also keep clear of the UAVs ranked
    before this one (level >= 1): a UAV whose plan leads where its only escapes would run
    into an earlier UAV's plan flies its escape now, while one clear of it is left, instead
    of being pinned there later; and a plan that comes within an earlier UAV's disc (its
    separation rows capped at what the UAV can reach) is not committed to.
    """
    N = len(states) - 1
    k = min(prefix_ok(states[1:, :2], states[0, :2], dt, reach, escapes.speed_max, margin), N)
    top = prefix_airspeeds(states, escapes)
    while k >= 1:
        worst, heads = escape_margins(states[k, :2], states[k, 2:4], k * dt, reach, escapes,
                                      margin, states[k, 4:6], float(top[k]))
        ok = worst >= margin
        if apart is not None and ok.any():  # scored only where it decides: the escapes still ok
            pos, w, _ = escapes.at(states[k, :2], states[k, 2:4], states[k, 4:6])
            still = np.flatnonzero(ok)
            prefix, before, _ = densified(states[1:k + 1, :2], states[0, :2], dt)
            whole = np.concatenate([np.broadcast_to(prefix, (len(still), *prefix.shape)),
                                    pos[still]], axis=1)
            times = np.concatenate([before, k * dt + escapes.times])
            ok[still] = apart(whole, w[still], times, ahead_only=True)[0] >= 1
        if ok.any():
            return Verdict(True, k, heads[int(np.argmax(np.where(ok, worst, -np.inf)))])
        k = k // 2 if k > 1 else 0
    return Verdict(False, -1, np.zeros(2))


def prefix_airspeeds(states: np.ndarray, escapes: Escapes) -> np.ndarray:
    """The highest airspeed (N+1,) m/s of each plan state x_k and the states before it.

    ``states`` (N+1, >= 4) x_0..x_N: what an aircraft that does not brake in a turn may still
    fly at x_k (:meth:`Escapes.fastest`).
    """
    air = np.asarray(states, float)[:, 2:4] - escapes.wind
    return np.maximum.accumulate(np.hypot(air[:, 0], air[:, 1]))


def best_escape(p: np.ndarray, v: np.ndarray, reach: Reach, escapes: Escapes, margin: float,
                toward: np.ndarray, u: np.ndarray | None = None, apart: Apart | None = None
                ) -> tuple[np.ndarray, bool]:
    """The escape to fly from ``p``, ``v`` now: its heading (2,) and whether it is certified.

    ``u`` (2,) the last command (m/s^2; a rate-limited turn ramps from it).

    Among the certified escapes, the one whose heading is nearest ``toward`` (2,) m (the goal
    the MPC steered to); if none is certified, the one of best score (:func:`escape_margins`).
    In a fleet, ``apart`` (:func:`.apart.escape_apart`) ranks the certified escapes first by
    how clear they keep of the other UAVs, then by that heading.
    """
    worst, heads = escape_margins(p, v, 0.0, reach, escapes, margin, u)
    ok = worst >= margin
    if not ok.any():
        return heads[int(np.argmax(worst))], False
    to = np.asarray(toward, float) - p
    score = heads @ (to / max(float(np.hypot(*to)), 1e-9))
    if apart is not None:
        pos, w, _ = escapes.at(p, v, u)
        level, gap = apart(pos, w, escapes.times)
        score = score + 1e4 * level + np.where(level < 2, np.clip(gap, -1e3, 1e3), 0.0)
    return heads[int(np.argmax(np.where(ok, score, -np.inf)))], True


def escape_command(v: np.ndarray, heading: np.ndarray, dt: float, escapes: Escapes,
                   u: np.ndarray | None = None) -> np.ndarray:
    """The acceleration (2,) m/s^2 of one step of the escape towards ``heading`` from ``v``.

    The law of :class:`Escapes`: the unicycle's accel_max towards w = speed_max ``heading``
    (in the step that reaches it just what is left); the aircraft's turn of its air velocity
    by a_n / s per second at its airspeed s (in [speed_min, speed_max]) while the heading is
    more than that step's turn away, then along the heading at a_f up to speed_max; with a
    rate limit, :func:`_turn_step` from the last command ``u`` (2,) m/s^2 (default 0).
    Clipped to accel_max per axis.
    """
    e, h = escapes, np.asarray(heading, float)
    air = np.asarray(v, float) - e.wind
    if e.jerk is not None:
        last = np.zeros(2) if u is None else np.asarray(u, float)
        return _turn_step(air[None], last[None], h[None], dt, e, e.jerk)[0][0]
    if not e.arc:
        dv = e.speed_max * h - air
        gap = float(np.hypot(*dv))
        return dv / dt if gap <= e.accel_max * dt else e.accel_max * dv / gap
    s = float(np.clip(np.hypot(*air), max(e.speed_min, 1e-3), e.speed_max))
    turn = float(np.arctan2(air[0] * h[1] - air[1] * h[0], air @ h))
    step = e.a_n / s * dt
    if abs(turn) > step:
        c, n = np.cos(np.sign(turn) * step), np.sin(np.sign(turn) * step)
        direction = np.array([c * air[0] - n * air[1], n * air[0] + c * air[1]])
        new = s * direction / max(float(np.hypot(*direction)), 1e-12)
    else:
        new = h * min(s + e.a_f * dt, e.speed_max)
    return np.clip((new - air) / dt, -e.accel_max, e.accel_max)


def escape_states(x: np.ndarray, heading: np.ndarray, dt: float, steps: int, escapes: Escapes
                  ) -> np.ndarray:
    """States x_0..x_steps (steps+1, 6) [p, v, u] of the escape towards ``heading`` from x (6,).

    Each step flies :func:`escape_command` (its input u_k on x_{k+1}, as the planners' states
    carry the previous input).
    """
    out = np.empty((steps + 1, len(x)))
    out[0] = x
    for k in range(steps):
        p, v = out[k, :2], out[k, 2:4]
        u = escape_command(v, heading, dt, escapes, out[k, 4:6])
        v_new = v + dt * u
        out[k + 1, :2], out[k + 1, 2:4], out[k + 1, 4:] = p + 0.5 * dt * (v + v_new), v_new, u
    return out


def follow_command(states: np.ndarray, k: int, x: np.ndarray, escapes: Escapes,
                   gains: tuple[float, float] = SAFETY_TRACKING_GAINS) -> np.ndarray:
    """The command (2,) m/s^2 that flies step k of a committed plan from the estimate ``x``.

    The plan's own input u_k (``states`` (N+1, 6) x_0..x_N, u_k on x_{k+1}) plus a state
    feedback towards its state x_k now: u = u_k + Kp (p_k - p) + Kv (v_k - v) (``gains``
    (Kp 1/s^2, Kv 1/s)), so that the aircraft's tracking error (its roll lag, the wind's
    gusts) does not carry it away from the states certified. The normal part (on the air
    velocity) is clipped to the aircraft's normal limit (the bank limit: beyond it the aircraft
    only lags), then each axis to accel_max.
    """
    ref = states[k]
    return _feedback(states[k + 1, 4:6], ref[:2], ref[2:4], x, escapes, gains)


def _feedback(u: np.ndarray, p: np.ndarray, v: np.ndarray, x: np.ndarray, escapes: Escapes,
              gains: tuple[float, float] = SAFETY_TRACKING_GAINS) -> np.ndarray:
    """The command ``u`` (2,) m/s^2 plus :func:`follow_command`'s feedback towards p, v (2,)."""
    kp, kv = gains
    u = u + kp * (p - x[:2]) + kv * (v - x[2:4])
    air = np.asarray(x[2:4], float) - escapes.wind
    speed = float(np.hypot(*air))
    if escapes.arc and speed > 1e-9:
        t = air / speed
        n = np.array([-t[1], t[0]])
        u = t * float(t @ u) + n * float(np.clip(n @ u, -escapes.a_n_flown, escapes.a_n_flown))
    return np.clip(u, -escapes.accel_max, escapes.accel_max)


class EscapePath:
    """A certified escape as a path to fly along: ``at(t)``, where it is t s after its start.

    The escape of ``escapes`` towards ``heading`` (2,) from the state x (6,) [p, v, u], as
    :meth:`Escapes.at` certified it (the roll lag's hold, the turn, the dash to infinity).
    """

    def __init__(self, escapes: Escapes, x: np.ndarray, heading: np.ndarray):
        pos, w, heads = escapes.at(x[:2], x[2:4], x[4:6])
        h = int(np.argmax(heads @ np.asarray(heading, float)))
        self.times = np.concatenate([[0.0], escapes.times])  # (K+1,) s
        self.pos = np.vstack([x[:2], pos[h]])  # (K+1, 2) m
        self.vel = np.gradient(self.pos, self.times, axis=0)  # (K+1, 2) m/s
        self.vel[0] = x[2:4]
        self.w = w[h]  # (2,) m/s, the dash

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (2,) m and velocity (2,) m/s of the escape ``t`` s after its start."""
        end = float(self.times[-1])
        if t >= end:
            return self.pos[-1] + self.w * (t - end), self.w
        p = np.array([np.interp(t, self.times, self.pos[:, i]) for i in range(2)])
        v = np.array([np.interp(t, self.times, self.vel[:, i]) for i in range(2)])
        return p, v


class SafetyFilter:
    """The filter of one mission: :meth:`check` every plan, before its command goes out.

    It remembers the last committed trajectory (the accepted plan's states and how many of its
    steps come before the escape, with the escape's heading) to fly it when a later step
    certifies nothing: the plan, then the escape's law; for an aircraft whose roll lag is known
    (``escapes.lag``) both with state feedback, the plan's with :func:`follow_command`, the
    escape's towards its certified path (:class:`EscapePath`).
    """

    def __init__(self, dt: float, escapes: Escapes):
        self.dt, self.escapes = dt, escapes
        self._states: np.ndarray | None = None  # the committed plan's states (N+1, 6)
        self._steps = 0  # how many of them before the escape
        self._heading: np.ndarray | None = None  # the committed escape's heading (2,)
        self._age = 0  # steps since the commitment was made
        self._origin: np.ndarray | None = None  # the certified escape's start state (6,)
        self._path: EscapePath | None = None  # its path, once flown
        self.last: Verdict | None = None  # the last step's verdict
        self.apart: Apart | None = None  # in a fleet: the other UAVs' plans (.apart)

    def committed(self, x: np.ndarray) -> np.ndarray | None:
        """The states (K+1, 6) [p, v, u] of the committed trajectory from now, as flown.

        After :meth:`check` at the estimate ``x`` (6,): the rest of the committed plan's steps
        before its escape (the accepted plan's first k steps, or what is left of them while
        they are flown), then the escape's law from there until its turn is over (the dash
        at speed_max: zero acceleration on). Without a plan left, the escape from ``x``.
        None before the filter has chosen an escape. Row j + 1 carries the input of step j.
        """
        if self._heading is None:
            return None
        if self._states is not None and self._age <= self._steps:
            prefix = self._states[self._age:self._steps + 1]
        else:
            prefix = np.asarray(x, float)[None]
        turn = int(np.ceil(float(self.escapes.times[-1]) / self.dt)) + 1
        e = self.escapes
        if e.jerk is None:
            escape = escape_states(prefix[-1], self._heading, self.dt, turn, e)
        else:  # an aircraft's: some 300 steps, compiled (the same law)
            escape = e.path(prefix[-1], self._heading, turn)
        return np.vstack([prefix, escape[1:]])

    def check(self, states: np.ndarray | None, x: np.ndarray, reach: Reach, margin: float,
              goal: np.ndarray) -> np.ndarray | None:
        """None if the plan of ``states`` (N+1, 6) is accepted, else the command (2,) to fly.

        ``x`` (6,) the state estimate, ``reach`` the platforms now, ``margin`` m, ``goal`` (2,)
        m the point the plan steered to (an escape towards it is preferred). ``states`` None:
        no plan to check (the escape is flown).
        """
        self._age += 1
        if states is not None:
            self.last = certify(states, self.dt, reach, self.escapes, margin, self.apart)
            if self.last.accepted:
                self._states, self._steps = states, self.last.steps
                self._heading = self.last.heading
                self._age, self._origin, self._path = 0, states[self._steps], None
                return None
        heading, certified = best_escape(x[:2], x[2:4], reach, self.escapes, margin, goal, x[4:6],
                                         self.apart)
        if certified or self._heading is None:
            self._states, self._steps, self._heading, self._age = None, 0, heading, 0
            self._origin, self._path = (np.asarray(x, float) if certified else None), None
            self.last = Verdict(False, 0 if certified else -1, heading)
            return escape_command(x[2:4], heading, self.dt, self.escapes, x[4:6])
        self.last = Verdict(False, max(self._steps - self._age, 0), self._heading)
        if self._states is not None and self._age < self._steps:
            if self.escapes.lag <= 0:  # the unicycle: the plan's own input, as it flies it
                return self._states[self._age + 1, 4:].copy()
            return follow_command(self._states, self._age, x, self.escapes)
        u = escape_command(x[2:4], self._heading, self.dt, self.escapes, x[4:6])
        if self._origin is None or self.escapes.lag <= 0:
            return u
        if self._path is None:
            self._path = EscapePath(self.escapes, self._origin, self._heading)
        return _feedback(u, *self._path.at((self._age - self._steps) * self.dt), x, self.escapes)
