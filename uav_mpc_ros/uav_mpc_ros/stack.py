"""The stack as the contract states it: its nodes, their restart policy, what a launcher sets.

``uav-mpc launch`` (uav_mpc_bringup.launcher) and ``ros2 launch uav_mpc_bringup
mission.launch.py`` both start :data:`NODES` in this order and restart a restartable node that
dies at most :data:`MAX_RESTARTS` times; a node that is not restartable (its state cannot be
rebuilt from the latched topics) ends the mission when it dies.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class StackNode:
    """One node of the stack: its package, executable and node name, whether it restarts, and
    whether a lockstep launcher puts it on ``/clock`` (``use_sim_time``)."""

    package: str
    executable: str
    name: str
    restartable: bool = False
    on_clock: bool = False


#: The stack's nodes, in start order. The estimator and the planner rebuild their state from
#: the latched topics (planner_pkg); the simulator (true state, noise streams) and the enemy
#: node (the platforms) cannot. In lockstep only the planner runs on /clock (its timers and
#: the action's are of ROS time); the enemy node and the estimator take their time from their
#: inputs' stamps, so the simulator's /clock, first of every step, wakes neither of them
#: (each wake-up a few hundred us of CPU, with the step's own messages still to come).
NODES = (
    StackNode("sim_pkg", "sim_node", "sim"),
    StackNode("enemy_pkg", "enemy_node", "enemy"),
    StackNode("planner_pkg", "estimator_node", "estimator", restartable=True),
    StackNode("planner_pkg", "planner_node", "planner", restartable=True, on_clock=True),
)
#: A UAV's estimator and planner in one process (``uav-mpc launch --compose``,
#: planner_pkg.uav_node): in place of the two UAV_NODES, restarted as they are.
COMPOSED = StackNode("planner_pkg", "uav_node", "uav", restartable=True)
#: The simulator and the enemy node in one process (``uav-mpc launch --compose``,
#: uav_mpc_bringup.world_node): in place of the two, restarted as they are (never).
WORLD = StackNode("uav_mpc_bringup", "world_node", "world")
#: The names of the nodes a launcher restarts, and of those whose death ends the mission.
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

#: Fast DDS's ports for domain d are 7400 + 250 d + offset (offset < 250, RTPS well-known ports:
#: PB 7400, DG 250); the highest domain whose ports fit below 65536 is 232. Domain 0 is the
#: default of every ROS process started without an id: never picked.
DOMAINS = range(1, 233)
PORT_BASE, DOMAIN_GAIN = 7400, 250


def udp_ports() -> set[int]:
    """Local UDP ports bound on this machine (IPv4 and IPv6, from /proc/net/udp*)."""
    ports = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        ports.update(int(row.split()[1].rsplit(":", 1)[1], 16) for row in rows)
    return ports


def domain_in_use(domain: int, ports: set[int] | None = None) -> bool:
    """Whether a DDS participant on this host holds a port of ``domain``.

    ``ports``: the bound UDP ports to look in (default: :func:`udp_ports`, read now).
    """
    low = PORT_BASE + DOMAIN_GAIN * domain
    return any(low <= p < low + DOMAIN_GAIN for p in (udp_ports() if ports is None else ports))


def domain_id(first: int | None = None) -> str:
    """``ROS_DOMAIN_ID`` for a new stack: the environment's, else a domain no participant uses.

    The search starts at ``first`` (1 + this process's pid % 100 by default), so launchers
    started together rarely probe the same domain first; if every domain of :data:`DOMAINS` is
    in use, that first one. Stacks in one domain hear each other's topics: without this, two
    missions launched at once could mix (the second stack's scenario reaching the first's
    estimator).
    """
    if os.environ.get("ROS_DOMAIN_ID"):
        return os.environ["ROS_DOMAIN_ID"]
    first = 1 + os.getpid() % 100 if first is None else first
    order = [*range(first, DOMAINS.stop), *range(DOMAINS.start, first)]
    ports = udp_ports()
    return str(next((d for d in order if not domain_in_use(d, ports)), first))
