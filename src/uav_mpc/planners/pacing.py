"""Arrival together: the fleet's agreed arrival time, and the speed cap each UAV paces itself by.

Agreement (every step, from what every planner is told: the UAVs' latest plans): UAV j could
arrive at the earliest at

    T_j = t_j + L_j / v_max,j,   L_j = the length of its plan p_0..p_N + |p_N - target_j|,

t_j the time of its plan, or L_j the rest of its route (the route layer's path, planners/route.py)
where that is longer (:func:`own_remaining`). The fleet's arrival time is T* = max_j T_j over the
UAVs still flying, less rank_j slot (:func:`..fleet_pilot.arrival_slot`): UAV j aims at its slot
T* + rank_j slot, the one that needs longest for its slot flies flat out, and a delay of any UAV
(a detour, a UAV that yields) moves T* for all.

Pacing: only out of the pursuers' reach (:func:`outside_defences`), UAV i caps its speed towards
its step's goal at L_i / (T_i* - t), T_i* its slot, never above v_max nor below its floor
max(FLEET_PACE_MIN_FRACTION v_max, FLEET_PACE_PURSUER_FACTOR x the fastest active pursuer's top
speed) (a paced UAV still outruns every pursuer that chases); one that would have to fly slower
than its floor holds instead, its speed towards the goal down to -floor (back along its way,
:func:`hold_cap`). The cap is a row per prediction step on the velocity, n . v_k <= cap_k with n
the unit vector to the step's goal, relaxed to what braking at accel_max allows from the current
speed (always feasible): :class:`.rows.pace.PaceRows`. Near a pursuer no UAV is paced.

Taking turns at a shared target: a UAV that another one goes before waits at the target's door
(:func:`door_cap`), so that its separation disc leaves the target to the one going first.
"""

from __future__ import annotations

import math

import numpy as np

from ..assumptions import (
    FLEET_DOOR_BRAKE_FRACTION,
    FLEET_PACE_CLEARANCE_M,
    FLEET_PACE_LOOK_S,
    FLEET_PACE_MIN_FRACTION,
    FLEET_PACE_PURSUER_FACTOR,
)
from .observation import EnemyObservation


def remaining_length(path: np.ndarray, target: np.ndarray) -> float:
    """L (m): the length of the plan ``path`` (M + 1, 2) m, then straight to ``target`` (2,).

    Measured from the path's first point.
    """
    path = np.asarray(path, float)
    legs = np.diff(path, axis=0)
    return float(np.sum(np.hypot(legs[:, 0], legs[:, 1])) + np.hypot(*(path[-1] - target)))


def route_remaining(route: np.ndarray | None, p: np.ndarray) -> float:
    """How far (m) the polyline ``route`` (K, 2) m goes on from the point of it nearest ``p`` (2,).

    0 without a route (None or a single point).
    """
    if route is None or len(route) < 2:
        return 0.0
    a, b = route[:-1], route[1:]
    seg = b - a
    length = np.hypot(seg[:, 0], seg[:, 1])
    f = np.clip(np.einsum("kd,kd->k", np.asarray(p, float) - a, seg)
                / np.maximum(length, 1e-12) ** 2, 0.0, 1.0)
    nearest = a + f[:, None] * seg
    i = int(np.argmin(np.hypot(*(nearest - p).T)))
    return float((1.0 - f[i]) * length[i] + length[i + 1:].sum())


def own_remaining(path: np.ndarray, target: np.ndarray, route: np.ndarray | None) -> float:
    """L_i (m): its plan, then the rest of its route if that is longer than straight on.

    ``path`` (M + 1, 2) m its plan from its estimate, ``target`` (2,) m, ``route`` (K, 2) m the
    route layer's path to the target (None: fleeing, or no route layer).
    """
    straight = remaining_length(path, target)
    if route is None:
        return straight
    legs = np.diff(np.asarray(path, float), axis=0)
    planned = float(np.sum(np.hypot(legs[:, 0], legs[:, 1])))
    return max(straight, planned + route_remaining(route, path[-1]))


