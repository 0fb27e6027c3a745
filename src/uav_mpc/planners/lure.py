"""Lure and dash: lead the pursuers away from a ringed target, then dash through it.

Pursuers that follow the UAV by their law (4.2) gather where it has been. A UAV that circles a
ringed target at the distance the pursuers turn it away from draws them onto the target (a
slower pursuer chasing a circling UAV settles on a circle s / speed_max as large, about the
same centre), and then no way in is certified. This layer looks for a better way once the UAV
has stalled (:class:`LureSearch`): fly one heading, then another (the *lure*: the pursuers
follow it), then turn to the target and dash to it. The dash is taken only when it is
certified against every platform's **reachable disc** (radius r + s t whatever the platform
does, as the safety filter of :mod:`.safety` checks), a way out after the target included:
on along the line through it for ever, or one of the unicycle's escapes from where the dash
passes it (:func:`dash_in_certified`). While it is flown, the plan is the dash itself
(:mod:`.stages.dash`).

:func:`lure_plan` searches two legs of LURE_HEADINGS headings each, flown at full acceleration
as :func:`.escape.candidate_paths` flies them, with the active pursuers predicted by their
pursuit law along each; at every LURE_STEP_S of the second leg it asks whether, from where the
UAV and the pursuers would then be, the dash is certified (:func:`dash_in_certified`: the
unicycle's turn towards the target at accel_max sampled every SAFETY_CHECK_DT, then the
straight legs checked in closed form, :func:`segment_clear` and :func:`.safety.dash_clear`).
It keeps the lure whose dash reaches the target first (the dash's start plus its distance at
speed_max). The pursuit law makes the lure a prediction, not a guarantee: the route only steers
by it, searches again every LURE_REPLAN_S while it follows one (the pursuers as observed then)
and takes the new lure when one is found, and the safety filter still checks every plan
against the reachable discs.

Units m, s, m/s; positions (2,) ENU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assumptions import (
    LURE_CLEARANCE_M,
    LURE_FIRST_S,
    LURE_HEADINGS,
    LURE_LOOK_S,
    LURE_MARGIN_M,
    LURE_REPLAN_S,
    LURE_STALL_S,
    LURE_STEP_S,
    SAFETY_CHECK_DT,
)
from .enemy_motion import reach_margins
from .safety import Escapes, dash_clear

#: Sample time (s) of the lures' prediction.
LURE_DT = 0.5
#: Lures' dashes certified at once, the earliest arrivals first (a batch of
#: :func:`dash_in_certified`).
LURE_CHUNK = 64


@dataclass(frozen=True)
class Lure:
    """A lure found: fly ``first`` (2,) for ``turn`` s, then ``second`` (2,) until ``dash`` s.

    Headings unit, ENU; times from when the lure was found. At ``dash`` the UAV turns to the
    target and dashes through it (``dash`` 0: certified now). ``clearance`` m: the least
    clearance of the lure's flight to the platforms' planning discs, pursuers predicted by
    their law.
    """

    first: np.ndarray
    turn: float
    second: np.ndarray
    dash: float
    clearance: float

    def heading(self, elapsed: float) -> np.ndarray:
        """The heading (2,) to fly ``elapsed`` s after the lure was found."""
        return self.first if elapsed < self.turn else self.second


def segment_clear(a: np.ndarray, w: np.ndarray, rho: np.ndarray, s: np.ndarray,
                  T: np.ndarray) -> np.ndarray:
    """Whether |a + w t| >= rho + s t for all t in [0, T]: a straight leg keeps out of a disc.

    ``a`` (..., 2) m the leg's start minus the disc's centre, ``w`` (..., 2) m/s its velocity,
    ``rho`` (...) m the disc's radius at the start, ``s`` (...) m/s how fast it grows, ``T``
    (...) s the leg's length. The difference of squares f(t) = (|w|^2 - s^2) t^2
    + 2 (a.w - rho s) t + |a|^2 - rho^2 must be >= 0 at both ends and, when its minimum lies
    inside (0, T), there too (:func:`.safety.dash_clear` is the leg of T = infinity).
    """
    lead = w[..., 0] ** 2 + w[..., 1] ** 2 - s**2
    slope = a[..., 0] * w[..., 0] + a[..., 1] * w[..., 1] - rho * s
    const = a[..., 0] ** 2 + a[..., 1] ** 2 - rho**2
    end = lead * T**2 + 2 * slope * T + const
    inside = (lead > 0) & (slope < 0) & (-slope < lead * T)
    return (const >= 0) & (end >= 0) & (~inside | (slope**2 <= lead * const))


def _turn_to(p: np.ndarray, v: np.ndarray, target: np.ndarray, centres: np.ndarray,
             radii: np.ndarray, speeds: np.ndarray, speed_max: float, accel_max: float,
             margin: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The dash's turn to ``target``: whether it keeps out, where it ends, its velocity, when.

    The unicycle's escape towards the target (:class:`.safety.Escapes`: the velocity turned
    straight to speed_max towards it at ``accel_max``), sampled every SAFETY_CHECK_DT for
    2 speed_max / accel_max s (the longest turn) against the reachable discs, the distance the
    UAV and a disc can close between two samples added to ``margin`` m. Returns (...) bool,
    the end (..., 2) m, the velocity w (..., 2) m/s and the end's time (s from now).
    """
    to = np.asarray(target, float) - p
    w = speed_max * to / np.maximum(np.hypot(to[..., 0], to[..., 1]), 1e-9)[..., None]
    dv = w - v
    T = np.hypot(dv[..., 0], dv[..., 1]) / accel_max  # (...) s to turn
    acc = dv / np.maximum(T, 1e-12)[..., None]
    times = SAFETY_CHECK_DT * np.arange(0, int(np.ceil(2 * speed_max / accel_max
                                                      / SAFETY_CHECK_DT)) + 1)
    t = times[:, None]  # (K, 1), broadcast against (..., 1) below
    ta = np.minimum(t, T[..., None, None])  # (..., K, 1)
    pos = (p[..., None, :] + v[..., None, :] * ta + 0.5 * acc[..., None, :] * ta**2
           + w[..., None, :] * (t - ta))  # (..., K, 2)
    gap = (np.hypot(pos[..., None, 0] - centres[..., None, :, 0],
                    pos[..., None, 1] - centres[..., None, :, 1])
           - radii - speeds * t - 0.5 * SAFETY_CHECK_DT * (speed_max + speeds))  # (..., K, n)
    return gap.min(axis=(-2, -1), initial=np.inf) >= margin, pos[..., -1, :], w, times[-1]


