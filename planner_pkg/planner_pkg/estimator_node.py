"""The Kalman estimator node ``/estimator``: uav_mpc.estimator.StateEstimator between the fixes and the planner.

When the mission starts (``/mission/status`` with step 0 RUNNING, stamp t_0) it resets the
filter to the scenario's initial state and publishes that prior as the estimate at t_0. Then,
for each position fix on ``/uav/position`` stamped t_{k+1}, it predicts with the increment of
the command the simulator applied from t_k (``/uav/accel_applied``, stamped t_k), fuses the fix
and publishes the estimate at t_{k+1} on ``/uav/estimate``: nav_msgs/Odometry with pose and twist
both in ``map`` (``child_frame_id`` map: the filter's states are map-frame position and velocity,
it has no heading) and their covariance blocks. Messages are paired by stamp, so the two inputs
may arrive in either order. The order is that of uav_mpc.simulation.simulate.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import AccelStamped, PointStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sim_pkg import interfaces as ifc
from uav_mpc.estimator import StateEstimator
from uav_mpc.model import NU
from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import initial_state
from uav_mpc_msgs.msg import MissionStatus


class EstimatorNode(Node):
    def __init__(self):
        super().__init__("estimator")
        ifc.Parameters(self).declare(ifc.scenario_param(read_only=True))
        self.scenario = load_scenario(self.get_parameter("scenario").value)
        self.filter: StateEstimator | None = None
        self.stamp = 0  # stamp (ns) of the current estimate
        self.u = np.zeros(NU)  # the command applied before self.stamp
        self.fixes: dict[int, np.ndarray] = {}  # stamp -> position fix (2,) m, not yet fused
        self.applied: dict[int, np.ndarray] = {}  # stamp -> command (2,) m/s^2 applied from that stamp
        self.pub = self.create_publisher(Odometry, ifc.ESTIMATE, ifc.STACK_QOS)
        self.create_subscription(MissionStatus, ifc.MISSION, self.on_mission, ifc.STACK_QOS)
        self.create_subscription(PointStamped, ifc.POSITION, self.on_fix, ifc.STACK_QOS)
        self.create_subscription(AccelStamped, ifc.APPLIED, self.on_applied, ifc.STACK_QOS)

    def on_mission(self, msg: MissionStatus) -> None:
        if msg.step != 0 or msg.state != MissionStatus.RUNNING:
            return
        s = self.scenario
        self.filter = StateEstimator(s.planner.dt, initial_state(s), s.noise.process_std, s.noise.measurement_std)
        self.stamp, self.u = ifc.stamp_ns(msg.header.stamp), np.zeros(NU)
        self.fixes = {k: v for k, v in self.fixes.items() if k > self.stamp}
        self.applied = {k: v for k, v in self.applied.items() if k >= self.stamp}
        self.publish()
        self.fuse()

    def on_fix(self, msg: PointStamped) -> None:
        self.fixes[ifc.stamp_ns(msg.header.stamp)] = np.array([msg.point.x, msg.point.y])
        self.fuse()

    def on_applied(self, msg: AccelStamped) -> None:
        self.applied[ifc.stamp_ns(msg.header.stamp)] = np.array([msg.accel.linear.x, msg.accel.linear.y])
        self.fuse()

    def fuse(self) -> None:
        """Fuse every fix whose preceding applied command is known, oldest first (A.1-A.5)."""
        while self.filter is not None and self.fixes:
            stamp = min(self.fixes)
            if stamp <= self.stamp:
                del self.fixes[stamp]
                continue
            if self.stamp not in self.applied:
                return  # wait for the command flown from self.stamp
            u = self.applied.pop(self.stamp)
            self.filter.predict(u - self.u)
            self.filter.update(self.fixes.pop(stamp), stamp * 1e-9)
            self.stamp, self.u = stamp, u
            self.publish()

    def publish(self) -> None:
        x, P = self.filter.x, self.filter.P
        msg = Odometry(header=ifc.header(self.stamp), child_frame_id=ifc.FRAME)
        msg.pose.pose.position.x, msg.pose.pose.position.y = float(x[0]), float(x[1])
        if np.hypot(x[2], x[3]) > 0:  # heading of the estimated velocity, for display only
            msg.pose.pose.orientation = ifc.yaw_quaternion(math.atan2(x[3], x[2]))
        else:
            msg.pose.pose.orientation.w = 1.0
        msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(x[2]), float(x[3])
        msg.pose.covariance = _cov6(P[0:2, 0:2])
        msg.twist.covariance = _cov6(P[2:4, 2:4])
        self.pub.publish(msg)


def _cov6(block: np.ndarray) -> np.ndarray:
    """A 2x2 (x, y) covariance block inside the row-major 6x6 of geometry_msgs *WithCovariance."""
    c = np.zeros((6, 6))
    c[:2, :2] = block
    return c.ravel()


def main() -> None:
    raise SystemExit(ifc.run_node(EstimatorNode))


if __name__ == "__main__":
    main()