def earliest_arrival(t: float, remaining: float, speed_max: float) -> float:
    """T_j (s): from the plan's time ``t`` (s), ``remaining`` (m) at ``speed_max`` (m/s)."""
    return t + remaining / speed_max


def pace_floor(speed_max: float, pursuer_speeds: np.ndarray) -> float:
    """The least speed (m/s) pacing may cap at: FLEET_PACE_MIN_FRACTION v_max, outrunning pursuers.

    ``pursuer_speeds`` (nE,) m/s: how fast each platform closes in now (its top speed while it
    pursues, 0 while dormant or static).
    """
    fastest = float(np.max(pursuer_speeds, initial=0.0))
    return min(speed_max, max(FLEET_PACE_MIN_FRACTION * speed_max,
                              FLEET_PACE_PURSUER_FACTOR * fastest))


def pace_cap(now: float, remaining: float, agreed: float, speed_max: float,
             floor: float) -> float | None:
    """The speed cap (m/s) that arrives at ``agreed`` (s) from ``remaining`` (m) at ``now`` (s).

    None when no cap is needed (it would be v_max or more: the UAV is the one that sets T*).
    """
    left = agreed - now
    if left <= 0 or not math.isfinite(left):
        return None
    cap = remaining / left
    return None if cap >= speed_max else max(cap, floor)


def outside_defences(p: np.ndarray, enemies: list[EnemyObservation],
                     clearance: float = FLEET_PACE_CLEARANCE_M) -> bool:
    """Whether a UAV at ``p`` (2,) m may pace itself: clear of every mobile platform's reach.

    Every mobile platform's planning radius, grown by its top speed (pursuing or dormant) times
    FLEET_PACE_LOOK_S, at least ``clearance`` (m, FLEET_PACE_CLEARANCE_M: where pacing may
    slow it) away; a static range only outside it (the range rows keep a slow UAV out as well
    as a fast one).
    """
    p = np.asarray(p, float)
    return all(float(np.hypot(*(p - e.position))) - e.radius - FLEET_PACE_LOOK_S * e.threat_speed
               >= (clearance if e.threat_speed > 0 else 0.0) for e in enemies)


def hold_cap(now: float, remaining: float, agreed: float, speed_max: float,
             floor: float) -> float | None:
    """The pace (m/s) towards the goal that arrives at ``agreed`` (s), holding if need be.

    :func:`pace_cap`, except where the speed that arrives at ``agreed`` from ``remaining`` m
    at ``now`` s, c = remaining / (agreed - now), is below ``floor``: the UAV cannot wait by
    flying slower and holds, its speed towards the goal 2 c - floor >= -floor (negative: back
    along its way, as on a racetrack's outbound leg), so that c grows back to the floor (as
    it moves away c rises, and as time passes it shrinks towards it) and the UAV comes in at
    the floor speed. None when no cap is needed.
    """
    cap = pace_cap(now, remaining, agreed, speed_max, floor)
    left = agreed - now
    if cap is None or floor <= 0.0 or remaining / left >= floor:
        return cap
    return max(2.0 * remaining / left - floor, -floor)


def door_cap(distance: float, door: float, speed_max: float, accel_max: float) -> float | None:
    """The speed cap (m/s) towards the target that stops a UAV at the ``door`` (m) of it.

    A UAV ``distance`` m from its target's centre waits at ``door`` m while another UAV goes
    before it: its speed towards the target at most sqrt(2 f a_max (distance - door)), f the
    FLEET_DOOR_BRAKE_FRACTION (it stops at the door), and inside the door it backs out,
    -sqrt(2 f a_max (door - distance)), never faster than ``speed_max``. None where the cap
    would not bind (it is ``speed_max`` or more).
    """
    gap = distance - door
    cap = math.copysign(math.sqrt(2.0 * FLEET_DOOR_BRAKE_FRACTION * accel_max * abs(gap)), gap)
    return None if cap >= speed_max else max(cap, -speed_max)


def least_cap(*caps: float | None) -> float | None:
    """The least of the speed caps (m/s) that bind (None: no cap binds)."""
    bound = [c for c in caps if c is not None]
    return min(bound) if bound else None