def dash_certified(p: np.ndarray, v: np.ndarray, target: np.ndarray, centres: np.ndarray,
                   radii: np.ndarray, speeds: np.ndarray, speed_max: float, accel_max: float,
                   margin: float = LURE_MARGIN_M) -> np.ndarray:
    """Whether the dash through ``target`` from each state keeps out of every reachable disc.

    ``p``, ``v`` (..., 2) the UAV's states, ``centres`` (..., n, 2), ``radii`` (n,) and
    ``speeds`` (n,) the platforms then (their discs grow at ``speeds`` from then on, whatever
    they do). The dash turns to the target (:func:`_turn_to`), then flies on along that line
    through the target for ever (:func:`.safety.dash_clear`). Returns (...) bool.
    """
    turn, end, w, t_end = _turn_to(p, v, target, centres, radii, speeds, speed_max, accel_max,
                                   margin)
    rho = radii + speeds * t_end + margin
    return turn & dash_clear(end[..., None, :] - centres, w[..., None, :], rho, speeds).all(-1)


def dash_in_certified(p: np.ndarray, v: np.ndarray, target: np.ndarray, centres: np.ndarray,
                      radii: np.ndarray, speeds: np.ndarray, speed_max: float,
                      accel_max: float, margin: float = LURE_MARGIN_M) -> np.ndarray:
    """Whether the dash to ``target`` from each state, then a way out, keeps out of every disc.

    As :func:`dash_certified`, or: the turn to the target (:func:`_turn_to`), straight on
    to the point of its line nearest the target (:func:`segment_clear`), and from there one
    of the unicycle's escapes (:func:`arrival_escapes`), the discs grown by then. The way out
    need not be the line through the target: a turn away from the pursuers after it counts.
    Returns (...) bool.
    """
    through = dash_certified(p, v, target, centres, radii, speeds, speed_max, accel_max, margin)
    turn, end, w, t_end = _turn_to(p, v, target, centres, radii, speeds, speed_max, accel_max,
                                   margin)
    rest = np.maximum(np.einsum("...d,...d->...", np.asarray(target, float) - end, w), 0.0
                      ) / speed_max**2  # (...) s on to the point nearest the target
    leg = segment_clear(end[..., None, :] - centres, w[..., None, :],
                        radii + speeds * t_end + margin, speeds, rest[..., None]).all(-1)
    out = arrival_escapes(end + w * rest[..., None], w, t_end + rest, centres, radii, speeds,
                          speed_max, accel_max, margin)
    return through | (turn & leg & out)


