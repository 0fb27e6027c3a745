"""A UAV's estimator and planner in one process: ``ros2 run planner_pkg uav_node``.

The two nodes (``estimator`` and ``planner``, the names, parameters and topics they have in
processes of their own) are built in this order and spun by one executor
(uav_mpc_ros.spinning.run_node), as a ROS 2 component container holds several nodes: their
messages still go through DDS (Fast DDS hands a sample to a reader of the same participant
without the shared-memory transport), and the process wakes for both. ``uav-mpc launch
SCENARIO --compose`` starts one (a fleet: one per UAV) instead of two processes (docs/fleet.md:
ten UAVs in lockstep, about 1 ms of CPU less per UAV and step). Give each node its parameters as
``-p`` for both (each takes those it declares) or in a parameters file by node name.

BLAS runs single-threaded in this process, as in the planner's own (planner_pkg.planner_node).
"""

from __future__ import annotations

from uav_mpc.threads import pin_blas
from uav_mpc_ros.spinning import run_node

from .estimator_node import EstimatorNode
from .planner_node import PlannerNode


def main() -> None:
    pin_blas(1)
    raise SystemExit(run_node(EstimatorNode, None, PlannerNode))


if __name__ == "__main__":
    main()
