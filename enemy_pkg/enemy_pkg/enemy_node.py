"""The enemy defence node ``/enemy``: uav_mpc.enemies.DefenceSystem driven by the true UAV.

The platforms react to the true UAV position.

On each true state on ``/uav/odom`` (stamp t_k) it first advances the platforms from the
previous state's stamp to t_k, pursuing the UAV position of that previous state (layer
activation and pursuit as in uav_mpc.enemies), then publishes the platforms at t_k on
``/enemies`` (uav_mpc_msgs/EnemyArray) and as range discs on ``/enemies/markers`` (a view:
at most about 5 Hz of wall time, uav_mpc_ros.interfaces.VIEW_PERIOD_S). This is the order
of uav_mpc.simulation.simulate: the platforms seen at step k moved with the UAV positions
of steps 0..k-1.

A fleet (``uavs:``): it follows every UAV's ``<id>/uav/odom`` and the end of its mission on
``<id>/mission/status`` (only the end statuses reach it: a content filter,
``interfaces.MISSION_ENDED``), and publishes the picture at t_k once it has the position at t_k
of every UAV that was flying at t_{k-1}, the platforms advanced with the positions at t_{k-1}
of the UAVs flying then (uav_mpc.fleet's order: a layer activates on the first UAV inside it,
each pursuer pursues the UAV nearest to it, DefenceSystem.step). A UAV whose status ends its
mission at t_k leaves the picture's inputs from the next step: its position at t_k moves no
platform, and step k + 1 waits for no position of it (so an end status that comes after the
picture at t_k still comes in time: step k + 1 cannot complete without it). Only the
simulator's states count (a guarded subscription, uav_mpc_ros.guarded: node ``source_sim``,
within the guard's size and rate limits; drops reported on /diagnostics, stamped with the newest
picture's t_k: in lockstep the node is not on /clock, uav_mpc_ros.stack.NODES).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from uav_mpc_msgs.msg import EnemyArray, MissionStatus
from visualization_msgs.msg import MarkerArray

from uav_mpc.enemies import DefenceSystem
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource
from uav_mpc_ros.spinning import run_node

from . import messages

#: The node's parameters (uav_mpc_ros.interfaces.Param), declared in this order.
PARAMETERS = (ifc.scenario_param(owner=False), *guard_params(("sim",)))


class EnemyNode(Node):
    def __init__(self, **kwargs):
        """``kwargs``: rclpy.node.Node's (uav_mpc_bringup.world_node: parameter overrides)."""
        super().__init__("enemy", **kwargs)
        ifc.Parameters(self).declare(*PARAMETERS)
        self.source = ScenarioSource(self, self.get_parameter("scenario").value, whole=True)
        s, _ = self.source.scenario()
        self.dt = s.planner.dt
        self.defences = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
        # stamp (ns) and UAV position (2,) of the last state
        self.last: tuple[int, np.ndarray] | None = None
        self.stamp = 0  # of the newest picture (ns): the diagnostics' stamp
        self.pub = self.create_publisher(EnemyArray, ifc.ENEMIES, ifc.STACK_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, ifc.ENEMY_MARKERS, ifc.STACK_QOS)
        self.views = ifc.ViewThrottle()
        self.markers = messages.markers(self.defences.platforms)
        diagnostics = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, ifc.STACK_QOS)
        guard = Guard(self, diagnostics, "enemy", stamp=lambda: self.stamp)
        if s.is_fleet:
            self.fleet = FleetStates([u.id for u in s.members])
            for u in s.members:
                guard.subscribe(Odometry, f"{u.id}/{ifc.ODOM}", self.fleet_odom(u.id),
                                contract=ifc.ODOM, read=cdr.odometry)
                guard.subscribe(MissionStatus, f"{u.id}/{ifc.MISSION}", self.fleet_status(u.id),
                                contract=ifc.MISSION, content_filter=ifc.MISSION_ENDED)
        else:
            guard.subscribe(Odometry, ifc.ODOM, self.on_odom, read=cdr.odometry)
        self.get_logger().info(
            f"scenario {s.name}: {len(s.enemies)} platforms in {len(s.defence_layers)} layers"
        )

    def on_odom(self, odom: tuple[int, np.ndarray], info) -> None:
        """A true state: its stamp and Odometry doubles (uav_mpc_ros.cdr.odometry, read from
        its bytes: deserialising it was most of this node's work per step)."""
        stamp, doubles = odom
        if self.last is not None and stamp <= self.last[0]:
            return  # a repeated or out-of-order state
        self.advance(stamp, messages.position(doubles))

    def fleet_odom(self, uav_id: str):
        """The callback of UAV ``uav_id``'s odometry (a fleet)."""
        def on_odom(odom: tuple[int, np.ndarray], info) -> None:
            stamp, doubles = odom
            self.fleet_step(self.fleet.put(stamp, uav_id, messages.position(doubles)))
        return on_odom

    def fleet_status(self, uav_id: str):
        """The callback of UAV ``uav_id``'s mission status (a fleet): its end."""
        def on_status(msg: MissionStatus, info) -> None:
            if msg.state != MissionStatus.RUNNING:  # a middleware without the filter sends all
                self.fleet_step(self.fleet.ended(ifc.stamp_ns(msg.header.stamp), uav_id))
        return on_status

    def fleet_step(self, step: tuple[int, tuple[int, np.ndarray] | None] | None) -> None:
        """Publish a fleet's complete step (:class:`FleetStates`): stamp, and the stamp and
        positions (M, 2) m of the step before of the UAVs flying then (None at the first)."""
        if step is not None:
            stamp, before = step
            if before is not None:
                self.move(stamp, *before)
            self.publish(stamp)

    def advance(self, stamp: int, uav: np.ndarray) -> None:
        """The platforms from the last state's stamp to ``stamp``, pursuing the UAV position of
        that state; ``uav`` (2,) m: the position at ``stamp``, for the next step."""
        if self.last is not None:
            self.move(stamp, *self.last)
        self.last = (stamp, uav)
        self.publish(stamp)

    def move(self, stamp: int, last_stamp: int, last_p: np.ndarray) -> None:
        """Advance the platforms from ``last_stamp`` to ``stamp`` (ns), pursuing the UAV
        positions ``last_p`` (2,) or (M, 2) m of ``last_stamp``."""
        dt = (stamp - last_stamp) * 1e-9
        # Stamps are whole nanoseconds: a gap of one sample period is exactly dt.
        self.defences.step(last_p, self.dt if abs(dt - self.dt) < 1e-6 else dt)

    def publish(self, stamp: int) -> None:
        """The platforms at ``stamp`` on the picture and the markers."""
        platforms = self.defences.platforms
        self.pub.publish(messages.picture(stamp, platforms))
        self.stamp = stamp
        if self.views.due():  # a view: at most about 5 Hz of wall time (ifc.VIEW_PERIOD_S)
            self.pub_markers.publish(
                MarkerArray(markers=messages.update(self.markers, stamp, platforms)))


