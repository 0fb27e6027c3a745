"""A fleet planner's link to the other UAVs: their ``<id>/planner/fleet_plan`` into its FleetPilot.

The planner of UAV i of a fleet (its node in ``/<id>``, uav_mpc_ros.interfaces.fleet_arguments)
subscribes to every other UAV's ``planner/fleet_plan`` (uav_mpc_msgs/FleetPlan; guarded: only
that UAV's planner node) and plans each step through uav_mpc.fleet_pilot.FleetPilot, the call
the headless fleet makes, with the others' newest plans stamped before its step (the plans of
step k - 1, as the headless planners see them: the planners plan at the same time; a step waits
for them, :func:`awaited`: in lockstep until they are in, never on a wall timer; in real time
at most FLEET_PLAN_WAIT_PERIODS of a sample period). A
FleetPlan is what the headless fleet hands the others (FleetPilot.latest): the plan's time,
p_0..p_N with p_0 the estimate planned from, and the remaining length L_j
(:func:`neighbour_plan`); each planner publishes its own (:func:`fleet_plan`) before its
command. That UAV's end status (``<id>/mission/status`` from the simulator, not RUNNING) or
an empty plan (its planner publishes one at its end status) says it has left the mission: the
others then no longer keep separation from it, as the headless fleet drops a UAV at the step it
arrives. The status comes first in practice (not by a guarantee of DDS): the simulator sends
it with the step's other statuses, and the enemy picture of that step, which every planner
waits for, comes one hop later (the enemy node waits for every flying UAV's status of the
step). Before a UAV's first plan it is where the scenario starts it. Of the others' statuses
only the end ones reach the planner (a content filter, ``interfaces.MISSION_ENDED``).
"""

from __future__ import annotations

import math
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from uav_mpc_msgs.msg import FleetPlan, MissionStatus

from uav_mpc.assumptions import FLEET_PLAN_WAIT_PERIODS
from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.planners import EnemyObservation, MpcPlanner, Plan
from uav_mpc.planners.rows.separation import NeighbourPlan
from uav_mpc.scenario import Scenario
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc

#: Plans kept per other UAV (the newest before a step's stamp is used; later ones may come first).
KEPT_PLANS = 4


def fleet_plan(stamp: int, pilot: FleetPilot | None) -> bytes:
    """The FleetPlan bytes (uav_mpc_ros.cdr: no Python message) of ``pilot``'s latest plan and
    T* stamped ``stamp`` (ns); empty without a pilot or with None (the UAV has left the
    mission)."""
    if pilot is None:
        return cdr.fleet_plan_bytes(stamp, ifc.FRAME, 0.0, np.zeros(0), math.nan, math.nan)
    latest = pilot.latest
    return cdr.fleet_plan_bytes(
        stamp, ifc.FRAME, latest.t, np.asarray(latest.path, float),
        math.nan if latest.remaining is None else float(latest.remaining),
        math.nan if pilot.agreed is None else float(pilot.agreed))


def neighbour_plan(uav_id: str, msg: cdr.FleetPlanFields, dt: float, speed_max: float,
                   accel_max: float) -> NeighbourPlan:
    """Another UAV's plan as its FleetPlan ``msg`` tells it (not empty): p_0..p_N (m) from
    plan_time_s (s), with its remaining length L_j (m; NaN: not told)."""
    remaining = float(msg.remaining_m)
    return NeighbourPlan(uav_id, float(msg.plan_time_s), dt,
                         np.asarray(msg.path_xy, float).reshape(-1, 2), speed_max, accel_max,
                         remaining=remaining if math.isfinite(remaining) else None)


def awaited(plans: dict[int, dict[int, NeighbourPlan]], stamp: int, dt_ns: int,
            told: int | None) -> list[int]:
    """The other UAVs (ranks) whose plan step ``stamp`` (ns) still waits for.

    A step is planned with every other flying UAV's plan of the step before, as the headless
    fleet's planners are handed them. UAV j (``plans[j]``: its plans by stamp; gone once it has
    left the mission) is waited for until its plan of the step before is in, or a later one:
    then it did not plan that step (its plan of it never comes, plans of one publisher arrive
    in order) and its newest plan before ``stamp`` is used, its tube wider by the steps it
    missed. Nobody is waited for by a planner that did not tell its own plan of the step before
    (``told``: the stamp of its last plan told, None before its first: the mission's first
    step, or a restarted planner): the simulator then moved on without its command, at its
    step_timeout, so the others may not have planned that step either, and a wait for them
    could last for ever (lockstep has no other bound: a silent planner holds its step, the
    simulator's watchdog ends it and the next step waits for nobody).

    Parameters
    ----------
    plans : rank -> {stamp (ns): plan} of each other UAV still flying (stamp -1: its start).
    stamp : the step to plan (ns).
    dt_ns : the sample period (ns).
    told : the stamp (ns) of this UAV's last plan told, or None.

    Returns
    -------
    The ranks still waited for, in ``plans``' order; empty: plan the step now.

    Examples
    --------
    >>> start = {-1: None}
    >>> awaited({1: {**start, 100: None}, 2: start}, 200, 100, 100)
    [2]
    >>> awaited({1: {**start, 200: None}}, 200, 100, 100)  # it skipped step 100
    []
    """
    previous = stamp - dt_ns
    if told is None or told < previous:
        return []
    return [j for j, kept in plans.items() if max(kept) < previous]


