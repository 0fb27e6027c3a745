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
from visualization_msgs.msg import MarkerArray

from uav_mpc.enemies import DefenceSystem
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource

from . import messages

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
        self.markers = messages.markers(self.defences.platforms)
        diagnostics = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, ifc.STACK_QOS)
        Guard(self, diagnostics, "enemy").subscribe(Odometry, ifc.ODOM, self.on_odom)
        self.get_logger().info(
            f"scenario {s.name}: {len(s.enemies)} platforms in {len(s.defence_layers)} layers"
        )

    def on_odom(self, msg: Odometry, info) -> None:
        stamp = ifc.stamp_ns(msg.header.stamp)
        p = messages.position(msg)
        if self.last is not None:
            last_stamp, last_p = self.last
            if stamp <= last_stamp:
                return  # a repeated or out-of-order state
            dt = (stamp - last_stamp) * 1e-9
            # Stamps are whole nanoseconds: a gap of one sample period is exactly dt.
            self.defences.step(last_p, self.dt if abs(dt - self.dt) < 1e-6 else dt)
        self.last = (stamp, p)
        platforms = self.defences.platforms
        self.pub.publish(messages.picture(self.picture, stamp, platforms))
        self.pub_markers.publish(
            MarkerArray(markers=messages.update(self.markers, stamp, platforms)))


def main() -> None:
    raise SystemExit(ifc.run_node(EnemyNode))


if __name__ == "__main__":
    main()
