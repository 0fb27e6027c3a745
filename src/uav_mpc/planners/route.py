"""A route above the horizon (the thesis's Sec. 2 "global + local"): where the MPC steers to.

The MPC sees N dt seconds ahead (2-10 s on the random layouts); behind a platform, or between
pursuers closing in, its target cost makes it stall at the boundary nearest the target, where a
pursuer catches a slow UAV. This layer, run every planning step, gives the MPC a goal instead
of the target:

- **Route**: a tangent (visibility) graph around every platform's disc inflated by
  ROUTE_CLEARANCE_M plus what the platform could close in before the UAV gets there
  (threat speed times the UAV's time to reach the disc, at most ROUTE_REACH_TIME_S), each disc
  circumscribed by a ROUTE_SIDES-gon; its shortest path from the UAV to the target chooses
  the side of each platform. The goal is the point ROUTE_LOOKAHEAD_S speed_max along that path
  (a carrot that keeps the UAV moving at speed round the corners), or the target itself when
  the path is the straight line (the thesis's behaviour where nothing is in the way).
  A disc holding the UAV or the target is shrunk to leave it outside; with no path the
  inflation is scaled down (ROUTE_INFLATION_SCALES) before giving up. The graph is searched
  again every ROUTE_REPLAN_S (pursuers move) and after fleeing; in between the carrot moves
  along the last route from the point of it nearest the UAV.
- **Flee**: the UAV is inside an active pursuer's inflated disc, no path exists even around the
  bare planning discs, or the last plan found no way to keep out (:meth:`Route.alarm`, then for
  ROUTE_FLEE_HOLD_S): the goal is far along the manoeuvre of :func:`.escape.candidate_paths`
  that keeps the UAV furthest outside every platform over ROUTE_FLEE_LOOK_S, the pursuers
  predicted with their pursuit law (:func:`flee_heading`); ties go to the heading nearest the
  target.
  Pursuers slower than the UAV are always outrun this way; the safety itself stays with the
  MPC's constraints (a goal is only a cost).

Units m, s, m/s; positions (2,) ENU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

from ..assumptions import (
    PURSUIT_MARGIN_TIME_S,
    ROUTE_CLEARANCE_M,
    ROUTE_FLEE_HOLD_S,
    ROUTE_FLEE_LOOK_S,
    ROUTE_INFLATION_SCALES,
    ROUTE_LOOKAHEAD_S,
    ROUTE_REACH_TIME_S,
    ROUTE_REPLAN_S,
    ROUTE_SIDES,
)
from .escape import candidate_paths

#: How a goal was chosen (:attr:`Route.kind`).
DIRECT, ROUTED, FLEE = "direct", "route", "flee"


@dataclass(frozen=True)
class Discs:
    """Platforms as the route sees them.

    centres (n, 2) m, planning radii (n,) m; threat speeds (n,) m/s (how fast each may close
    in: a mobile platform's speed limit, 0 for a static one); chasing (n,) m/s the speed limit
    of each active pursuer (0 if not pursuing); gains (n,) 1/s their pursuit gains (4.2).
    """

    centres: np.ndarray
    radii: np.ndarray
    speeds: np.ndarray
    chasing: np.ndarray
    gains: np.ndarray


def inflated_radii(p: np.ndarray, target: np.ndarray, discs: Discs, speed_max: float,
                   scale: float = 1.0, keep: bool = True) -> np.ndarray:
    """Radii (n,) m the route keeps out of, from the UAV at ``p``.

    r + scale (ROUTE_CLEARANCE_M + s min(t, ROUTE_REACH_TIME_S)), t the time the UAV needs
    at speed_max to reach the disc; with ``keep`` a disc holding ``p`` or ``target`` is shrunk
    to 1 m short of it (the route must start and end somewhere).
    """
    d = np.hypot(*(discs.centres - p).T)
    t = np.maximum(d - discs.radii, 0.0) / speed_max
    R = discs.radii + scale * (ROUTE_CLEARANCE_M + discs.speeds * np.minimum(t, ROUTE_REACH_TIME_S))
    if not keep:
        return R
    d_target = np.hypot(*(discs.centres - target).T)
    return np.minimum(R, np.minimum(d, d_target) - 1.0)


def shortest_route(p: np.ndarray, target: np.ndarray, centres: np.ndarray,
                   radii: np.ndarray, sides: int = ROUTE_SIDES) -> np.ndarray | None:
    """The shortest polyline (K, 2) m from ``p`` to ``target`` outside every disc, or None.

    Nodes are the vertices of a ``sides``-gon circumscribing each disc (centres (n, 2), radii
    (n,) m) that lie outside every other disc; two nodes are joined when the segment between
    them stays outside every disc. The polyline starts at ``p`` and ends at ``target``.
    """
    ang = 2 * np.pi * np.arange(sides) / sides
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    outer = radii / np.cos(np.pi / sides) + 1e-3
    verts = (centres[:, None, :] + outer[:, None, None] * ring[None]).reshape(-1, 2)
    inside = np.hypot(*(verts[:, None] - centres[None]).transpose(2, 0, 1)) < radii[None] - 1e-6
    nodes = np.vstack([p, target, verts[~inside.any(axis=1)]])
    i, j = np.triu_indices(len(nodes), 1)
    a, ab = nodes[i], nodes[j] - nodes[i]
    length = np.hypot(*ab.T)
    ac = centres[None] - a[:, None]  # (pairs, n, 2)
    t = np.clip(np.einsum("pnd,pd->pn", ac, ab) / np.maximum(length**2, 1e-12)[:, None], 0, 1)
    gap = np.hypot(*(ac - t[..., None] * ab[:, None]).transpose(2, 0, 1))
    clear = np.all(gap >= radii[None] - 1e-6, axis=1)
    W = np.full((len(nodes), len(nodes)), np.inf)
    W[i[clear], j[clear]] = W[j[clear], i[clear]] = np.maximum(length[clear], 1e-9)
    dist, pred = dijkstra(csgraph_from_dense(W, null_value=np.inf), indices=0,
                          return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    path, k = [1], 1
    while k != 0:
        k = pred[k]
        path.append(k)
    return nodes[path[::-1]]


def carrot(path: np.ndarray, p: np.ndarray, lookahead: float) -> np.ndarray:
    """The point ``lookahead`` m along the polyline ``path`` (K, 2) past the point of it nearest
    to ``p`` (2,); its end if that is nearer."""
    seg = np.diff(path, axis=0)
    lengths = np.maximum(np.hypot(*seg.T), 1e-12)
    t = np.clip(np.einsum("kd,kd->k", p - path[:-1], seg) / lengths**2, 0.0, 1.0)
    k0 = int(np.argmin(np.hypot(*(path[:-1] + t[:, None] * seg - p).T)))
    ends = np.cumsum(lengths)
    along = ends[k0] - lengths[k0] * (1 - t[k0]) + lookahead
    k = int(np.searchsorted(ends, along))
    if k >= len(seg):
        return path[-1].copy()
    return path[k] + seg[k] * ((along - (ends[k] - lengths[k])) / lengths[k])


def flee_heading(p: np.ndarray, v: np.ndarray, target: np.ndarray, discs: Discs,
                 speed_max: float, accel_max: float, previous: np.ndarray | None = None
                 ) -> np.ndarray:
    """Unit heading (2,) of the manoeuvre that keeps furthest outside every platform.

    Candidates: :func:`.escape.candidate_paths` over ROUTE_FLEE_LOOK_S in 0.5 s steps, each
    pursuer predicted with its pursuit law against it plus its reach margin (as
    :func:`.enemy_motion.predict_platforms` does, for all candidates at once). Score: the least clearance over the look-ahead
    (in 5 m bins, capped at ROUTE_CLEARANCE_M: more is no safer), then staying within 45 deg
    of the ``previous`` heading (2,) if given (a UAV torn between two ways slows down and is
    caught), then the progress to the target.
    """
    dt = 0.5
    steps = int(np.ceil(ROUTE_FLEE_LOOK_S / dt))
    paths = candidate_paths(p, v, dt, steps, speed_max, accel_max)  # (H, steps, 2)
    worst = np.full(len(paths), np.inf)
    c = np.broadcast_to(discs.centres, (len(paths), *discs.centres.shape)).copy()  # (H, n, 2)
    before = np.broadcast_to(p, (len(paths), 2))
    for k in range(steps):  # the pursuit law (4.2) against each path, as enemy_motion does
        v_e = discs.gains[None, :, None] * (before[:, None] - c)
        speed = np.maximum(np.hypot(v_e[..., 0], v_e[..., 1]), 1e-12)
        c = c + dt * v_e * np.minimum(1.0, discs.chasing[None] / speed)[..., None]
        margin = discs.speeds * min(dt * (k + 1), PURSUIT_MARGIN_TIME_S)
        gap = np.hypot(*(paths[:, k, None] - c).transpose(2, 0, 1)) - discs.radii - margin
        worst = np.minimum(worst, gap.min(axis=1))
        before = paths[:, k]
    heads = paths[:, -1] - p
    heads /= np.maximum(np.hypot(*heads.T), 1e-12)[:, None]
    to_target = (target - p) / max(float(np.hypot(*(target - p))), 1e-12)
    kept = heads @ previous > np.cos(np.pi / 4) if previous is not None else np.zeros(len(heads))
    order = np.lexsort((heads @ to_target, kept,
                        np.floor(np.minimum(worst, ROUTE_CLEARANCE_M) / 5)))
    return heads[order[-1]]


class Route:
    """The goal layer of one mission: call :meth:`goal` every step, :meth:`alarm` when the plan
    found no way to keep out.

    ``kind`` says how the last goal was chosen: ``direct`` (nothing in the way), ``route``
    (a tangent-graph path) or ``flee`` (no path, or after an alarm).
    """

    def __init__(self, target: np.ndarray, speed_max: float, accel_max: float):
        self.target = np.asarray(target, float)
        self.speed_max, self.accel_max = speed_max, accel_max
        self.kind = DIRECT
        self.path: np.ndarray | None = None  # the last route (K, 2) m, None when fleeing
        self._flee_until = -np.inf  # mission time (s) until which the UAV flees
        self._heading = np.zeros(2)  # the last flee heading (unit)
        self._planned = -np.inf  # mission time (s) of the last route search
        self._time = 0.0

    def alarm(self) -> None:
        """The plan just flown had no way to keep out: flee for ROUTE_FLEE_HOLD_S."""
        self._flee_until = self._time + ROUTE_FLEE_HOLD_S

    def goal(self, p: np.ndarray, v: np.ndarray, discs: Discs, t: float) -> np.ndarray:
        """The point (2,) m the MPC steers to at mission time ``t`` s, from ``p``, ``v``."""
        self._time = t
        p = np.asarray(p, float)
        if not len(discs.radii):
            self.kind, self.path = DIRECT, np.vstack([p, self.target])
            return self.target.copy()
        near = np.hypot(*(discs.centres - p).T) < inflated_radii(
            p, self.target, discs, self.speed_max, keep=False)
        if t < self._flee_until or np.any(near & (discs.chasing > 0)):
            return self._flee(p, v, discs)
        if self.kind == FLEE or t >= self._planned + ROUTE_REPLAN_S - 1e-9:
            self._planned, self.path = t, None
            for scale in ROUTE_INFLATION_SCALES:
                radii = inflated_radii(p, self.target, discs, self.speed_max, scale)
                self.path = shortest_route(p, self.target, discs.centres, radii)
                if self.path is not None:
                    break
            self.kind = FLEE if self.path is None else DIRECT if len(self.path) == 2 else ROUTED
        if self.path is None:
            return self._flee(p, v, discs)
        if self.kind == DIRECT:
            return self.target.copy()
        return carrot(self.path, p, ROUTE_LOOKAHEAD_S * self.speed_max)

    def _flee(self, p: np.ndarray, v: np.ndarray, discs: Discs) -> np.ndarray:
        previous = self._heading if self.kind == FLEE and self.path is None else None
        self.kind, self.path = FLEE, None
        self._heading = flee_heading(p, v, self.target, discs, self.speed_max, self.accel_max,
                                     previous)
        return p + ROUTE_LOOKAHEAD_S * self.speed_max * self._heading
