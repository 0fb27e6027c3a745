"""A route above the horizon (the thesis's Sec. 2 "global + local"): where the MPC steers to.

The MPC sees N dt seconds ahead (2-10 s on the random layouts); behind a platform, or between
pursuers closing in, its target cost makes it stall at the boundary nearest the target, where a
pursuer catches a slow UAV. This layer, run every planning step, gives the MPC a goal instead
of the target:

- **Route**: a tangent (visibility) graph around every platform's disc inflated by
  ROUTE_CLEARANCE_M plus what the platform could close in before the UAV is past it
  (:func:`inflated_radii`), each disc circumscribed by a ROUTE_SIDES-gon; its shortest path
  from the UAV to the target (:func:`plan_route`) chooses the side of each platform. The goal
  is the point ROUTE_LOOKAHEAD_S speed_max along that path (a carrot that keeps the UAV moving
  at speed round the corners), or the target itself when the path is the straight line (the
  thesis's behaviour where nothing is in the way). A UAV inside a static platform's inflated
  disc is led straight out of it first; with no path the inflation is scaled down
  (ROUTE_INFLATION_SCALES) before giving up. The graph is searched again every ROUTE_REPLAN_S
  (pursuers move) and after fleeing; in between the carrot moves along the last route.
- **Flee**: an active pursuer is so near that the UAV must turn away now
  (:func:`must_turn_away`), no path exists even around the bare planning discs, or the last
  plan found no way to keep out (:meth:`Route.alarm`, then for ROUTE_FLEE_HOLD_S): the goal is
  far along the manoeuvre of :func:`.escape.candidate_paths` that keeps the UAV furthest
  outside every platform over ROUTE_FLEE_LOOK_S, the pursuers predicted with their pursuit law
  (:func:`flee_heading`); ties go to the heading nearest the target. Pursuers slower than the
  UAV are outrun this way.
- **Dash**: while it would flee, the goal is the target itself if a dash at it gets there
  first, keeping out of every platform (:func:`dash_is_safe`).
- **Lure**: once pursuers chasing the UAV have kept it from coming nearer the target for
  LURE_STALL_S, the goal follows a lure that draws them off (:mod:`.lure`), then lies beyond
  the target on the line through it while a dash certified against every reachable disc is
  flown (kinds ``lure`` and ``dash``). While one is followed, a lure is searched again every
  LURE_REPLAN_S from the pursuers as observed, and the one found replaces it.

The safety itself stays with the MPC's constraints: a goal is only a cost.

The layer's cost (a graph search, or the flee and dash manoeuvres' predictions: up to 2 ms
where the MPC step takes 0.6) need not delay the command: as in real-time iterations
(Diehl et al. 2005, a preparation phase before the state is known and a feedback phase after),
:meth:`Route.prepare` chooses the next step's goal from the state the plan predicts for it,
after the command went out, and :meth:`Route.steer`, when the step comes, keeps that choice
and aims from the step's estimate if it still holds (same platforms, the estimate within
ROUTE_PREPARED_TOLERANCE_M of the prediction, and the same turn-away verdict at the estimate
as at the prediction); otherwise it chooses as if nothing had been prepared.

Units m, s, m/s; positions (2,) ENU.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..assumptions import (
    ROUTE_CLEARANCE_M,
    ROUTE_DASH_CLEARANCE_M,
    ROUTE_FLEE_HOLD_S,
    ROUTE_FLEE_LOOK_S,
    ROUTE_INFLATION_SCALES,
    ROUTE_LOOKAHEAD_S,
    ROUTE_MAX_DISCS,
    ROUTE_PASS_TIME_S,
    ROUTE_PREPARED_TOLERANCE_M,
    ROUTE_REACH_TIME_S,
    ROUTE_REPLAN_S,
    ROUTE_SIDES,
)
from .enemy_motion import predict_platforms
from .escape import candidate_paths
from .lure import Lure, LureSearch

#: How a goal was chosen (:attr:`Route.kind`).
DIRECT, ROUTED, FLEE, DASH, LURE = "direct", "route", "flee", "dash", "lure"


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


def inflated_radii(p: np.ndarray, discs: Discs, speed_max: float, scale: float = 1.0
                   ) -> np.ndarray:
    """Radii (n,) m the route keeps out of, from the UAV at ``p``.

    r + scale (ROUTE_CLEARANCE_M + s min(t + ROUTE_PASS_TIME_S, ROUTE_REACH_TIME_S)), t the
    time the UAV needs at speed_max to reach the disc: what a platform of threat speed s can
    close in before the UAV is past it.
    """
    t = np.maximum(np.hypot(*(discs.centres - p).T) - discs.radii, 0.0) / speed_max
    reach = discs.speeds * np.minimum(t + ROUTE_PASS_TIME_S, ROUTE_REACH_TIME_S)
    return discs.radii + scale * (ROUTE_CLEARANCE_M + reach)


def plan_route(p: np.ndarray, target: np.ndarray, discs: Discs, speed_max: float,
               scale: float = 1.0) -> np.ndarray | None:
    """The route (K, 2) m from ``p`` to ``target`` around the inflated discs, or None.

    A UAV inside the inflated disc of a platform that is not chasing it first leaves it
    straight outwards (the deepest one: the route starts at its exit point), so a UAV that came
    close is led back out rather than along; a disc still holding that start, the UAV (an
    active pursuer's: whether to turn away from it is :func:`must_turn_away`'s call) or the
    target is shrunk to 1 m short of it.
    """
    c = discs.centres
    R = inflated_radii(p, discs, speed_max, scale)
    d = np.hypot(*(c - p).T)
    start = p
    still = (d < R) & (discs.chasing <= 0)
    if np.any(still):
        j = int(np.argmax(np.where(still, R - d, -np.inf)))
        out = (p - c[j]) / d[j] if d[j] > 0 else np.array([1.0, 0.0])
        start = c[j] + (R[j] + 1.0) * out
    R = np.minimum(R, np.minimum(np.hypot(*(c - start).T), np.hypot(*(c - target).T)) - 1.0)
    R = np.where(discs.chasing > 0, np.minimum(R, d - 1.0), R)
    path = shortest_route(start, target, c, R)
    if path is None or start is p:
        return path
    return np.vstack([p, path])


def must_turn_away(p: np.ndarray, v: np.ndarray, discs: Discs, accel_max: float) -> bool:
    """Whether an active pursuer is so near that the UAV must turn away now.

    Closing on a pursuer at v_c (m/s) of speed s, the UAV needs T = (v_c + s) / accel_max to
    turn its closing speed around and loses v_c T / 2 + s T meanwhile; it must turn away when
    its clearance to the pursuer's planning disc is less than that plus ROUTE_CLEARANCE_M.
    """
    gap = p - discs.centres
    d = np.maximum(np.hypot(*gap.T), 1e-9)
    closing = np.maximum(-(gap @ v) / d, 0.0)
    T = (closing + discs.chasing) / accel_max
    lost = closing * T / 2 + discs.chasing * T
    return bool(np.any((discs.chasing > 0) & (d - discs.radii < ROUTE_CLEARANCE_M + lost)))


@functools.lru_cache(maxsize=16)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j), i < j, of every pair of n nodes, read only: np.triu_indices(n, 1).

    Kept per n: a route search asks for them every ROUTE_REPLAN_S with the same few node counts.
    """
    i, j = np.triu_indices(n, 1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def _symmetric_graph(i: np.ndarray, j: np.ndarray, w: np.ndarray, n: int) -> csr_matrix:
    """The (n, n) graph of the edges i < j (int, in np.triu_indices order) of weights w, both ways.

    In canonical CSR form (columns ascending in each row), built by one stable sort: the COO
    constructor's conversion and sort to the same arrays cost half as much again.
    """
    rows, cols = np.concatenate([j, i]), np.concatenate([i, j])  # per row: columns < it, then > it
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return csr_matrix((np.concatenate([w, w])[order], cols[order], indptr), shape=(n, n))


def shortest_route(p: np.ndarray, target: np.ndarray, centres: np.ndarray,
                   radii: np.ndarray, sides: int = ROUTE_SIDES,
                   max_discs: int = ROUTE_MAX_DISCS) -> np.ndarray | None:
    """The shortest polyline (K, 2) m from ``p`` to ``target`` outside the discs in its way.

    None when there is no such polyline.

    The graph (:func:`visibility_route`) is built over the discs the path meets only: first
    those the straight line crosses, then every disc the last path crossed, until a path is
    clear of all of them. Adding a disc only takes paths away, so the first clear path is the
    shortest around all of them, and no path around some of the discs means none around all.
    The graph over n discs costs O(n^3) (200 ms with 100 platforms); this one, the cube of the
    discs in the way, and of at most ``max_discs`` (>= 1) of them: when more have been in the
    way, the graph keeps those nearest ``p`` (least clearance) of all seen so far, and the
    search ends when every disc newly in the way is at least as far as those (the path is then
    clear of every disc nearer than the farthest it kept), or after ``max_discs`` graphs (the
    last path, clear of the discs of its graph only). The far discs count at a later search,
    once nearer (a cost-only route, searched again every ROUTE_REPLAN_S): with more than
    ``max_discs`` discs in the way the path may lead where the full search finds none.
    """
    if max_discs < 1:
        raise ValueError(f"max_discs: expected at least 1, got {max_discs}")
    clearance = np.hypot(*(centres - p).T) - radii
    seen = _blocked(p[None], target[None], centres, radii)[0]
    met = _nearest(seen, clearance, max_discs)
    for _ in range(max_discs):
        path = visibility_route(p, target, centres[met], radii[met], sides)
        if path is None:
            return None
        crossed = _blocked(path[:-1], path[1:], centres, radii).any(axis=0) & ~seen
        if not crossed.any():
            return path
        seen = seen | crossed
        kept = _nearest(seen, clearance, max_discs)
        if np.array_equal(kept, met):  # every disc newly in the way is farther than those kept
            return path
        met = kept
    return path


def _nearest(chosen: np.ndarray, clearance: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` entries of the mask ``chosen`` (n,) of least ``clearance`` (n,) m: a mask."""
    if chosen.sum() <= count:
        return chosen
    index = np.flatnonzero(chosen)
    keep = np.zeros_like(chosen)
    keep[index[np.argsort(clearance[index], kind="stable")[:count]]] = True
    return keep


def visibility_route(p: np.ndarray, target: np.ndarray, centres: np.ndarray,
                     radii: np.ndarray, sides: int = ROUTE_SIDES) -> np.ndarray | None:
    """The shortest polyline (K, 2) m from ``p`` to ``target`` in the discs' visibility graph.

    Nodes are the vertices of a ``sides``-gon circumscribing each disc (centres (n, 2), radii
    (n,) m) that lie outside every other disc; two nodes are joined when the segment between
    them stays outside every disc. The polyline starts at ``p`` and ends at ``target``; None
    when the graph joins them by no path.
    """
    ang = 2 * np.pi * np.arange(sides) / sides
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    outer = radii / np.cos(np.pi / sides) + 1e-3
    verts = (centres[:, None, :] + outer[:, None, None] * ring[None]).reshape(-1, 2)
    inside = np.hypot(*(verts[:, None] - centres[None]).transpose(2, 0, 1)) < radii[None] - 1e-6
    nodes = np.vstack([p, target, verts[~inside.any(axis=1)]])
    i, j = _pairs(len(nodes))
    clear = ~_blocked(nodes[i], nodes[j], centres, radii).any(axis=1)
    length = np.hypot(*(nodes[j] - nodes[i]).T)
    i, j, w = i[clear], j[clear], np.maximum(length[clear], 1e-9)
    dist, pred = dijkstra(_symmetric_graph(i, j, w, len(nodes)), indices=0,
                          return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    path, k = [1], 1
    while k != 0:
        k = pred[k]
        path.append(k)
    return nodes[path[::-1]]


def _blocked(a: np.ndarray, b: np.ndarray, centres: np.ndarray,
             radii: np.ndarray) -> np.ndarray:
    """(m, n) bool: whether segment a_k b_k (a, b (m, 2) m) passes inside disc n."""
    ab = b - a
    length2 = np.maximum(np.hypot(ab[:, 0], ab[:, 1]) ** 2, 1e-12)
    acx, acy = centres[None, :, 0] - a[:, None, 0], centres[None, :, 1] - a[:, None, 1]
    abx, aby = ab[:, None, 0], ab[:, None, 1]  # (m, 1) against (m, n)
    t = np.clip((acx * abx + acy * aby) / length2[:, None], 0, 1)
    return np.hypot(acx - t * abx, acy - t * aby) < radii[None] - 1e-6


def carrot(path: np.ndarray, p: np.ndarray, lookahead: float) -> np.ndarray:
    """The point ``lookahead`` m along the polyline ``path`` (K, 2) past ``p``'s foot on it.

    The foot is the point of the polyline nearest to ``p`` (2,); the end if that is nearer.
    """
    seg = path[1:] - path[:-1]
    lengths = np.maximum(np.hypot(seg[:, 0], seg[:, 1]), 1e-12)
    t = np.minimum(np.maximum(np.einsum("kd,kd->k", p - path[:-1], seg) / lengths**2, 0.0), 1.0)
    foot = path[:-1] + t[:, None] * seg - p  # from p to its foot on each segment
    k0 = int(np.argmin(np.hypot(foot[:, 0], foot[:, 1])))
    ends = np.cumsum(lengths)
    along = ends[k0] - lengths[k0] * (1 - t[k0]) + lookahead
    k = int(np.searchsorted(ends, along))
    if k >= len(seg):
        return path[-1].copy()
    return path[k] + seg[k] * ((along - (ends[k] - lengths[k])) / lengths[k])


#: Sample time (s) and steps of the manoeuvres :func:`flee_heading` compares ...
FLEE_DT = 0.5
FLEE_STEPS = int(np.ceil(ROUTE_FLEE_LOOK_S / FLEE_DT))
#: ... the one dash at the target, finer (s): 12 m apart at 60 m/s, so a dash skimming past a
#: platform is not judged by where its samples happen to fall.
DASH_DT = 0.2


def least_clearance(p: np.ndarray, paths: np.ndarray, discs: Discs,
                    dt: float = FLEE_DT) -> np.ndarray:
    """Least clearance (H,) m of each UAV path to the platforms' planning discs.

    Paths (H, K, 2) are positions every ``dt`` s from ``p``; each pursuer is predicted with its
    pursuit law (4.2) against each path plus its reach margin
    (:func:`.enemy_motion.predict_platforms`, all paths at once).
    """
    starts = np.concatenate([np.broadcast_to(p, (len(paths), 1, 2)), paths[:, :-1]], axis=1)
    centres, margins = predict_platforms(discs.centres, discs.chasing, discs.speeds, discs.gains,
                                         starts, dt)  # (H, n, K, 2), (n, K)
    gap = np.hypot(*np.moveaxis(paths[:, None] - centres, -1, 0)) - discs.radii[:, None] - margins
    return gap.min(axis=(1, 2), initial=np.inf)


def dash_is_safe(p: np.ndarray, v: np.ndarray, target: np.ndarray, discs: Discs,
                 speed_max: float, accel_max: float, clearance: float = ROUTE_DASH_CLEARANCE_M
                 ) -> bool:
    """Whether a full-acceleration dash at the target keeps out of every platform.

    It must keep ``clearance`` m outside every planning disc until it gets there (within
    ROUTE_FLEE_LOOK_S), pursuers predicted (:func:`least_clearance`).
    """
    to_target = target - p
    dist = float(np.hypot(*to_target))
    if dist > speed_max * ROUTE_FLEE_LOOK_S:
        return False
    steps = int(np.ceil(ROUTE_FLEE_LOOK_S / DASH_DT))
    path = candidate_paths(p, v, DASH_DT, steps, speed_max, accel_max,
                           directions=(to_target / max(dist, 1e-12))[None])
    arrive = int(np.argmin(np.hypot(*(path[0] - target).T))) + 1
    return bool(least_clearance(p, path[:, :arrive], discs, dt=DASH_DT)[0] >= clearance)


def flee_heading(p: np.ndarray, v: np.ndarray, target: np.ndarray, discs: Discs,
                 speed_max: float, accel_max: float, previous: np.ndarray | None = None
                 ) -> np.ndarray:
    """Unit heading (2,) of the manoeuvre that keeps furthest outside every platform.

    Candidates: :func:`.escape.candidate_paths` over ROUTE_FLEE_LOOK_S in FLEE_DT steps, scored
    by :func:`least_clearance`: the least clearance over the look-ahead
    (in 5 m bins, capped at ROUTE_CLEARANCE_M: more is no safer), then staying within 45 deg
    of the ``previous`` heading (2,) if given (a UAV torn between two ways slows down and is
    caught), then the progress to the target.
    """
    paths = candidate_paths(p, v, FLEE_DT, FLEE_STEPS, speed_max, accel_max)  # (H, steps, 2)
    worst = least_clearance(p, paths, discs)
    heads = paths[:, -1] - p
    heads /= np.maximum(np.hypot(*heads.T), 1e-12)[:, None]
    to_target = (target - p) / max(float(np.hypot(*(target - p))), 1e-12)
    kept = heads @ previous > np.cos(np.pi / 4) if previous is not None else np.zeros(len(heads))
    order = np.lexsort((heads @ to_target, kept,
                        np.floor(np.minimum(worst, ROUTE_CLEARANCE_M) / 5)))
    return heads[order[-1]]


@dataclass(frozen=True)
class _Prepared:
    """A choice :meth:`Route.prepare` made for a step (route, flee heading, dash or target).

    For the step at ``t`` s, from ``p`` (2,) m, against the platforms ``ids``; ``turn``: whether
    an active pursuer made the UAV turn away there (:func:`must_turn_away`); ``before`` is the
    route as it was (what :meth:`Route.steer` goes back to).
    """

    t: float
    p: np.ndarray
    ids: tuple[str, ...]
    turn: bool
    before: "Route"


class Route:
    """The goal layer of one mission.

    Call :meth:`goal` (or :meth:`steer`, after a :meth:`prepare`) every step, :meth:`alarm`
    when the plan found no way to keep out.

    ``kind`` says how the last goal was chosen: ``direct`` (nothing in the way), ``route``
    (a tangent-graph path), ``flee`` (pursuers too near, no path, or after an alarm) or
    ``dash`` (pursuers near, but the target is reached first).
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
        self._prepared: _Prepared | None = None
        self._lure = LureSearch(self.target, speed_max, accel_max)

    def prepare(self, p: np.ndarray, v: np.ndarray, discs: Discs, t: float,
                ids: tuple[str, ...]) -> None:
        """The preparation phase: :meth:`goal` of the step at ``t`` s, kept for :meth:`steer`.

        From the step's predicted position ``p`` (2,) m and velocity ``v`` (2,) m/s and the
        platforms known now (``discs``, their ``ids``); it replaces an earlier preparation not
        yet used.
        """
        if self._prepared is not None:
            self._restore(self._prepared)
        before = copy.copy(self)
        before._lure = copy.copy(self._lure)  # the lure's memory too, as it was
        p, v = np.array(p, float), np.asarray(v, float)
        turn = must_turn_away(p, v, discs, self.accel_max)
        self.goal(p, v, discs, t, turn)
        self._prepared = _Prepared(t, p, tuple(ids), turn, before)

    def steer(self, p: np.ndarray, v: np.ndarray, discs: Discs, t: float,
              ids: tuple[str, ...]) -> np.ndarray:
        """The feedback phase: :meth:`goal` of the step at ``t`` s, the prepared one if it holds.

        The prepared choice (the route, the flee heading, the dash or the target) is kept and
        its goal taken from ``p``: the carrot on the prepared route, or the flee heading's point,
        ahead of the step's own estimate.

        It holds when it was prepared for ``t``, against the same platforms ``ids``, from a
        position within ROUTE_PREPARED_TOLERANCE_M of ``p``, and an active pursuer makes the UAV
        turn away at ``p``, ``v``, ``discs`` (:func:`must_turn_away`) if and only if one did
        where it was prepared: the turn-away is decided on the step's own estimate. Otherwise
        the route goes back to how it was before :meth:`prepare` and chooses anew, but for a
        lure search due (:mod:`.lure`, 5-40 ms): that waits for the next preparation, here as
        in a step nothing was prepared for.
        """
        ready, self._prepared = self._prepared, None
        turn = None  # must_turn_away at p, v, once asked
        if ready is not None:
            p, v = np.asarray(p, float), np.asarray(v, float)
            if (ready.t == t and ready.ids == tuple(ids)
                    and np.hypot(*(p - ready.p)) <= ROUTE_PREPARED_TOLERANCE_M):
                turn = must_turn_away(p, v, discs, self.accel_max)
                if turn == ready.turn:
                    return self._aim(p)
            self._restore(ready)
        self._lure.defer = True  # a lure search waits for the next preparation
        try:
            return self.goal(p, v, discs, t, turn)
        finally:
            self._lure.defer = False

    def _restore(self, prepared: _Prepared) -> None:
        """Back to the route as it was before ``prepared`` was made, nothing prepared."""
        self.__dict__.update(prepared.before.__dict__)
        self._prepared = None

    def alarm(self) -> None:
        """The plan just flown had no way to keep out: flee for ROUTE_FLEE_HOLD_S."""
        self._flee_until = self._time + ROUTE_FLEE_HOLD_S
        self._lure.stop()

    def goal(self, p: np.ndarray, v: np.ndarray, discs: Discs, t: float,
             turn: bool | None = None) -> np.ndarray:
        """The point (2,) m the MPC steers to at mission time ``t`` s, from ``p``, ``v``.

        ``turn``: :func:`must_turn_away` at ``p``, ``v``, ``discs`` when the caller has asked
        it already (None: asked here).
        """
        self._time = t
        p = np.asarray(p, float)
        if not len(discs.radii):
            self.kind, self.path = DIRECT, np.vstack([p, self.target])
            return self.target.copy()
        v = np.asarray(v, float)
        if self._lure.dashing(t):
            return self._through(p)
        stalled = self._lure.stalled(p, t)
        fleeing = t < self._flee_until or (
            must_turn_away(p, v, discs, self.accel_max) if turn is None else turn)
        if fleeing:
            dashing = self.kind == DASH  # once on its way, a dash goes on while it keeps out
            if dash_is_safe(p, v, self.target, discs, self.speed_max, self.accel_max,
                            0.0 if dashing else ROUTE_DASH_CLEARANCE_M):
                self.kind, self.path = DASH, np.vstack([p, self.target])
                return self.target.copy()
        if np.any(discs.chasing > 0) and (self.kind == LURE or stalled):
            lure = self._lure.find(p, v, discs, t)  # draw the pursuers off (planners/lure.py)
            if lure is not None:
                return self._lured(p, v, discs, t, lure)
        if fleeing:
            return self._flee(p, v, discs)
        if self.kind in (FLEE, DASH) or t >= self._planned + ROUTE_REPLAN_S - 1e-9:
            self._planned, self.path = t, None
            for scale in ROUTE_INFLATION_SCALES:
                self.path = plan_route(p, self.target, discs, self.speed_max, scale)
                if self.path is not None:
                    break
            self.kind = FLEE if self.path is None else DIRECT if len(self.path) == 2 else ROUTED
        if self.path is None:
            return self._flee(p, v, discs)
        return self._aim(p)

    def dash_heading(self, p: np.ndarray) -> np.ndarray | None:
        """The heading (2,) of the certified dash through the target now flown, from ``p``.

        Straight at the target from ``p`` (2,) m while it lies ahead along the dash as taken;
        None when no such dash is flown (:mod:`.lure`) or the target is behind.
        """
        if self.kind != DASH or not self._lure.dash:
            return None
        to = self.target - np.asarray(p, float)
        if float(to @ self._lure.line) <= 0.0:
            return None
        return to / max(float(np.hypot(*to)), 1e-9)

    def _lured(self, p: np.ndarray, v: np.ndarray, discs: Discs, t: float, lure: Lure
               ) -> np.ndarray:
        """The goal of the lure found (:mod:`.lure`): its heading now, or the target to dash."""
        if self._lure.start(p, v, discs, t):
            return self._through(p)
        self.kind, self.path = LURE, None
        self._heading = lure.heading(t - self._lure.found)
        return self._aim(p)

    def _through(self, p: np.ndarray) -> np.ndarray:
        """The goal (2,) m of a certified dash from ``p``: beyond the target, on the line.

        ROUTE_LOOKAHEAD_S speed_max beyond it, so the MPC flies through the target at speed,
        as the dash was certified, rather than braking to stop on it.
        """
        to = self.target - p
        beyond = self.target + ROUTE_LOOKAHEAD_S * self.speed_max * to / max(
            float(np.hypot(*to)), 1e-9)
        self.kind, self.path = DASH, np.vstack([p, self.target, beyond])
        return beyond

    def _aim(self, p: np.ndarray) -> np.ndarray:
        """The goal (2,) m of the choice made (:attr:`kind`), seen from ``p`` (2,) m.

        The target, the carrot on the route, or the point ahead along the flee heading.
        """
        if self.kind in (FLEE, LURE):
            return p + ROUTE_LOOKAHEAD_S * self.speed_max * self._heading
        if self.kind == DASH and self._lure.dash:
            return self._through(p)
        if self.kind in (DIRECT, DASH):
            return self.target.copy()
        assert self.path is not None  # ROUTED: a route was found
        return carrot(self.path, p, ROUTE_LOOKAHEAD_S * self.speed_max)

    def _flee(self, p: np.ndarray, v: np.ndarray, discs: Discs) -> np.ndarray:
        previous = self._heading if self.kind == FLEE and self.path is None else None
        self.kind, self.path = FLEE, None
        self._heading = flee_heading(p, v, self.target, discs, self.speed_max, self.accel_max,
                                     previous)
        return self._aim(p)
