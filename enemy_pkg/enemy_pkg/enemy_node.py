"""The enemy defence node ``/enemy``: uav_mpc.enemies.DefenceSystem driven by the true UAV.

The platforms react to the true UAV position.

On each true state on ``/uav/odom`` (stamp t_k) it first advances the platforms from the
previous state's stamp to t_k, pursuing the UAV position of that previous state (layer
activation and pursuit as in uav_mpc.enemies), then publishes the platforms at t_k on
``/enemies`` (uav_mpc_msgs/EnemyArray) and as range discs on ``/enemies/markers``. This is the
order of uav_mpc.simulation.simulate: the platforms seen at step k moved with the UAV positions
of steps 0..k-1. Only the simulator's states count (a guarded subscription, uav_mpc_ros.guarded:
node ``source_sim``, within the guard's size and rate limits; drops reported on /diagnostics).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from uav_mpc_msgs.msg import EnemyArray, EnemyState
from visualization_msgs.msg import Marker, MarkerArray

from uav_mpc.enemies import DefenceSystem, Platform
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource

#: Marker colours (r, g, b, a): a platform pursuing the UAV, and one not (yet) active.
ACTIVE_RGBA = (0.9, 0.1, 0.1, 0.35)
IDLE_RGBA = (0.9, 0.6, 0.1, 0.25)
#: The node's parameters (uav_mpc_ros.interfaces.Param), declared in this order.
PARAMETERS = (ifc.scenario_param(owner=False), *guard_params(("sim",)))


class EnemyNode(Node):
    def __init__(self):
        super().__init__("enemy")
        ifc.Parameters(self).declare(*PARAMETERS)
        self.source = ScenarioSource(self, self.get_parameter("scenario").value)
        s, _ = self.source.scenario()
        self.dt = s.planner.dt
        self.defences = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
        # stamp (ns) and UAV position (2,) of the last state
        self.last: tuple[int, np.ndarray] | None = None
        self.pub = self.create_publisher(EnemyArray, ifc.ENEMIES, ifc.STACK_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, ifc.ENEMY_MARKERS, ifc.STACK_QOS)
        self.picture = EnemyArray(enemies=[EnemyState() for _ in self.defences.platforms])
        self.markers = _markers(self.defences.platforms)
        diagnostics = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, ifc.STACK_QOS)
        Guard(self, diagnostics, "enemy").subscribe(Odometry, ifc.ODOM, self.on_odom)
        self.get_logger().info(
            f"scenario {s.name}: {len(s.enemies)} platforms in {len(s.defence_layers)} layers"
        )

    def on_odom(self, msg: Odometry, info) -> None:
        stamp = ifc.stamp_ns(msg.header.stamp)
        p = np.array([msg.pose.pose.position.x, msg.pose.pose.position.y])
        if self.last is not None:
            last_stamp, last_p = self.last
            if stamp <= last_stamp:
                return  # a repeated or out-of-order state
            dt = (stamp - last_stamp) * 1e-9
            # Stamps are whole nanoseconds: a gap of one sample period is exactly dt.
            self.defences.step(last_p, self.dt if abs(dt - self.dt) < 1e-6 else dt)
        self.last = (stamp, p)
        platforms = self.defences.platforms
        self.pub.publish(_picture(self.picture, stamp, platforms))
        self.pub_markers.publish(MarkerArray(markers=_update(self.markers, stamp, platforms)))


def _picture(msg: EnemyArray, stamp: int, platforms: list[Platform]) -> EnemyArray:
    """``msg`` set to the platforms at ``stamp``, one EnemyState each, in order.

    The states are reused from step to step, as the markers are (_update).
    """
    msg.header = ifc.header(stamp)
    for e, p in zip(msg.enemies, platforms):
        e.id, e.layer, e.mobile = p.id, p.config.layer, bool(p.mobile)
        e.buffer, e.range = float(p.config.buffer), float(p.range)
        e.position.x, e.position.y = float(p.position[0]), float(p.position[1])
        e.velocity.x, e.velocity.y = float(p.velocity[0]), float(p.velocity[1])
        e.active, e.reach_speed = bool(p.active), float(p.reach_speed)
    return msg


def _markers(platforms: list[Platform]) -> list[Marker]:
    """A range disc and an id label per platform (stamp and platform state set by _update)."""
    out = []
    for i, p in enumerate(platforms):
        disc = Marker(ns="range", id=i, type=Marker.CYLINDER, action=Marker.ADD)
        disc.pose.orientation.w = 1.0
        label = Marker(ns="id", id=i, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text=p.id)
        label.pose.orientation.w = 1.0
        label.scale.z = 60.0
        label.color.r = label.color.g = label.color.b = label.color.a = 1.0
        out += [disc, label]
    return out


def _update(markers: list[Marker], stamp: int, platforms: list[Platform]) -> list[Marker]:
    """The markers of _markers at ``stamp`` for the platforms' positions, ranges and activity.

    The messages are reused from step to step (publish serialises them at once): building 2
    markers per platform afresh was most of this node's work per step.
    """
    header = ifc.header(stamp)
    for p, disc, label in zip(platforms, markers[::2], markers[1::2]):
        x, y = float(p.position[0]), float(p.position[1])
        disc.header = label.header = header
        disc.pose.position.x, disc.pose.position.y = x, y
        disc.scale.x = disc.scale.y = 2 * float(p.range)
        disc.scale.z = 1.0
        c = disc.color
        c.r, c.g, c.b, c.a = ACTIVE_RGBA if p.active else IDLE_RGBA
        label.pose.position.x, label.pose.position.y, label.pose.position.z = x, y, 20.0
    return markers


def main() -> None:
    raise SystemExit(ifc.run_node(EnemyNode))


if __name__ == "__main__":
    main()
