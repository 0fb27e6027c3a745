"""One UAV's planner in a fleet: what it takes from the others' plans each step, what it tells.

The headless fleet (:mod:`.fleet`) and a fleet's ROS planners make the same call each step,
:meth:`FleetPilot.plan`, with the latest plans the other UAVs still flying have told
(:class:`~.planners.rows.separation.NeighbourPlan`, their mission time and path), and pass on
:attr:`FleetPilot.latest` (this UAV's latest plan) to the others. Per step, in order:

1. the other plans become the separation discs (:mod:`.planners.rows.separation`): ranked by
   the scenario's ``uavs`` order (``ahead``: a UAV listed before this one), a plan that is
   late keeps its full reach; a disc ends where a plan has its UAV surely inside its target
   (it has arrived and leaves the mission);
2. ``arrival: together``: the fleet's arrival time T* = max_j (T_j - rank_j slot) over this
   UAV's own latest plan and the others' (:mod:`.planners.pacing`; L_j a plan's ``remaining``
   if it tells it, else its length plus the straight line to that UAV's target; the slot
   :func:`arrival_slot`), and the speed cap this UAV paces itself by towards its slot
   T* + rank slot (:mod:`.planners.rows.pace`): out of every pursuer's reach
   (:func:`.planners.pacing.outside_defences`) but not near its target, down to a hold
   (:func:`.planners.pacing.hold_cap`); within a pursuer's reach only when it would arrive
   earlier than its slot by more than FLEET_BACK_OUT_FRACTION of the window (it turns back,
   never slower than 1.3 x every mobile platform's top speed), else not at all; once a UAV
   of the fleet has arrived (:attr:`FleetPilot.arrived`) it no longer holds, never slower than
   its floor (:func:`.planners.pacing.pace_cap`): the window then runs from that arrival, and
   turning back can only widen the spread while it stays near the pursuers;
   in either arrival mode, a UAV that another goes before into a shared target (one a
   pursuer could reach before one that can wait, else the shorter way left,
   :meth:`FleetPilot.goes_before`) waits at the target's door
   (:meth:`FleetPilot.door_cap`), the least of the caps binding;
3. the planner plans (:meth:`.planners.base.MpcPlanner.plan`);
4. a plan with no solution (a fallback) makes this UAV keep, next step, only the discs of the
   UAVs ranked before it (the priority rule); a fallback without a last solved plan is not
   passed on (the others keep the margin from the last one it told, and its reach); what
   is told is the step's commitment (:meth:`.planners.base.MpcPlanner.committed_path`: the
   plan's certified prefix, then its escape), with the safety filter on, else the plan.

Every UAV that computes T* from the same plans agrees on it: the headless loop hands every
planner the plans of the previous step, a ROS planner the latest it heard.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace

import numpy as np

from .assumptions import FLEET_BACK_OUT_FRACTION, FLEET_DOOR_MARGIN_M
from .planners import MpcPlanner
from .planners.observation import EnemyObservation
from .planners.pacing import (
    door_cap,
    earliest_arrival,
    hold_cap,
    least_cap,
    outside_defences,
    own_remaining,
    pace_floor,
)
from .planners.pacing import pace_cap as pace_no_hold
from .planners.plan import Plan
from .planners.rows.pace import PaceRows
from .planners.rows.separation import NeighbourPlan, PlanStack, SeparationRows
from .scenario import FleetConfig, Scenario, UavConfig


class FleetPilot:
    """The fleet's part of UAV ``index``'s planner (module docstring).

    Parameters
    ----------
    scenario : the fleet mission (``uavs:`` and ``fleet:``): every UAV's id, rank, limits and
        target.
    index : this UAV's rank in ``scenario.uavs`` (0: the highest priority).
    planner : its planner, made for ``scenario.member(index)``; its separation rows get the
        fleet's ``separation_m``.

    Attributes
    ----------
    latest : this UAV's latest plan as the others are to be told it (at first: where it starts,
        at t = 0), with its ``remaining`` L_i (m).
    agreed : the last T* (s) it computed (``arrival: together``), else None.
    told : the ids of the other UAVs it has been told a plan of.
    arrived : whether an other UAV it was told a plan of has left the mission (the headless
        loop and a fleet's ROS planner tell the plans of the UAVs still flying only, and a UAV
        leaves only by arriving before ``max_time``): from then on it does not hold.
    """

    def __init__(self, scenario: Scenario, index: int, planner: MpcPlanner):
        fleet = scenario.fleet
        if fleet is None:
            raise ValueError(f"{scenario.path}: not a fleet scenario (uavs: and fleet: expected)")
        self.fleet = fleet
        self.index = index
        self.planner = planner
        members = scenario.members
        u = members[index]
        self.id = u.id
        self.ranks = {m.id: j for j, m in enumerate(members)}
        self.discs = {m.id: m.target or scenario.target for m in members}
        self.targets = {i: d.position for i, d in self.discs.items()}
        self.slot = arrival_slot(fleet, members)
        separation, pace = planner.rows["separation"], planner.rows["pace"]
        assert isinstance(separation, SeparationRows) and isinstance(pace, PaceRows)
        self.separation, self.pace = separation, pace
        separation.separation_m = fleet.separation_m
        start = u.position[None].copy()
        self.latest = NeighbourPlan(self.id, 0.0, planner.setup.dt, start, u.speed_max,
                                    u.accel_max, remaining=own_remaining(
                                        start, self.targets[self.id], None))
        self.agreed: float | None = None
        self.told: set[str] = set()
        self.arrived = False

    def remaining(self, plan: NeighbourPlan) -> float:
        """L_j (m) of a UAV's plan: what it told, else its path and the line to its target."""
        if plan.remaining is not None:
            return plan.remaining
        return own_remaining(plan.path, self.targets[plan.id], None)

    def arrival(self, others: list[NeighbourPlan]) -> float:
        """T* (s): the fleet's arrival time, its first slot, from this UAV's plan and ``others``.

        max_j (T_j - rank_j slot) over the UAVs that can move: UAV j arrives in the slot
        T* + rank_j slot, and the one that needs longest for its slot flies flat out.
        """
        return max(earliest_arrival(p.t, self.remaining(p), p.speed_max)
                   - self.ranks[p.id] * self.slot
                   for p in [self.latest, *others] if p.speed_max > 0)

    def pace_cap(self, x: np.ndarray, enemies: list[EnemyObservation], slot: float,
                 hold: bool = True) -> float | None:
        """The speed cap (m/s) towards the goal that arrives at ``slot`` (s), or None.

        From the estimate ``x`` (6,), this UAV's latest plan and the platforms ``enemies``: out
        of every pursuer's reach paced or holding (floor: 1.3 x the active pursuers' speed);
        within one only when more than FLEET_BACK_OUT_FRACTION of the window early (floor:
        1.3 x every mobile platform's top speed), else not paced. Never within its target's
        radius + 2 separation_m of the target: a UAV slowed or holding there keeps the others,
        which keep its disc, out of a shared target (two such UAVs wait for each other).
        ``hold`` False: never below the floor (no turning back).
        """
        latest, vmax = self.latest, self.latest.speed_max
        remaining = latest.remaining or 0.0
        target = self.discs[self.id]
        if np.hypot(*(x[:2] - target.position)) < target.radius + 2.0 * self.fleet.separation_m:
            return None  # holding there would keep the others out of the target
        if outside_defences(x[:2], enemies):
            speeds = [e.reach_speed for e in enemies]  # the active pursuers
        elif slot - latest.t - remaining / vmax > (FLEET_BACK_OUT_FRACTION
                                                   * self.fleet.arrival_window_s):
            speeds = [e.threat_speed for e in enemies]  # turning back: dormant ones too
        else:
            return None
        cap = hold_cap if hold else pace_no_hold
        return cap(latest.t, remaining, slot, vmax, pace_floor(vmax, np.array(speeds)))

    def goes_before(self, plan: NeighbourPlan, enemies: list[EnemyObservation]) -> bool:
        """Whether the UAV of ``plan`` goes before this one into this UAV's target.

        It shares the target and either it cannot wait and this one can (a pursuer of
        ``enemies`` could reach the one, :func:`.planners.pacing.outside_defences` at the
        start of its latest plan, and not the other: the door never holds a UAV that must be
        free to flee, so the one that may be held waits for it), or both or neither can wait
        and it has the shorter way left to it (L_j < L_i), ties to the rank. From the plans of
        the same step and the same picture of the platforms, so every two UAVs agree.
        """
        mine, theirs = self.discs[self.id], self.discs[plan.id]
        if plan.speed_max <= 0 or not (np.array_equal(mine.position, theirs.position)
                                       and mine.radius == theirs.radius):
            return False
        free = [not outside_defences(q.path[0], enemies, clearance=0.0)
                for q in (plan, self.latest)]
        if free[0] != free[1]:
            return free[0]
        return ((self.remaining(plan), self.ranks[plan.id])
                < (self.latest.remaining or 0.0, self.index))

    def door_cap(self, x: np.ndarray, told: list[NeighbourPlan],
                 enemies: list[EnemyObservation]) -> float | None:
        """The speed cap (m/s) that keeps this UAV at its target's door, or None.

        While a UAV of ``told`` that goes before it (:meth:`goes_before`) is inside the door (it
        planned from there: it is coming in, and a UAV close behind it may keep it out), this
        one waits at the target's
        radius + separation_m + FLEET_DOOR_MARGIN_M from the target's centre
        (:func:`.planners.pacing.door_cap`), from its estimate ``x`` (6,), unless a pursuer
        of ``enemies`` could reach it within FLEET_PACE_LOOK_S (the door's row is hard, the
        ranges' rows are not: a UAV that must flee is never held): there its disc
        leaves the whole target to the one going first, which would otherwise be kept out of
        it by the waiting UAV's disc while the waiting one is kept out by its disc.
        """
        target, u = self.discs[self.id], self.latest
        door = target.radius + self.fleet.separation_m + FLEET_DOOR_MARGIN_M
        if not (any(np.hypot(*(p.path[0] - target.position)) < door  # cheap: asked first
                    and self.goes_before(p, enemies) for p in told)
                and outside_defences(x[:2], enemies, clearance=0.0)):
            return None
        return door_cap(float(np.hypot(*(x[:2] - target.position))), door, u.speed_max,
                        u.accel_max)

    def plan(self, t: float, x: np.ndarray, enemies: list[EnemyObservation],
             covariance: np.ndarray | None, others: Iterable[NeighbourPlan]) -> Plan:
        """Plan this UAV's step at mission time ``t`` (s) against the others' plans.

        ``x`` (6,) its estimate, ``enemies`` the platforms as it observes them, ``covariance``
        (6, 6) or None, ``others`` the latest plan of every other UAV still flying (its own id
        and unusable plans are ignored; ids not in the scenario raise ValueError). Returns the
        planner's plan; :attr:`latest` is then the plan to tell the others.
        """
        given = [p for p in others if p.id != self.id]
        told = [p for p in given if p.usable]
        unknown = sorted({p.id for p in told} - self.ranks.keys())
        if unknown:
            raise ValueError(f"fleet: plans of UAVs not in the scenario: {', '.join(unknown)}")
        flying = {p.id for p in given}
        self.arrived = self.arrived or bool(self.told - flying)
        self.told |= flying
        sep = self.separation
        sep.now = float(t)
        stack = PlanStack.of(told)
        until = stack.arrival(
            np.array([self.targets[p.id] for p in told], float).reshape(-1, 2),
            np.array([self.discs[p.id].radius for p in told], float), sep.now)
        ahead = np.array([self.ranks[p.id] < self.index for p in told], bool)
        sep.tell([p.ranked(bool(a), float(u)) for p, a, u in zip(told, ahead, until)],
                 stack.ranked(ahead, until))
        pace = None
        if self.fleet.arrival == "together":
            self.agreed = self.arrival(told)
            pace = self.pace_cap(x, enemies, self.agreed + self.index * self.slot,
                                 hold=not self.arrived)
        self.pace.cap = least_cap(pace, self.door_cap(x, sep.neighbours, enemies))
        plan = self.planner.plan(x, enemies, covariance=covariance)
        fallback = plan.status == "fallback"
        sep.yielding = fallback
        if not fallback or self.planner.has_plan:
            route = self.planner.route
            path = np.vstack([np.asarray(x, float)[:2], plan.path])
            committed = self.planner.committed_path(plan)
            self.latest = replace(self.latest, t=float(t),
                                  path=path if committed is None else committed,
                                  remaining=own_remaining(path, self.targets[self.id],
                                                          None if route is None else route.path))
        return plan


def arrival_slot(fleet: FleetConfig, members: tuple[UavConfig, ...]) -> float:
    """The spacing (s) of the fleet's arrival slots: UAV j aims at T* + j slot.

    A UAV needs 2 separation_m / v_max to let one ahead of it clear the shared target by
    separation_m (both at top speed, the slowest top speed counted), and the slots of n UAVs
    take at most half the arrival window: min(2 separation_m / v_max, window / (2 (n - 1))).
    0 for one UAV or ``arrival: any``.
    """
    if len(members) < 2 or fleet.arrival != "together":
        return 0.0
    vmax = min(u.speed_max for u in members)
    clear = 2.0 * fleet.separation_m / vmax if vmax > 0 else math.inf
    return min(clear, fleet.arrival_window_s / (2.0 * (len(members) - 1)))
