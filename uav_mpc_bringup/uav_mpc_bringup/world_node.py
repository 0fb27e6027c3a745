"""The world's simulator and enemy node in one process: ``ros2 run uav_mpc_bringup world_node``.

The two nodes (``sim`` and ``enemy``, the names, parameters and topics they have in processes of
their own) are built in this order and spun by one executor (uav_mpc_ros.spinning.run_node), as
planner_pkg.uav_node holds a UAV's estimator and planner: the simulator's states reach the
enemy node through DDS within the process (no shared-memory transport, no other process woken),
and its picture goes out right after the simulator's step. ``uav-mpc launch SCENARIO --compose``
starts it in place of the two. Give it the simulator's parameters (``-p scenario:=FILE`` ...);
the enemy node takes the scenario from the simulator, whatever the arguments say (it runs on
its inputs' stamps, not on /clock: uav_mpc_ros.stack.NODES). Neither restarts: the true state, the
noise streams and the platforms cannot be rebuilt from the topics (uav_mpc_ros.stack).
"""

from __future__ import annotations

from rclpy.parameter import Parameter

from enemy_pkg.enemy_node import EnemyNode
from sim_pkg.sim_node import SimNode
from uav_mpc_ros.spinning import run_node


def main() -> None:
    def enemy() -> EnemyNode:
        # the simulator's scenario (with its plant), not the file
        return EnemyNode(parameter_overrides=[Parameter("scenario", value="")])

    raise SystemExit(run_node(SimNode, None, enemy))


if __name__ == "__main__":
    main()