def arrival_escapes(q: np.ndarray, w: np.ndarray, t0: np.ndarray, centres: np.ndarray,
                    radii: np.ndarray, speeds: np.ndarray, speed_max: float, accel_max: float,
                    margin: float) -> np.ndarray:
    """Whether some escape from ``q`` (..., 2) m at velocity ``w`` (..., 2) keeps out, t0 s on.

    The unicycle's ESCAPE_HEADINGS escapes of :class:`.safety.Escapes` from the velocity
    ``w`` (speed_max along the dash), against the platforms' reachable discs grown by ``t0``
    (...) s: the turn sampled every SAFETY_CHECK_DT (the distance the UAV and a disc can close
    between two samples added to ``margin`` m), the dash after it for ever
    (:func:`.safety.dash_clear`). Returns (...) bool.
    """
    escapes = Escapes(speed_max, accel_max)
    local, w0, _ = escapes.at(np.zeros(2), np.array([speed_max, 0.0]))  # (H, K, 2), (H, 2)
    c, s = (w / speed_max)[..., 0], (w / speed_max)[..., 1]
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (..., 2, 2)
    pos = q[..., None, None, :] + np.einsum("...ed,hkd->...hke", R, local)  # (..., H, K, 2)
    vel = np.einsum("...ed,hd->...he", R, w0)  # (..., H, 2)
    times = t0[..., None] + escapes.times  # (..., K)
    cen = centres[..., None, None, :, :]  # (..., 1, 1, n, 2)
    gap = (np.hypot(pos[..., None, 0] - cen[..., 0], pos[..., None, 1] - cen[..., 1])
           - radii - speeds * times[..., None, :, None]
           - 0.5 * SAFETY_CHECK_DT * (speed_max + speeds))  # (..., H, K, n)
    turn = gap.min(axis=(-2, -1), initial=np.inf) >= margin  # (..., H)
    rho = radii + speeds * times[..., -1, None] + margin  # (..., n)
    dash = dash_clear(pos[..., -1, None, :] - centres[..., None, :, :], vel[..., None, :],
                      rho[..., None, :], speeds).all(-1)  # (..., H)
    return (turn & dash).any(-1)


def _race_won(p: np.ndarray, target: np.ndarray, centres: np.ndarray, radii: np.ndarray,
              speeds: np.ndarray, speed_max: float, margin: float) -> np.ndarray:
    """A necessary condition of :func:`dash_in_certified`, cheap: (...) bool.

    No mobile platform's reachable disc covers the target before the UAV, flying straight
    at speed_max, gets there, and the straight line to the target clears every static disc.
    """
    to = np.asarray(target, float) - p
    dist = np.hypot(to[..., 0], to[..., 1])
    c = centres - target
    ahead = np.hypot(c[..., 0], c[..., 1]) - radii - margin >= speeds * (dist / speed_max)[
        ..., None]
    w = speed_max * to / np.maximum(dist, 1e-9)[..., None]
    line = segment_clear(p[..., None, :] - centres, w[..., None, :], radii + margin,
                         0.0 * speeds, (dist / speed_max)[..., None])
    return (ahead & (line | (speeds > 0))).all(axis=-1)


