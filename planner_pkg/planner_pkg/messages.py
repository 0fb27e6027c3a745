"""Messages of the planner node: plans to ROS messages, estimates from them.

Pure functions of their arguments (no node): the status, diagnostics, path and markers of a
plan, the covariance of an estimate. The path and markers are set in place on a message kept
from step to step (serialised at once by ``publish``), as building N PoseStamped afresh each
step was the node's largest message cost.
"""

from __future__ import annotations

import array

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from uav_mpc_msgs.msg import PlannerStatus
from visualization_msgs.msg import Marker, MarkerArray

from uav_mpc.model import NU
from uav_mpc.planners import Plan
from uav_mpc.verdict import DIAGNOSTIC_KEY
from uav_mpc_ros import interfaces as ifc

#: Diagnostics level of a plan's status (any other: ERROR).
LEVEL = {"optimal": DiagnosticStatus.OK, "deadline": DiagnosticStatus.WARN,
         "relaxed": DiagnosticStatus.WARN, "escape": DiagnosticStatus.WARN}


def status(header, mode: str, plan: Plan, counts: tuple[int, int, int], clearance: float,
           stale: bool) -> PlannerStatus:
    """The PlannerStatus of ``plan`` (its command u (2,) m/s^2, status, cost, inputs (N, 2)).

    ``counts``: this process's (step, relaxed steps, fallback steps) so far; ``clearance`` m to
    the nearest true range; ``stale``: the fallback for stale inputs (no problem was posed: not
    ``infeasible``).
    """
    g = plan.v[:NU] if plan.v.size else np.zeros(NU)
    step, relaxed_steps, fallback_steps = counts
    return PlannerStatus(
        header=header,
        mode=mode,
        solver_status=plan.status,
        solve_time_ms=float(plan.solve_ms),
        cost=float(plan.cost),
        relaxed=plan.status == "relaxed",
        infeasible=plan.status in ("relaxed", "fallback") and not stale,
        fallback=plan.status == "fallback",
        step=step,
        relaxed_steps=relaxed_steps,
        fallback_steps=fallback_steps,
        first_input=[float(u) for u in plan.u],
        slack=float(plan.slack),
        first_decision=[float(v) for v in g],
        clearance=clearance,
        planned_inputs=doubles(plan.inputs),
    )


def diagnostic(mode: str, plan: Plan, step: int, unsafe: bool, node_name: str
               ) -> DiagnosticStatus:
    """The planner's diagnostics status from ``step`` on: its level, solve time and verdict
    (``no_safe_path``: whether some step so far had no safe plan, uav_mpc.verdict)."""
    return DiagnosticStatus(
        level=LEVEL.get(plan.status, DiagnosticStatus.ERROR),
        name="planner",
        hardware_id=node_name,
        message=f"{mode}: {plan.status} from step {step}",
        values=[KeyValue(key="solve_ms", value=f"{plan.solve_ms:.3f}"),
                KeyValue(key=DIAGNOSTIC_KEY, value=str(unsafe).lower())],
    )


def path_markers(msg: MarkerArray, stamp: int, path: np.ndarray, target: np.ndarray,
                  radius: float) -> MarkerArray:
    """``msg`` (from marker_array) set to the ``path`` (N, 2) m as a line and the ``target``
    (2,) m as a disc of ``radius`` m, at ``stamp``; reused from step to step, as the path is
    (path)."""
    line, disc = msg.markers
    line.header = disc.header = ifc.header(stamp)
    points(line.points, path)
    disc.pose.position.x, disc.pose.position.y = (float(c) for c in target)
    disc.scale.x = disc.scale.y = 2 * float(radius)
    return msg


def marker_array() -> MarkerArray:
    """The planner's markers: a green line (the path) and a blue disc (the target)."""
    line = Marker(ns="path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.pose.orientation.w = 1.0
    line.scale.x = 8.0
    line.color.g = line.color.a = 1.0
    target = Marker(ns="target", id=0, type=Marker.CYLINDER, action=Marker.ADD)
    target.pose.orientation.w = 1.0
    target.scale.z = 1.0
    target.color.b = target.color.a = 1.0
    return MarkerArray(markers=[line, target])


def points(points: list, path: np.ndarray) -> None:
    """Set the list of geometry_msgs/Point ``points`` to the (n, 2) m ``path`` (z = 0), in
    place: as many points as the path has, the existing ones reused."""
    while len(points) < len(path):
        points.append(Point())
    del points[len(path):]
    for q, p in zip(points, path.tolist()):
        q.x, q.y = p[0], p[1]


def covariance(msg: Odometry) -> np.ndarray:
    """The (6, 6) covariance of the planner's state [p, v, u_prev] from an estimate's Odometry.

    Position and velocity blocks from the (x, y) corners of the pose and twist covariances;
    Odometry carries no position-velocity cross terms, and u_prev is known (zero blocks).
    """
    P = np.zeros((6, 6))
    P[0:2, 0:2] = np.reshape(msg.pose.covariance, (6, 6))[:2, :2]
    P[2:4, 2:4] = np.reshape(msg.twist.covariance, (6, 6))[:2, :2]
    return P


def doubles(a) -> array.array:
    """An array of numbers as a float64[] field (rosidl keeps array.array('d') as it is)."""
    return array.array("d", np.ascontiguousarray(a, float).tobytes())


def path(msg: PathMsg, header, path: np.ndarray, dt: float) -> PathMsg:
    """``msg`` set to the predicted ``path`` (N, 2) m, pose i stamped header + (i + 1) dt.

    The poses are reused from step to step (publish serialises the message at once), as many
    as the path has, and set in place: building N PoseStamped afresh each step was the node's
    largest message cost.
    """
    stamp = ifc.stamp_ns(header.stamp)
    while len(msg.poses) < len(path):
        pose = PoseStamped(header=ifc.header(0))
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    del msg.poses[len(path):]
    msg.header = header
    for i, (pose, p) in enumerate(zip(msg.poses, path.tolist())):
        t = pose.header.stamp
        t.sec, t.nanosec = ifc.sec_nanosec(stamp + ifc.step_ns(i + 1, dt))
        pose.pose.position.x, pose.pose.position.y = p[0], p[1]
    return msg
