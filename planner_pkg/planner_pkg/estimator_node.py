"""The Kalman estimator node ``/estimator``: uav_mpc.estimator.StateEstimator.

It sits between the simulator's position fixes and the planner.

When the mission starts (``/mission/status`` with step 0 RUNNING, stamp t_0) it resets the
filter to the scenario's initial state and publishes that prior as the estimate at t_0. Then,
for each position fix on ``/uav/position`` stamped t_{k+1}, it predicts with the increment of
the command the simulator applied from t_k (``/uav/accel_applied``, stamped t_k), fuses the fix
and publishes the estimate at t_{k+1} on ``/uav/estimate``: nav_msgs/Odometry with pose and twist
both in ``map`` (``child_frame_id`` map: the filter's states are map-frame position and velocity,
it has no heading) and their covariance blocks. A fleet UAV's estimator (in ``/<id>``) publishes
the whole 6x6 covariance P just before, on ``uav/estimate_covariance``
(uav_mpc_msgs/EstimateCovariance: the position-velocity and previous-input terms Odometry has
no room for), which its planner plans with, as the headless fleet does. Messages are paired by
stamp, so the two inputs may arrive in either order, as in uav_mpc.simulation.simulate
(predict, then fuse).

Bad fixes: a fix with NaN/inf coordinates is skipped by StateEstimator.update with a warning,
and the estimate published for its stamp is the prediction alone (its covariance grows). A fix
off the mission's sample grid t_0 + k dt, or a second fix for a stamp, is dropped with a warning
(the first fix of a stamp counts). A fix stamped ahead waits for the fixes before it; if some
never come, it is fused after one prediction per command applied in between.

Joining a mission in progress (a restarted estimator): the topics are transient-local, so the
simulator's latched history arrives first, oldest first. If it still holds the status of step 0
(the mission is younger than the history depth) the filter starts from the prior at t_0 and
replays every fix since, which gives exactly the estimates it would have had. Otherwise it
starts from the two oldest consecutive fixes y_a, y_b (stamps t_a, t_b = t_a + dt) and the
command u_a applied between them (uav_mpc.estimator.two_fix_start: position y_b, velocity
(y_b - y_a)/dt + u_a dt/2, previous input u_a), the prior covariance of
uav_mpc.assumptions.INITIAL_COV, and replays the later fixes of the history up to the current
step. (The dead estimator's own latched estimates die with it, so there is no last estimate to
resume from.)

Bounded inputs: each input is a guarded subscription (uav_mpc_ros.guarded) that takes
only the simulator's messages (node ``source_sim``) within the guard's size and rate limits; at
most ``max_pending`` fixes and commands wait to be fused (the one stamped farthest ahead is
dropped). Drops are reported as a diagnostics WARN naming the topic and the limit, stamped with
the current estimate's t_k: in lockstep the node is not on /clock (uav_mpc_ros.stack.NODES).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, PointStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from uav_mpc_msgs.msg import EstimateCovariance, MissionStatus

from uav_mpc.estimator import StateEstimator, two_fix_start
from uav_mpc.gate import bounded_put
from uav_mpc.initial import initial_state
from uav_mpc.model import NU
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource
from uav_mpc_ros.spinning import run_node

from . import messages

PENDING = "beyond the waiting limit"  # drop reason of the estimator's own
STARTED = "step = 0"  # the content filter on /mission/status once t_0 is known (on_mission)
#: The node's parameters (uav_mpc_ros.interfaces.Param), declared in this order.
PARAMETERS = (ifc.scenario_param(owner=False), *guard_params(("sim",)))


class EstimatorNode(Node):
    def __init__(self):
        super().__init__("estimator")
        ifc.Parameters(self).declare(*PARAMETERS)
        self.source = ScenarioSource(self, self.get_parameter("scenario").value)
        self.scenario, _ = self.source.scenario()
        self.dt = self.scenario.planner.dt
        self.filter: StateEstimator | None = None
        self.t0: int | None = None  # stamp (ns) of the mission's step 0
        self.joined = False  # the first status heard was of a later step: start from the fixes
        self.stamp = 0  # stamp (ns) of the current estimate
        self.u = np.zeros(NU)  # the command applied before self.stamp
        self.fixes: dict[int, np.ndarray] = {}  # stamp -> position fix (2,) m, not yet fused
        # stamp -> command (2,) m/s^2 applied from that stamp
        self.applied: dict[int, np.ndarray] = {}
        self.pub = self.create_publisher(Odometry, ifc.ESTIMATE, ifc.STACK_QOS)
        #: a fleet UAV's: the whole covariance, which its planner waits for (planner_node)
        self.pub_cov = (None if self.source.fleet is None else self.create_publisher(
            EstimateCovariance, ifc.ESTIMATE_COVARIANCE, ifc.STACK_QOS))
        diagnostics = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, ifc.STACK_QOS)
        self.guard = Guard(self, diagnostics, "estimator", stamp=lambda: self.stamp)
        # the fixes and commands read from their bytes (uav_mpc_ros.cdr), not deserialised
        self.inputs = {t: self.guard.subscribe(c, t, cb, read=read) for t, c, cb, read in (
            (ifc.MISSION, MissionStatus, self.on_mission, None),
            (ifc.POSITION, PointStamped, self.on_fix, cdr.point),
            (ifc.APPLIED, AccelStamped, self.on_applied, cdr.accel))}
        for sub in self.inputs.values():
            sub.limit_texts[PENDING] = f"limit {self.guard.max_pending} waiting"

    def hold(self, topic: str, by_stamp: dict, stamp: int, value) -> None:
        """Keep an input until it is fused, within max_pending (else counted as dropped)."""
        if bounded_put(by_stamp, stamp, value, self.guard.max_pending) is not None:
            self.inputs[topic].drop(PENDING)

    def on_mission(self, msg: MissionStatus, info) -> None:
        """The mission's start (step 0), or the first status heard (joining): t_0. From then on
        only a step 0 is of use (the callback still checks): DDS drops the others, one per step,
        before they wake the node (:data:`STARTED`; a middleware without content filters still
        sends them)."""
        stamp = ifc.stamp_ns(msg.header.stamp)
        if self.t0 is None:
            self.inputs[ifc.MISSION].filter(STARTED)
        if msg.step == 0 and msg.state == MissionStatus.RUNNING:
            s = self.scenario
            self.filter = StateEstimator(
                self.dt, initial_state(s), s.noise.process_std, s.noise.measurement_std
            )
            self.t0, self.joined = stamp, False
            self.start(stamp, np.zeros(NU))
        elif self.t0 is None:
            self.t0, self.joined = stamp - ifc.step_ns(msg.step, self.dt), True
            self.get_logger().info(
                f"joined the mission at step {msg.step}: starting from the latched fixes"
            )
            self.fuse()

    def start(self, stamp: int, u: np.ndarray) -> None:
        """Start at stamp (u: the command applied before it): publish that estimate, fuse on."""
        self.stamp, self.u = stamp, u
        self.fixes = {k: v for k, v in self.fixes.items() if k > stamp}
        self.applied = {k: v for k, v in self.applied.items() if k >= stamp}
        self.publish()
        self.fuse()

    def on_fix(self, fix: tuple[int, np.ndarray], info) -> None:
        """A fix: its stamp and point (uav_mpc_ros.cdr.point)."""
        stamp, point = fix
        if stamp in self.fixes or (self.filter is not None and stamp == self.stamp):
            self.get_logger().warning(
                f"a second fix for t = {self.time(stamp)} s: dropped (the first one counts)"
            )
            return
        self.hold(ifc.POSITION, self.fixes, stamp, messages.fix(point))
        self.fuse()

    def on_applied(self, applied: tuple[int, np.ndarray], info) -> None:
        """The command applied: its stamp and linear acceleration (uav_mpc_ros.cdr.accel)."""
        stamp, linear = applied
        self.hold(ifc.APPLIED, self.applied, stamp, np.array(messages.acceleration(linear)))
        self.fuse()

    def time(self, stamp: int) -> str:
        """Mission time of a stamp (s) once step 0 is known, for messages."""
        return f"{(stamp - (self.t0 or 0)) * 1e-9:.9g}"

    def step_of(self, stamp: int) -> int | None:
        """k if stamp is the sample instant t_0 + k dt of the mission (k >= 0), else None."""
        k = round((stamp - self.t0) * 1e-9 / self.dt)
        return k if k >= 0 and stamp == self.t0 + ifc.step_ns(k, self.dt) else None

    def on_grid(self, by_stamp: dict) -> dict:
        """The entries of ``by_stamp`` on the sample grid, keyed by step k."""
        return {self.step_of(t): v for t, v in by_stamp.items() if self.step_of(t) is not None}

    def start_from_fixes(self) -> None:
        """Two-point start (uav_mpc.estimator.two_fix_start) from the latched fixes."""
        start = two_fix_start(self.on_grid(self.fixes), self.on_grid(self.applied), self.dt)
        if start is None:
            return  # no two consecutive fixes yet, or the command flown between them not yet
        ka, kb, x0 = start
        ta, tb = (self.t0 + ifc.step_ns(k, self.dt) for k in (ka, kb))
        s = self.scenario
        self.filter = StateEstimator(self.dt, x0, s.noise.process_std, s.noise.measurement_std)
        self.get_logger().info(
            f"started from the fixes at t = {self.time(ta)} and {self.time(tb)} s"
        )
        self.start(tb, self.applied[ta])

    def fuse(self) -> None:
        """Fuse the fixes in stamp order, each once the commands up to it are known (A.1-A.5).

        A fix some steps ahead of the estimate (the ones in between missing) is fused after as
        many predictions, one per applied command.
        """
        if self.filter is None and self.joined:
            self.start_from_fixes()
        while self.filter is not None and self.fixes:
            stamp = min(self.fixes)
            k = self.step_of(stamp)
            if stamp <= self.stamp or k is None:
                if stamp > self.stamp:
                    self.get_logger().warning(
                        f"a fix stamped t = {self.time(stamp)} s, off the sample grid: dropped"
                    )
                del self.fixes[stamp]
                continue
            between = [
                self.t0 + ifc.step_ns(j, self.dt) for j in range(self.step_of(self.stamp), k)
            ]
            if any(t not in self.applied for t in between):
                return  # wait for the commands flown until the fix
            for t in between:
                u = self.applied.pop(t)
                self.filter.predict(u - self.u)
                self.u = u
            if not self.filter.update(self.fixes.pop(stamp), stamp * 1e-9):
                self.get_logger().warning(
                    f"the fix for t = {self.time(stamp)} s is not finite: skipped, "
                    "the estimate is the prediction"
                )
            self.stamp = stamp
            self.publish()

    def publish(self) -> None:
        """The current estimate on /uav/estimate (its CDR bytes, planner_pkg.messages.estimate);
        a fleet UAV's whole covariance on uav/estimate_covariance before it (its bytes too)."""
        if self.pub_cov is not None:
            self.pub_cov.publish(cdr.estimate_covariance_bytes(self.stamp, ifc.FRAME,
                                                               self.filter.P))
        self.pub.publish(messages.estimate(self.stamp, self.filter.x, self.filter.P))


def main() -> None:
    raise SystemExit(run_node(EstimatorNode))


if __name__ == "__main__":
    main()