def _fly(p: np.ndarray, v: np.ndarray, heads: np.ndarray, steps: int, speed_max: float,
         accel_max: float, centres: np.ndarray, chasing: np.ndarray, gains: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Full-acceleration turns towards each heading from each state, the pursuers chasing.

    From ``p``, ``v`` (B, 2) with the platforms at ``centres`` (B, n, 2), towards ``heads``
    (H, 2), ``steps`` of LURE_DT: the UAV as :func:`.escape.candidate_paths` flies it, each
    active pursuer (``chasing`` (n,) its speed limit, 0 for the others) by its law (4.2) from
    the UAV's position at the step's start. Returns positions and velocities (B, H, K, 2) and
    the platforms' centres (B, H, K, n, 2) at steps 1..K.
    """
    B, H, dt = len(p), len(heads), LURE_DT
    a = accel_max * heads[None]
    pos = np.broadcast_to(p[:, None], (B, H, 2)).copy()
    vel = np.broadcast_to(v[:, None], (B, H, 2)).copy()
    cen = np.broadcast_to(centres[:, None], (B, H, *centres.shape[1:])).copy()
    out_p, out_v, out_c = (np.empty((B, H, steps, 2)), np.empty((B, H, steps, 2)),
                           np.empty((B, H, steps, *centres.shape[1:])))
    moving = chasing > 0
    for k in range(steps):
        if moving.any():
            d = gains[moving, None] * (pos[:, :, None] - cen[:, :, moving])
            norm = np.maximum(np.hypot(d[..., 0], d[..., 1]), 1e-12)
            cen[:, :, moving] += dt * d * np.minimum(chasing[moving] / norm, 1.0)[..., None]
        new = vel + dt * a
        speed = np.hypot(new[..., 0], new[..., 1])
        new *= np.minimum(1.0, speed_max / np.maximum(speed, 1e-12))[..., None]
        pos = pos + 0.5 * dt * (vel + new)
        vel = new
        out_p[:, :, k], out_v[:, :, k], out_c[:, :, k] = pos, vel, cen
    return out_p, out_v, out_c


def lure_plan(p: np.ndarray, v: np.ndarray, target: np.ndarray, centres: np.ndarray,
              radii: np.ndarray, speeds: np.ndarray, chasing: np.ndarray, gains: np.ndarray,
              speed_max: float, accel_max: float) -> Lure | None:
    """The lure of up to two legs whose certified dash through ``target`` comes first, or None.

    From the UAV at ``p``, ``v`` (2,), against the platforms at ``centres`` (n, 2) with
    planning radii ``radii`` (n,), top speeds ``speeds`` (n,) (0: static), the active
    pursuers' speed limits ``chasing`` (n,) (0: not pursuing) and pursuit gains ``gains``
    (n,). A lure flies one of LURE_HEADINGS headings for one of LURE_FIRST_S, then another
    for up to LURE_LOOK_S, each at full acceleration, the pursuers chasing by their law
    (:func:`_fly`); every LURE_STEP_S along the second leg the dash is checked from the
    predicted state (:func:`dash_in_certified`, after the cheap :func:`_race_won`). A lure
    counts only while its flight keeps LURE_CLEARANCE_M outside every planning disc (the
    pursuers' reach margins of :func:`.enemy_motion.reach_margins` added). The dash that
    reaches the target first wins (its start plus its distance to the target at
    ``speed_max``); the candidates are certified in batches of LURE_CHUNK in that order.
    """
    p, v = np.asarray(p, float), np.asarray(v, float)
    if dash_in_certified(p, v, target, centres, radii, speeds, speed_max, accel_max):
        return Lure(np.zeros(2), 0.0, np.zeros(2), 0.0, np.inf)
    ang = 2 * np.pi * np.arange(LURE_HEADINGS) / LURE_HEADINGS
    heads = np.column_stack([np.cos(ang), np.sin(ang)])
    H, dt = len(heads), LURE_DT
    first = [int(round(t / dt)) for t in LURE_FIRST_S]
    p1, v1, c1 = _fly(p[None], v[None], heads, max(first), speed_max, accel_max,
                      centres[None], chasing, gains)
    margin1 = reach_margins(speeds, dt, max(first))  # (n, K)
    gap1 = np.minimum.accumulate((np.hypot(*np.moveaxis(p1[0, :, :, None] - c1[0], -1, 0))
                                  - radii - margin1.T).min(axis=-1, initial=np.inf), axis=1)
    # the second legs' starts: the UAV now, and each first leg after each of LURE_FIRST_S
    ks = [k - 1 for k in first if k > 0]
    P = np.vstack([p[None], p1[0][:, ks].reshape(-1, 2)])
    Vv = np.vstack([v[None], v1[0][:, ks].reshape(-1, 2)])
    C = np.concatenate([centres[None], c1[0][:, ks].reshape(-1, *centres.shape)])
    flown = np.concatenate([[np.inf], gap1[:, ks].reshape(-1)])  # (B,)
    leg1 = np.concatenate([[-1], np.repeat(np.arange(H), len(ks))])  # its heading (-1: none)
    t1 = np.concatenate([[0.0], np.tile((np.array(ks) + 1) * dt, H)])
    keep = flown >= LURE_CLEARANCE_M
    P, Vv, C, flown, leg1, t1 = P[keep], Vv[keep], C[keep], flown[keep], leg1[keep], t1[keep]
    steps = int(round(LURE_LOOK_S / dt))
    p2, v2, c2 = _fly(P, Vv, heads, steps, speed_max, accel_max, C, chasing, gains)
    margin2 = reach_margins(speeds, dt, steps)
    gap2 = np.minimum.accumulate((np.hypot(*np.moveaxis(p2[..., None, :] - c2, -1, 0))
                                  - radii - margin2.T).min(axis=-1, initial=np.inf), axis=2)
    every = int(round(LURE_STEP_S / dt))
    check = np.arange(every - 1, steps, every)  # (J,) the second legs' checked steps
    clear = np.minimum(gap2[:, :, check], flown[:, None, None])  # (B, H, J)
    at = (p2[:, :, check], v2[:, :, check], c2[:, :, check])
    t = np.broadcast_to(t1[:, None, None] + (check + 1)[None, None] * dt, clear.shape)  # s
    ok = (clear >= LURE_CLEARANCE_M) & _race_won(at[0], target, at[2], radii, speeds,
                                                 speed_max, LURE_MARGIN_M)
    # the dash's arrival at the target (s from now), were it flown straight at speed_max
    arrive = t + np.hypot(*np.moveaxis(at[0] - target, -1, 0)) / speed_max
    idx = np.flatnonzero(ok.reshape(-1))
    idx = idx[np.argsort(arrive.reshape(-1)[idx], kind="stable")]
    for chunk in np.array_split(idx, np.arange(LURE_CHUNK, len(idx), LURE_CHUNK)):
        b, h, j = np.unravel_index(chunk, ok.shape)  # the earliest arrivals first
        good = dash_in_certified(at[0][b, h, j], at[1][b, h, j], target, at[2][b, h, j],
                                 radii, speeds, speed_max, accel_max)
        if good.any():
            best = int(np.flatnonzero(good)[0])
            b0, h0 = int(b[best]), int(h[best])
            one = heads[leg1[b0]] if leg1[b0] >= 0 else heads[h0]
            return Lure(one, float(t1[b0]), heads[h0], float(t[b0, h0, j[best]]),
                        float(clear[b0, h0, j[best]]))
    return None


class LureSearch:
    """The lure of one mission: searched at most every LURE_REPLAN_S, then followed."""

    def __init__(self, target: np.ndarray, speed_max: float, accel_max: float):
        self.target, self.speed_max, self.accel_max = target, speed_max, accel_max
        self.lure: Lure | None = None
        self.found = -np.inf  # mission time (s) the lure followed was found
        self.searched = -np.inf  # mission time (s) of the last search
        self.dash = False  # whether a certified dash through the target is being flown
        self.until = -np.inf  # mission time (s) by which that dash is through the target
        self.line = np.zeros(2)  # that dash's direction (unit) when it was taken
        self.closest, self.closer = np.inf, 0.0  # the least distance (m) to the target, when
        self.defer = False  # a search due waits (the step is flown without one)

    def __eq__(self, other: object) -> bool:
        """Two searches are equal when they would steer alike (the same memory of the flight)."""
        if not isinstance(other, LureSearch):
            return NotImplemented
        return self._key() == other._key()

    def _key(self) -> tuple:
        lure = self.lure and (tuple(self.lure.first), self.lure.turn, tuple(self.lure.second),
                              self.lure.dash)
        return (tuple(self.target), lure, self.found, self.searched, self.dash, self.until,
                tuple(self.line), self.closest, self.closer)

    def stalled(self, p: np.ndarray, t: float) -> bool:
        """Whether the UAV at ``p`` (2,) has come no nearer the target for LURE_STALL_S, at t s."""
        d = float(np.hypot(*(np.asarray(p, float) - self.target)))
        if d < self.closest - 1.0:
            self.closest, self.closer = d, t
        return t - self.closer > LURE_STALL_S

    def find(self, p: np.ndarray, v: np.ndarray, discs, t: float) -> Lure | None:
        """The lure to follow at mission time ``t`` s from ``p``, ``v`` (2,) (``discs``: route's).

        A new search (:func:`lure_plan`) if the last was LURE_REPLAN_S ago and searches are
        not deferred (:attr:`defer`: a step flown from its own estimate, not its
        preparation): the lure it finds, from the pursuers as observed now, replaces the one
        followed. Else, or when it finds none, the last one found while it lasts (until its
        dash), else None.
        """
        kept = self.lure if self.lure is not None and t - self.found <= self.lure.dash else None
        if t - self.searched < LURE_REPLAN_S or self.defer:
            return kept
        self.searched = t
        lure = lure_plan(p, v, self.target, discs.centres, discs.radii, discs.speeds,
                         discs.chasing, discs.gains, self.speed_max, self.accel_max)
        if lure is None:
            return kept
        self.lure, self.found = lure, t
        return lure

    def start(self, p: np.ndarray, v: np.ndarray, discs, t: float) -> bool:
        """Whether the dash through the target is certified now: it is then flown."""
        self.dash = bool(dash_in_certified(p, v, self.target, discs.centres, discs.radii,
                                           discs.speeds, self.speed_max, self.accel_max))
        if self.dash:
            self.lure = None
            to = self.target - np.asarray(p, float)
            self.line = to / max(float(np.hypot(*to)), 1e-9)
            self.until = t + (float(np.hypot(*(np.asarray(p, float) - self.target)))
                              + 2 * self.speed_max**2 / self.accel_max) / self.speed_max
        return self.dash

    def dashing(self, t: float) -> bool:
        """Whether a dash taken goes on at ``t`` s.

        Until :meth:`stop` (the safety filter, not the route, keeps the UAV out of the discs
        meanwhile), or until the time the dash was to take (the turn to the target, then the
        straight line) has run out.
        """
        self.dash = self.dash and t <= self.until
        return self.dash

    def stop(self) -> None:
        """The safety filter flew its escape: the dash is over."""
        self.dash = False