class FleetStates:
    """A fleet's positions by stamp, until a step is complete (the module docstring's rule).

    :meth:`put` takes a UAV's position of a stamp, :meth:`ended` that its mission ended at a
    stamp; a stamp is complete when every UAV flying at the previous complete step has given
    its position. Each returns, for a step that is then complete, its stamp and the step
    before's stamp and positions (M, 2) m of the UAVs flying at it, in the scenario's order
    (None before the first step), and forgets that stamp and the older ones.
    """

    def __init__(self, ids: list[str]):
        self.ids = ids
        self.expected = set(ids)  # the UAVs flying at the last complete step
        self.done = -1  # the last complete stamp
        self.positions: dict[str, np.ndarray] = {}  # of the UAVs flying at self.done
        self.states: dict[int, dict[str, np.ndarray]] = {}  # stamp -> id -> position
        self.ends: dict[int, set[str]] = {}  # stamp -> the UAVs whose mission ended then

    def put(self, stamp: int, uav_id: str, position: np.ndarray
            ) -> tuple[int, tuple[int, np.ndarray] | None] | None:
        if stamp <= self.done:
            return None  # a repeated or out-of-order state
        self.states.setdefault(stamp, {})[uav_id] = position
        return self.complete()

    def ended(self, stamp: int, uav_id: str
              ) -> tuple[int, tuple[int, np.ndarray] | None] | None:
        if stamp > self.done:
            self.ends.setdefault(stamp, set()).add(uav_id)
            return self.complete()
        self.expected.discard(uav_id)  # its end came after the picture of ``stamp``
        if stamp == self.done:
            self.positions.pop(uav_id, None)
        return self.complete()

    def complete(self) -> tuple[int, tuple[int, np.ndarray] | None] | None:
        """The next step, if it is complete now."""
        stamp = next((t for t in sorted(self.states)
                      if all(i in self.states[t] for i in self.expected)), None)
        if stamp is None:
            return None
        before = None if self.done < 0 else (self.done, np.array(
            [self.positions[i] for i in self.ids if i in self.positions], float).reshape(-1, 2))
        got = self.states[stamp]
        self.expected -= self.ends.get(stamp, set())
        self.done = stamp
        self.positions = {i: got[i] for i in self.expected}
        self.states = {t: v for t, v in self.states.items() if t > stamp}
        self.ends = {t: v for t, v in self.ends.items() if t > stamp}
        return stamp, before


def main() -> None:
    raise SystemExit(run_node(EnemyNode))


if __name__ == "__main__":
    main()
