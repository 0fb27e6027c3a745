"""Separation from the other UAVs of a fleet: their plans as moving discs, one row per step.

Every planner of a fleet is told the other UAVs' latest plans (:class:`NeighbourPlan`). At its
own prediction step k (time t + k dt) the other UAV j is expected at c_jk, its plan
interpolated to that time (held at its last velocity past the plan's end), and may be anywhere
within a tube rho_jk of it: its reach since the plan's committed first step,
sqrt(2) a_max s^2 capped at 2 v_max s (what a UAV with those limits can do differently from the
plan after s seconds), itself capped at ``FLEET_PLAN_TUBE_M`` while the plan is fresh
(``FLEET_FRESH_STEPS``). A late plan (a planner that restarted, fell back or went quiet) keeps
its full reach, so the margin grows with its age. The disc of radius

    r_jk = separation_m + rho_jk + own deviation + estimation error (+ yield margin)

is kept out by the tangent half-plane at the own reference path (the previous plan shifted):
n_jk . p_k >= n_jk . c_jk + r_jk, n_jk the unit vector from c_jk to the reference point, a
convex inner approximation of the outside of the disc, as the along-plan enemy rows are. The
rows are hard: a plan that keeps them keeps separation_m at every sample. The plan must also
end where it can still stop closing on each disc (**braking rows** at its last step N): with
g_N = n . (p_N - c_N) - r_N its gap and w = n . (v_N - c'_N) its speed away from the disc
(c'_N the disc's velocity), braking at a_b = REACH_FRACTION accel_max along n must open it
before the gap is gone, g_N >= max(-w, 0)^2 / (2 a_b): convex in w, kept by its tangents at
the closing speeds v* = -a_b T (BRAKE_TIMES_S), g_N >= (v* / a_b) w - v*^2 / (2 a_b), rows
linear in the plan. Without them a plan of a short horizon ends on a disc's edge flying at it,
and the next steps' rows ask more than the UAV can brake. No row asks more than
the UAV can reach along its normal (REACH_FRACTION of its limits): a UAV found inside a disc (a
conflict the plans did not foresee, a planner that restarted) opens the distance as fast as that
allows, and the rows alone never make its problem infeasible.

Priority rule: the UAVs are ranked by their order in the scenario's ``uavs``. Every UAV keeps
its rows from every other one; a UAV widens the discs of the UAVs ranked before it by up to
``FLEET_YIELD_MARGIN_M`` (0 at the next sample, growing over the horizon), so that where two
plans conflict the later one gives way first. A UAV whose problem had no solution with every
disc (it flew its fallback, the tail of its last plan) keeps, until it solves again, only the
discs of the UAVs ranked before it: the later ones, which still keep their discs of it, yield.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...assumptions import FLEET_FRESH_STEPS, FLEET_PLAN_TUBE_M, FLEET_YIELD_MARGIN_M
from ...model import NU, NX, POS, VEL
from ..screening import SCREEN_MARGIN_M, reach_distances
from ..step import RowBlock, StepData


@dataclass(frozen=True)
class NeighbourPlan:
    """Another UAV's latest plan as a planner of the fleet is told it.

    Attributes
    ----------
    id : the UAV's name.
    t : mission time of ``path[0]`` (s): the step at which it planned.
    dt : its sample period (s).
    path : (M + 1, 2) m, its position at t (its estimate) and the planned p_1..p_M.
    speed_max, accel_max : its limits (m/s, m/s^2 per axis): its reach.
    ahead : whether it ranks before this UAV (its disc is widened: this UAV yields).
    remaining : L_j (m), how far it has still to fly from ``path[0]`` to its target along its
        plan and route (:func:`..pacing.own_remaining`), if it tells it; None: not told.
    until : mission time (s) from which it has arrived and left the mission (:meth:`arrival`):
        its disc ends there. inf: it has not.
    """

    id: str
    t: float
    dt: float
    path: np.ndarray
    speed_max: float
    accel_max: float
    ahead: bool = False
    remaining: float | None = None
    until: float = math.inf

    def positions(self, times: np.ndarray) -> np.ndarray:
        """Where the plan has the UAV at ``times`` (K,) s: (K, 2) m, linear between samples.

        Before ``t`` the first point; past the end the last point moved on at the last
        segment's velocity (:meth:`PlanStack.positions`).
        """
        return PlanStack.of([self]).positions(times)[0]

    def tube(self, times: np.ndarray, now: float) -> np.ndarray:
        """How far (K,) m the UAV may be from :meth:`positions` at ``times`` (K,) s.

        Its reach since its plan's first step, capped at FLEET_PLAN_TUBE_M while the plan is
        at most FLEET_FRESH_STEPS periods old at ``now`` (:meth:`PlanStack.tube`).
        """
        return PlanStack.of([self]).tube(times, now)[0]

    def arrival(self, target: np.ndarray, radius: float, now: float) -> float:
        """When (s) the plan has the UAV surely inside the disc ``target`` (2,) m, ``radius`` m.

        The time of the first plan sample deeper inside than its tube (:meth:`tube` at
        ``now``): a UAV there has arrived and leaves the mission whatever it does within the
        tube. inf if no sample is (:meth:`PlanStack.arrival`).
        """
        return float(PlanStack.of([self]).arrival(np.asarray(target, float)[None],
                                                  np.array([radius], float), now)[0])

    def ranked(self, ahead: bool, until: float) -> NeighbourPlan:
        """The plan with ``ahead`` and ``until`` set (as a planner of the fleet ranks it).

        As usable as this one (:attr:`usable` does not depend on them: checked once per plan).
        """
        plan = NeighbourPlan(self.id, self.t, self.dt, self.path, self.speed_max,
                             self.accel_max, ahead, self.remaining, until)
        if "usable" in self.__dict__:
            plan.__dict__["usable"] = self.__dict__["usable"]
        return plan

    @cached_property
    def usable(self) -> bool:
        """Finite times, limits, remaining and a finite (M + 1, 2) path: else it is ignored.

        Checked once per plan (it is frozen): the pilot, every row build and the escapes ask.
        """
        p = np.asarray(self.path, float)
        limits = (self.t, self.dt, self.speed_max, self.accel_max,
                  0.0 if self.remaining is None else self.remaining)
        return (p.ndim == 2 and p.shape[1:] == (2,) and len(p) >= 1
                and bool(np.all(np.isfinite(p)))
                and all(math.isfinite(v) for v in limits)
                and self.dt > 0 and self.speed_max >= 0 and self.accel_max >= 0
                and (self.remaining is None or self.remaining >= 0))


class PlanStack:
    """The plans of nJ other UAVs stacked, to ask them all at once (one array operation each).

    Attributes
    ----------
    t, dt, speed_max, accel_max, until : (nJ,) as in :class:`NeighbourPlan`.
    ahead : (nJ,) bool, as in :class:`NeighbourPlan`.
    path : (nJ, M, 2) m, every plan's path padded with its last point to the longest one's M
        (at least 2).
    length : (nJ,) int, each plan's own number of points.
    """

    def __init__(self, plans: Sequence[NeighbourPlan]):
        paths = [np.asarray(n.path, float) for n in plans]
        self.length = np.array([len(q) for q in paths], int)
        M = max(int(self.length.max(initial=0)), 2)
        if len(paths) and (self.length == M).all():
            self.path = np.array(paths)
        else:
            self.path = np.empty((len(paths), M, 2))
            for j, q in enumerate(paths):
                self.path[j, :len(q)] = q
                self.path[j, len(q):] = q[-1]
        columns = [(n.t, n.dt, n.speed_max, n.accel_max, n.until) for n in plans]
        (self.t, self.dt, self.speed_max, self.accel_max,
         self.until) = np.array(columns, float).reshape(-1, 5).T
        self.ahead = np.array([n.ahead for n in plans], bool)
        self._index()

    def _index(self) -> None:
        """The index arrays of :meth:`positions`: points, segments, first rows, last segments."""
        nJ, M = self.path.shape[:2]
        self._points = self.path.reshape(-1, 2)
        segments = np.zeros_like(self.path)
        np.subtract(self.path[:, 1:], self.path[:, :-1], out=segments[:, :-1])
        self._segments = segments.reshape(-1, 2)
        self._first = (M * np.arange(nJ))[:, None]
        self._last = np.maximum(self.length - 2, 0)[:, None]

    @classmethod
    def of(cls, plans: Sequence[NeighbourPlan]) -> PlanStack:
        """The stack of ``plans`` (usable ones: :attr:`NeighbourPlan.usable`)."""
        return cls(plans)

    def __len__(self) -> int:
        return len(self.t)

    def ranked(self, ahead: np.ndarray, until: np.ndarray) -> PlanStack:
        """The stack with ``ahead`` (nJ,) bool and ``until`` (nJ,) s set, sharing its paths.

        As :meth:`NeighbourPlan.ranked` sets them plan by plan.
        """
        stack = copy.copy(self)
        stack.ahead, stack.until = np.asarray(ahead, bool), np.asarray(until, float)
        return stack

    def subset(self, keep: np.ndarray) -> PlanStack:
        """The stack of the plans ``keep`` (nJ,) bool selects, in their order.

        What :meth:`of` those plans gives (padded to this stack's M: every answer the same).
        """
        stack = copy.copy(self)
        for name in ("t", "dt", "speed_max", "accel_max", "until", "ahead", "length", "path"):
            setattr(stack, name, getattr(self, name)[keep])
        stack._index()
        return stack

    def positions(self, times: np.ndarray) -> np.ndarray:
        """Where the plans have their UAVs at ``times`` (K,) s: (nJ, K, 2) m.

        Linear between samples; before a plan's ``t`` its first point; past its end its last
        point moved on at its last segment's velocity (a single point: held).
        """
        s = (np.asarray(times, float)[None] - self.t[:, None]) / self.dt[:, None]
        i = np.minimum(np.maximum(np.floor(s), 0.0), self._last).astype(int)
        f = np.maximum(s - i, 0.0)[..., None]  # past the end: > 1, the last segment extended
        at = self._first + i
        return self._points[at] + f * self._segments[at]

    def tube(self, times: np.ndarray, now: float) -> np.ndarray:
        """How far (nJ, K) m each UAV may be from :meth:`positions` at ``times`` s.

        ``times`` (K,) the same for every plan, or (nJ, K) each plan's own. Its reach since its
        plan's first step, sqrt(2) a_max s^2 capped at 2 v_max s, capped at FLEET_PLAN_TUBE_M
        while the plan is at most FLEET_FRESH_STEPS periods old at ``now``.
        """
        times = np.asarray(times, float)
        s = np.maximum((times if times.ndim == 2 else times[None])
                       - self.t[:, None] - self.dt[:, None], 0.0)
        reach = np.minimum((math.sqrt(2.0) * self.accel_max)[:, None] * s ** 2,
                           (2.0 * self.speed_max)[:, None] * s)
        fresh = now - self.t <= FLEET_FRESH_STEPS * self.dt + 1e-9
        return np.where(fresh[:, None], np.minimum(reach, FLEET_PLAN_TUBE_M), reach)

    def arrival(self, targets: np.ndarray, radii: np.ndarray, now: float) -> np.ndarray:
        """When (nJ,) s each plan has its UAV surely inside its target's disc.

        ``targets`` (nJ, 2) m the discs' centres, ``radii`` (nJ,) m: the time of each plan's
        first sample deeper inside than its tube (:meth:`tube` at ``now``); inf where none is.
        """
        off = self.path - targets[:, None]
        depth = radii[:, None] - np.hypot(off[..., 0], off[..., 1])
        if not (depth > 0.0).any():  # the tube is >= 0: no sample inside the disc, none deeper
            return np.full(len(self), math.inf)
        k = np.arange(self.path.shape[1])
        times = self.t[:, None] + self.dt[:, None] * k[None]  # (nJ, M)
        inside = (depth > self.tube(times, now)) & (k[None] < self.length[:, None])
        first = inside.argmax(axis=1)
        return np.where(inside.any(axis=1), times[np.arange(len(self)), first], math.inf)


@dataclass(frozen=True)
class _Discs:
    """The neighbours' discs at one step's prediction steps, for nJ neighbours and N steps.

    centres (nJ, N, 2) m; radii (nJ, N) m; own (nJ, N, 2) m, p_0 from each centre, and aim
    (nJ, N, 2) its unit vector ((1, 0) where p_0 is on the centre): the normal where the
    reference point is on the centre; reach (N,) m, D_k (:func:`..screening.reach_distances`);
    flying (nJ, N), whether the neighbour has not yet arrived; drift (nJ, 2) m/s, each disc's
    velocity at the last step (its plan's, held past its end).
    """

    centres: np.ndarray
    radii: np.ndarray
    own: np.ndarray
    aim: np.ndarray
    reach: np.ndarray
    flying: np.ndarray
    drift: np.ndarray


#: The part of the acceleration and speed limits a UAV inside a disc is asked to open the
#: distance with (the rest keeps the problem feasible with the other rows).
REACH_FRACTION = 0.8

#: The closing speeds v* (m/s, as multiples of REACH_FRACTION accel_max: the seconds it takes
#: to brake from them) at which the braking rows touch the stopping distance (convex in the
#: closing speed, so its tangents there bound it from below within (dv)^2 / (8 a) m).
BRAKE_TIMES_S = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0)


class SeparationRows:
    """The separation rows of one planner (module docstring): hard, none outside a fleet.

    A row builder of :data:`..pipeline.ROW_BUILDERS`. A fleet sets, before each step,
    :attr:`separation_m` (m; None: no rows), :attr:`neighbours` (the other UAVs' latest plans),
    :attr:`now` (the step's mission time, s) and :attr:`yielding` (keep only the discs of the
    UAVs ranked before this one: the priority rule's second half, after a step whose problem
    had no solution). The own disturbance's open-loop displacement, sqrt(2)/2 w (k dt)^2
    capped at FLEET_PLAN_TUBE_M, w the planner's disturbance bound, widens the discs.
    """

    name = "separation"

    def __init__(self, planner):
        self.planner = planner
        self.separation_m: float | None = None
        self._neighbours: list[NeighbourPlan] = []
        self._stacks: dict[bool, PlanStack] = {}
        self.now = 0.0
        self.yielding = False
        # the velocity rows of the predictions, (N, 2, .) each, as Se_pos/Te_pos/We_pos are
        pr = planner.pred
        self.Se_vel, self.Te_vel, self.We_vel = (M.reshape(pr.N, NX, -1)[:, VEL, :]
                                                 for M in (pr.Se, pr.Te, pr.We))
        # the discs of the last step built (:meth:`_discs`), kept for its later builds
        self._last: tuple[StepData, _Discs] | None = None

    @property
    def neighbours(self) -> list[NeighbourPlan]:
        """The other UAVs' latest plans (set before each step)."""
        return self._neighbours

    @neighbours.setter
    def neighbours(self, plans: list[NeighbourPlan]) -> None:
        self.tell(plans)

    def tell(self, plans: list[NeighbourPlan], stack: PlanStack | None = None) -> None:
        """Set :attr:`neighbours` to ``plans``, with their stack if made already.

        ``stack``: :meth:`plans` of them (every one of them usable, in their order), or None.
        """
        self._neighbours, self._stacks = plans, {} if stack is None else {False: stack}

    def plans(self, ahead_only: bool = False) -> PlanStack:
        """The usable plans of :attr:`neighbours` stacked (``ahead_only``: those ranked before).

        Made once per set of neighbours: the step's row builds and escape checks share it.
        """
        if False not in self._stacks:
            self._stacks[False] = PlanStack.of([n for n in self._neighbours if n.usable])
        if ahead_only and True not in self._stacks:
            every = self._stacks[False]
            self._stacks[True] = every.subset(every.ahead)
        return self._stacks[ahead_only]

    def radii(self, neighbours: PlanStack, times: np.ndarray,
              covariance: np.ndarray | None) -> np.ndarray:
        """The disc radii (nJ, N) m of ``neighbours`` at the planner's steps ``times`` (N,)."""
        assert self.separation_m is not None
        p = self.planner
        k_dt = times - self.now
        own = np.minimum(0.5 * math.sqrt(2.0) * p.setup.disturbance_bound * k_dt ** 2,
                         FLEET_PLAN_TUBE_M)
        # the estimation error, own and (as large, the same sensors) the other UAV's
        ranges = p.rows["ranges"]
        est = 2.0 * ranges.estimation_bound(covariance, ranges.Tcov_pos)
        # the yield margin grows from 0 at step 1 to its full width at the last step: a margin
        # on the next sample itself would refuse states that keep separation_m
        ramp = (np.arange(len(times)) / max(len(times) - 1, 1)) * FLEET_YIELD_MARGIN_M
        return (self.separation_m + neighbours.tube(times, self.now) + own[None] + est
                + np.where(neighbours.ahead[:, None], ramp[None], 0.0))

    def _reach_along(self, n: np.ndarray, v0: np.ndarray, k: np.ndarray) -> np.ndarray:
        """How far (m,) m the UAV can move along each unit n (m, 2) by step k (m,) from v0 (2,).

        Accelerating at REACH_FRACTION of accel_max along n up to REACH_FRACTION of speed_max.
        """
        s = self.planner.setup
        vn = n @ v0
        j = np.arange(1, int(k.max(initial=0)) + 1)
        speed = np.minimum(vn[:, None] + REACH_FRACTION * s.accel_max * s.dt * j[None],
                           REACH_FRACTION * s.speed_max)
        travelled = np.cumsum(s.dt * speed, axis=1)
        return travelled[np.arange(len(k)), k - 1] if len(k) else np.zeros(0)

    def _brake_rows(self, step: StepData, discs: _Discs, normal: np.ndarray, gap: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The braking rows (module docstring) of the discs at the last step: A, bound, W rows.

        ``normal`` (nJ, N, 2) the rows' normals, ``gap`` (nJ, N) m how far p_0 is beyond each
        half-plane's edge. Rows ``A v >= bound`` (as the position rows before their sign),
        with the disturbance's rows (m, 2N) for the tightening. Only the discs the UAV can
        reach by step N; never more than accelerating along n at REACH_FRACTION of its limits
        gives (a UAV already too close brakes as hard as that allows: the rows stay feasible).
        """
        p, s = self.planner, self.planner.setup
        N, x = s.horizon, step.x
        a_b = REACH_FRACTION * s.accel_max
        near = (gap[:, -1] - discs.reach[-1] - 0.5 * (2.0 * s.speed_max) ** 2 / a_b
                < SCREEN_MARGIN_M) & discs.flying[:, -1]
        n = normal[near, -1]  # (m, 2)
        if not len(n):
            z = np.zeros((0, NU * N))
            return z, np.zeros(0), np.zeros((0, p.We_pos.shape[-1]))
        beta = -np.asarray(BRAKE_TIMES_S)  # v* / a_b (s), one row per closing speed v*
        nb = np.repeat(n, len(beta), axis=0)
        bb = np.tile(beta, len(n))
        c, r = discs.centres[near, -1], discs.radii[near, -1]
        drift = np.einsum("md,md->m", n, discs.drift[near])
        # g - beta w >= -a_b beta^2 / 2, in p_N and v_N: n.p_N - beta n.v_N >= bound
        bound = (np.repeat(np.einsum("md,md->m", n, c) + r, len(beta))
                 - bb * np.repeat(drift, len(beta)) - 0.5 * a_b * bb ** 2)
        A = (np.einsum("md,dv->mv", nb, p.Se_pos[N - 1])
             - bb[:, None] * np.einsum("md,dv->mv", nb, self.Se_vel[N - 1]))
        free = (np.einsum("md,dv,v->m", nb, p.Te_pos[N - 1], step.e0)
                - bb * np.einsum("md,dv,v->m", nb, self.Te_vel[N - 1], step.e0)
                + nb @ p.x_ref[:2])
        W = (np.einsum("md,dw->mw", nb, p.We_pos[N - 1])
             - bb[:, None] * np.einsum("md,dw->mw", nb, self.We_vel[N - 1]))
        # the cap: accelerating along n at a_b up to REACH_FRACTION speed_max for N steps
        vn = nb @ x[VEL]
        speed = np.minimum(vn + a_b * s.dt * N, REACH_FRACTION * s.speed_max)
        travelled = self._reach_along(nb, x[VEL], np.full(len(nb), N))
        bound = np.minimum(bound, nb @ x[POS] + travelled - bb * speed - 1.0)
        return A, bound - free, W

    def _discs(self, step: StepData) -> _Discs | None:
        """The discs of ``step`` (None: no rows), made at its first build and kept for the others.

        Nothing of them depends on the reference path, which the step's later builds (its
        re-linearisations, the escape stage's) change: they are the same numbers for every one.
        """
        if self._last is not None and self._last[0] is step:
            return self._last[1]
        if self.separation_m is None:
            return None
        stack = self.plans(ahead_only=self.yielding)
        if not len(stack):
            return None
        s, N, x = self.planner.setup, self.planner.setup.horizon, step.x
        times = self.now + s.dt * np.arange(1, N + 1)
        ahead = stack.positions(np.append(times, times[-1] + s.dt))  # (nJ, N + 1, 2)
        centres, later = ahead[:, :N], ahead[:, N]  # at the steps, and a period after the last
        own = x[POS][None, None] - centres  # a reference point on the centre: aim from p_0
        own_norm = np.hypot(own[..., 0], own[..., 1])
        aim = np.where((own_norm > 1e-6)[..., None],
                       own / np.maximum(own_norm, 1e-12)[..., None], [1.0, 0.0])
        discs = _Discs(centres, self.radii(stack, times, step.covariance), own, aim,
                       reach_distances(x[VEL], s.speed_max, s.dt, N),
                       times[None] < stack.until[:, None],
                       (later - centres[:, -1]) / s.dt)
        self._last = (step, discs)
        return discs

    def rows(self, step: StepData) -> RowBlock:
        """Rows A v <= b (m, 2N) keeping p_1..p_N out of every neighbour's disc: hard.

        About the step's reference path (default: the planner's), only the rows of discs the
        UAV can reach within the horizon.
        """
        p = self.planner
        N = p.setup.horizon
        discs = self._discs(step)
        if discs is None:
            return RowBlock(np.zeros((0, NU * N)), np.zeros(0))
        x, centres, radii = step.x, discs.centres, discs.radii
        ref = p.reference_path(x) if step.ref is None else step.ref
        away = ref[None] - centres
        norm = np.hypot(away[..., 0], away[..., 1])
        normal = np.where((norm > 1e-6)[..., None], away / np.maximum(norm, 1e-12)[..., None],
                          discs.aim)
        # reachable: the half-plane's edge lies within D_k of p_0; a UAV that has arrived is gone
        gap = np.einsum("jkd,jkd->jk", normal, discs.own) - radii
        keep = ((gap - discs.reach[None] < SCREEN_MARGIN_M) & discs.flying).ravel()
        n = normal.reshape(-1, 2)[keep]
        k = np.flatnonzero(keep) % N  # the step of each row kept (rows are (j, k) in order)
        A = -np.einsum("md,mdv->mv", n, p.Se_pos[k])
        free = np.einsum("md,mdv,v->m", n, p.Te_pos[k], step.e0)
        bound = np.einsum("md,md->m", n, centres.reshape(-1, 2)[keep]) + radii.ravel()[keep]
        # never more than the UAV can reach along n: a UAV already inside a disc (a conflict the
        # plans did not foresee) is asked to open the distance as fast as it can, not to be
        # outside at once, so the rows stay feasible and separation is regained
        bound = np.minimum(bound, n @ x[POS] + self._reach_along(n, x[VEL], k + 1) - 1.0)
        b = free + n @ p.x_ref[:2] - bound
        brake_A, brake_b, brake_W = self._brake_rows(step, discs, normal, gap)
        A, b = np.vstack([A, -brake_A]), np.concatenate([b, -brake_b])
        if p.tightens:
            W = np.vstack([-np.einsum("md,mdw->mw", n, p.We_pos[k]), -brake_W])
            b = b - p.tightening_rows(W)
        return RowBlock(A, b)
