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
from geometry_msgs.msg import Point, Vector3
from nav_msgs.msg import Odometry
from rclpy.node import Node
from uav_mpc_msgs.msg import EnemyArray, EnemyState
from visualization_msgs.msg import Marker, MarkerArray

from uav_mpc.enemies import DefenceSystem, Platform
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guarded import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource

#: Marker colours (r, g, b, a): a platform pursuing the UAV, and one not (yet) active.
ACTIVE_RGBA = (0.9, 0.1, 0.1, 0.35)
IDLE_RGBA = (0.9, 0.6, 0.1, 0.25)


class EnemyNode(Node):
    def __init__(self):
        super().__init__("enemy")
        ifc.Parameters(self).declare(ifc.scenario_param(owner=False), *guard_params(("sim",)))
        self.source = ScenarioSource(self, self.get_parameter("scenario").value)
        s, _ = self.source.scenario()
        self.dt = s.planner.dt
        self.defences = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
        self.last: tuple[int, np.ndarray] | None = (
            None  # stamp (ns) and UAV position (2,) of the last state
        )
        self.pub = self.create_publisher(EnemyArray, ifc.ENEMIES, ifc.STACK_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, ifc.ENEMY_MARKERS, ifc.STACK_QOS)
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
        self.pub.publish(
            EnemyArray(
                header=ifc.header(stamp), enemies=[_state(e) for e in self.defences.platforms]
            )
        )
        self.pub_markers.publish(MarkerArray(markers=_markers(stamp, self.defences.platforms)))


def _state(p: Platform) -> EnemyState:
    return EnemyState(
        id=p.id,
        position=Point(x=float(p.position[0]), y=float(p.position[1])),
        velocity=Vector3(x=float(p.velocity[0]), y=float(p.velocity[1])),
        range=p.range,
        buffer=p.config.buffer,
        layer=p.config.layer,
        active=bool(p.active),
        mobile=p.mobile,
        reach_speed=float(p.reach_speed),
    )


def _markers(stamp: int, platforms: list[Platform]) -> list[Marker]:
    out = []
    for i, p in enumerate(platforms):
        r, g, b, a = ACTIVE_RGBA if p.active else IDLE_RGBA
        disc = Marker(
            header=ifc.header(stamp), ns="range", id=i, type=Marker.CYLINDER, action=Marker.ADD
        )
        disc.pose.position = Point(x=float(p.position[0]), y=float(p.position[1]))
        disc.pose.orientation.w = 1.0
        disc.scale = Vector3(x=2 * p.range, y=2 * p.range, z=1.0)
        disc.color.r, disc.color.g, disc.color.b, disc.color.a = r, g, b, a
        label = Marker(
            header=ifc.header(stamp),
            ns="id",
            id=i,
            type=Marker.TEXT_VIEW_FACING,
            action=Marker.ADD,
            text=p.id,
        )
        label.pose.position = Point(x=float(p.position[0]), y=float(p.position[1]), z=20.0)
        label.pose.orientation.w = 1.0
        label.scale.z = 60.0
        label.color.r = label.color.g = label.color.b = label.color.a = 1.0
        out += [disc, label]
    return out


def main() -> None:
    raise SystemExit(ifc.run_node(EnemyNode))


if __name__ == "__main__":
    main()
