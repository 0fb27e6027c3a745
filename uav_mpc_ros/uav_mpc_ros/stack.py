"""The stack as the contract states it: its nodes, their restart policy, what a launcher sets.

``uav-mpc launch`` (uav_mpc_bringup.launcher) and ``ros2 launch uav_mpc_bringup
mission.launch.py`` both start :data:`NODES` in this order and restart a restartable node that
dies at most :data:`MAX_RESTARTS` times; a node that is not restartable (its state cannot be
rebuilt from the latched topics) ends the mission when it dies.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StackNode:
    """One node of the stack: its package, executable and node name, and whether it restarts."""

    package: str
    executable: str
    name: str
    restartable: bool = False


#: The stack's nodes, in start order. The estimator and the planner rebuild their state from
#: the latched topics (planner_pkg); the simulator (true state, noise streams) and the enemy
#: node (the platforms) cannot.
NODES = (
    StackNode("sim_pkg", "sim_node", "sim"),
    StackNode("enemy_pkg", "enemy_node", "enemy"),
    StackNode("planner_pkg", "estimator_node", "estimator", restartable=True),
    StackNode("planner_pkg", "planner_node", "planner", restartable=True),
)
#: The (a fleet UAV's) estimator and planner in one process (``uav-mpc launch --compose``,
#: planner_pkg.uav_node): in place of the two UAV_NODES, restarted as they are.
COMPOSED = StackNode("planner_pkg", "uav_node", "uav", restartable=True)
#: The names of the nodes a launcher restarts, and of those whose death ends the mission.
#: The simulator and the enemy node in one process (``uav-mpc launch --compose``,
#: uav_mpc_bringup.world_node): in place of the two, restarted as they are (never).
WORLD = StackNode("uav_mpc_bringup", "world_node", "world")
RESTARTABLE = tuple(n.name for n in (*NODES, COMPOSED) if n.restartable)
ESSENTIAL = tuple(n.name for n in NODES if not n.restartable)
#: How many times a launcher starts a restartable node again, and after what delay (s).
MAX_RESTARTS = 3
RESTART_DELAY_S = 1.0

#: Set by the launcher in its children's environment: the launcher's pid. A node started with it
#: asks the kernel for SIGTERM when its parent dies, so a killed launcher leaves no node behind;
#: the soak test finds a mission's processes by it.
LAUNCHER_PID_ENV = "UAV_MPC_LAUNCHER_PID"

#: The hostile traffic uav_mpc_bringup.intruder can send into a running stack (its module
#: docstring says what each one publishes), which the soak test cycles through.
ATTACKS = ("commands", "enemies", "status", "fixes", "junk")