class FleetLink:
    """The other UAVs of ``fleet`` as planner ``node`` of UAV ``index`` hears them (docstring).

    ``mission_time``: stamp (ns) -> mission time (s), the planner's scheduler's. A step waiting
    for the others' plans (:func:`awaited`) is tried again (``node.step``) when a plan or an end
    status comes; in real time (the node not on ``/clock``) also on a wall timer, and it is
    planned with what it has FLEET_PLAN_WAIT_PERIODS of a sample period after it was ready.
    """

    def __init__(self, node, guard, fleet: Scenario, index: int, mission_time):
        self.node, self.fleet, self.index, self.mission_time = node, fleet, index, mission_time
        self.dt = fleet.planner.dt
        self.dt_ns = ifc.step_ns(1, self.dt)
        self.told: int | None = None  # stamp of this UAV's last plan told (planner_node.publish)
        self.waiting: tuple[int, float] | None = None  # (stamp, since: time.monotonic())
        self.wait_s = FLEET_PLAN_WAIT_PERIODS * self.dt
        self.timer = None if node.get_parameter("use_sim_time").value else node.create_timer(
            self.wait_s, node.step, clock=Clock(clock_type=ClockType.STEADY_TIME),
            autostart=False)
        self.pilot: FleetPilot | None = None
        world = node.get_namespace().rstrip("/").rsplit("/", 1)[0] or "/"
        #: rank -> {stamp: plan} of each other UAV still flying (stamp -1: where it starts)
        self.plans: dict[int, dict[int, NeighbourPlan]] = {}
        for j, u in enumerate(fleet.members):
            if j == index:
                continue
            self.plans[j] = {-1: NeighbourPlan(u.id, 0.0, self.dt, u.position[None].copy(),
                                               u.speed_max, u.accel_max)}
            guard.subscribe(FleetPlan, ifc.resolve(f"{u.id}/{ifc.FLEET_PLAN}", world),
                            self.on_plan(j), sources=(ifc.resolve(f"{u.id}/planner", world),),
                            contract=ifc.FLEET_PLAN, read=cdr.fleet_plan)
            guard.subscribe(MissionStatus, ifc.resolve(f"{u.id}/{ifc.MISSION}", world),
                            self.on_status(j), contract=ifc.MISSION,  # from source_sim
                            content_filter=ifc.MISSION_ENDED)

    def on_status(self, j: int):
        """The callback of UAV j's mission/status (the simulator's): at its end it has left."""
        def on_status(msg: MissionStatus, info) -> None:
            if msg.state != MissionStatus.RUNNING and self.plans.pop(j, None) is not None:
                self.retry()
        return on_status

    def retry(self) -> None:
        """Try the step waiting for the others' plans again, if one is."""
        if self.waiting is not None:
            self.node.step()

    def told_before(self, stamp: int) -> bool:
        """Whether step ``stamp`` may be planned: nobody is :func:`awaited`, or (real time) it
        has waited FLEET_PLAN_WAIT_PERIODS of a sample period of wall time."""
        if awaited(self.plans, stamp, self.dt_ns, self.told):
            if self.waiting is None or self.waiting[0] != stamp:
                self.waiting = (stamp, time.monotonic())
                if self.timer is not None:
                    self.timer.reset()
            if self.timer is None or time.monotonic() - self.waiting[1] < self.wait_s:
                return False  # lockstep: until a plan, a later plan or an end status comes
        self.waiting = None
        if self.timer is not None:
            self.timer.cancel()
        return True

    def on_plan(self, j: int):
        """The callback of UAV j's planner/fleet_plan."""
        u = self.fleet.members[j]

        def on_plan(msg: cdr.FleetPlanFields, info) -> None:
            if not len(msg.path_xy):
                self.plans.pop(j, None)  # it left the mission
            else:
                kept = self.plans.get(j)
                if kept is None or len(msg.path_xy) % 2:
                    return  # gone already, or from UAV j's planner but not a path of (x, y)
                kept[msg.stamp] = neighbour_plan(u.id, msg, self.dt,
                                                                      u.speed_max, u.accel_max)
                for old in sorted(kept)[:-KEPT_PLANS]:
                    del kept[old]
            self.retry()  # the step waiting for it
        return on_plan

    def plan(self, planner: MpcPlanner, stamp: int, x: np.ndarray,
             enemies: list[EnemyObservation], covariance: np.ndarray | None) -> Plan:
        """``planner``'s plan for ``stamp`` against the others' newest plans before it.

        A rebuilt planner (a parameter change) gets a pilot of its own that keeps the plan
        this UAV told last.
        """
        if self.pilot is None or self.pilot.planner is not planner:
            told = None if self.pilot is None else self.pilot.latest
            self.pilot = FleetPilot(self.fleet, self.index, planner)
            if told is not None:
                self.pilot.latest = told
        others = []
        for kept in self.plans.values():
            before = [t for t in kept if t < stamp]
            if before:
                others.append(kept[max(before)])
        return self.pilot.plan(self.mission_time(stamp), x, enemies, covariance, others)
