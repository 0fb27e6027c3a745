"""A fleet planner's link to the other UAVs: their ``<id>/planner/path`` into its FleetPilot.

The planner of UAV i of a fleet (its node in ``/<id>``, uav_mpc_ros.interfaces.fleet_arguments)
subscribes to every other UAV's ``planner/path`` (guarded: only that UAV's planner node) and
plans each step through uav_mpc.fleet_pilot.FleetPilot, the call the headless fleet makes, with
the others' newest plans stamped before its step (the plans of step k - 1, as the headless
planners see them: the planners plan at the same time). A path is nav_msgs/Path p_1..p_N, pose
i stamped t + (i + 1) dt (planner_node's), read from its bytes
(uav_mpc_ros.interfaces.path_positions); the other UAV's position at t is taken as
p_1 - (p_2 - p_1), and its remaining length L_j is not on the wire (the pilot then takes its
path and the straight line to its target). An empty path says that UAV has left the mission
(it reached its target: its planner publishes one at its end status); the others then no longer
keep separation from it, as the headless fleet does. Before a UAV's first plan it is where the
scenario starts it.
"""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import Path as PathMsg

from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.planners import EnemyObservation, MpcPlanner, Plan
from uav_mpc.planners.rows.separation import NeighbourPlan
from uav_mpc.scenario import Scenario
from uav_mpc_ros import interfaces as ifc

#: Plans kept per other UAV (the newest before a step's stamp is used; later ones may come first).
KEPT_PLANS = 4


def neighbour_plan(uav_id: str, t: float, dt: float, points: np.ndarray, speed_max: float,
                   accel_max: float) -> NeighbourPlan:
    """Another UAV's plan from its published path ``points`` (N, 2) m, p_1..p_N, stamped ``t`` s.

    Its position at t (not on the wire) is extrapolated back one step from p_1 and p_2.
    """
    points = np.asarray(points, float).reshape(-1, 2)
    start = points[:1] if len(points) < 2 else 2 * points[:1] - points[1:2]
    return NeighbourPlan(uav_id, t, dt, np.vstack([start, points]), speed_max, accel_max)


class FleetLink:
    """The other UAVs of ``fleet`` as planner ``node`` of UAV ``index`` hears them (docstring).

    ``mission_time``: stamp (ns) -> mission time (s), the planner's scheduler's.
    """

    def __init__(self, node, guard, fleet: Scenario, index: int, mission_time):
        self.fleet, self.index, self.mission_time = fleet, index, mission_time
        self.dt = fleet.planner.dt
        self.pilot: FleetPilot | None = None
        world = node.get_namespace().rstrip("/").rsplit("/", 1)[0] or "/"
        #: rank -> {stamp: plan} of each other UAV still flying (stamp -1: where it starts)
        self.plans: dict[int, dict[int, NeighbourPlan]] = {}
        for j, u in enumerate(fleet.members):
            if j == index:
                continue
            self.plans[j] = {-1: NeighbourPlan(u.id, 0.0, self.dt, u.position[None].copy(),
                                               u.speed_max, u.accel_max)}
            guard.subscribe(PathMsg, ifc.resolve(f"{u.id}/{ifc.PATH}", world), self.on_path(j),
                            raw=True, sources=(ifc.resolve(f"{u.id}/planner", world),),
                            contract=ifc.PATH)

    def on_path(self, j: int):
        """The callback of UAV j's planner/path (raw CDR)."""
        u = self.fleet.members[j]

        def on_path(data: bytes, info) -> None:
            try:
                stamp, points = ifc.path_positions(data)
            except ValueError:
                return  # from UAV j's planner, but not a readable Path
            if not len(points):
                self.plans.pop(j, None)  # it left the mission
                return
            kept = self.plans.get(j)
            if kept is None:
                return
            kept[stamp] = neighbour_plan(u.id, self.mission_time(stamp), self.dt, points,
                                         u.speed_max, u.accel_max)
            for old in sorted(kept)[:-KEPT_PLANS]:
                del kept[old]
        return on_path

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
