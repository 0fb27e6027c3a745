"""Messages of the planner and the estimator: core types to ROS messages and back.

Pure functions of their arguments (no node). Positions in m, velocities in m/s, accelerations
in m/s^2, all in ``map`` (ENU); stamps in ns of ROS time. The path and the markers are set in
place on a message kept from step to step (the node publishes it at once, which serialises
it): building N PoseStamped afresh each step is the largest message cost of the planner's
step. The command and the estimate, on the lockstep chain, and the status after the command
are written as their CDR bytes (uav_mpc_ros.cdr).
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path as PathMsg
from uav_mpc_msgs.msg import MissionTarget
from visualization_msgs.msg import Marker, MarkerArray

from uav_mpc.model import NU
from uav_mpc.planners import EnemyObservation, Plan
from uav_mpc.verdict import DIAGNOSTIC_KEY
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc

#: Diagnostics level of a plan's status (any other: ERROR).
LEVEL = {"optimal": DiagnosticStatus.OK, "deadline": DiagnosticStatus.WARN,
         "relaxed": DiagnosticStatus.WARN, "escape": DiagnosticStatus.WARN,
         "dash": DiagnosticStatus.OK}
#: Row-major indices of the (x, y) block in the 6x6 covariance of geometry_msgs *WithCovariance.
XY_OF_6X6 = [0, 1, 6, 7]

# --- the planner's inputs -------------------------------------------------------------------


def estimate_state(odom: np.ndarray) -> list[float]:
    """The planner's measured state [p_x, p_y, v_x, v_y] of an estimate (m, m/s), from its
    Odometry's doubles (uav_mpc_ros.cdr.odometry)."""
    p, v = odom[cdr.POSITION], odom[cdr.LINEAR]
    return [float(p[0]), float(p[1]), float(v[0]), float(v[1])]


def covariance(odom: np.ndarray) -> np.ndarray:
    """The (6, 6) covariance of the planner's state [p, v, u_prev] from an estimate's Odometry
    doubles (uav_mpc_ros.cdr.odometry).

    Position and velocity blocks from the (x, y) corners of the pose and twist covariances;
    Odometry carries no position-velocity cross terms, and u_prev is known (zero blocks).
    """
    P = np.zeros((6, 6))
    P[0:2, 0:2] = np.reshape(odom[cdr.POSE_COVARIANCE], (6, 6))[:2, :2]
    P[2:4, 2:4] = np.reshape(odom[cdr.TWIST_COVARIANCE], (6, 6))[:2, :2]
    return P


def observations(platforms: list[cdr.Platform], known=()
                 ) -> tuple[list[EnemyObservation], list[float]]:
    """The platforms of an enemy picture (uav_mpc_ros.cdr.enemy_array) as the planner sees them
    (the planning radius: range plus buffer), and their true ranges (m).

    ``known``: the scenario's platforms (uav_mpc.scenario.EnemyConfig); one of them (by id)
    is seen with its pursuit gain and top speed, which the picture does not carry, as
    uav_mpc.simulation.observe tells the headless planner (``along_plan`` keeps a dormant
    mobile platform's margins at its top speed). Without them a dormant pursuer counted as
    still, and the stack planned otherwise than headless from step 0.
    """
    by_id = {c.id: c for c in known}
    enemies = [
        EnemyObservation(
            e.id, np.array(e.position, float), e.range + e.buffer, e.reach_speed,
            *((by_id[e.id].pursuit_gain, by_id[e.id].speed_max) if e.id in by_id else ())
        )
        for e in platforms
    ]
    return enemies, [e.range for e in platforms]


def acceleration(linear: np.ndarray) -> list[float]:
    """The (x, y) acceleration (m/s^2) of an AccelStamped's linear (uav_mpc_ros.cdr.accel)."""
    return [float(linear[0]), float(linear[1])]


# --- the planner's outputs ------------------------------------------------------------------


def command(stamp: int, u) -> bytes:
    """The acceleration command u (2,) m/s^2 at ``stamp``: a geometry_msgs/AccelStamped's CDR
    bytes (uav_mpc_ros.cdr.accel_bytes: the simulator's step waits for it)."""
    return cdr.accel_bytes(stamp, ifc.FRAME, float(u[0]), float(u[1]))


def status(stamp: int, mode: str, plan: Plan, counts: tuple[int, int, int], clearance: float,
           stale: bool) -> bytes:
    """The PlannerStatus of ``plan`` (its command u (2,) m/s^2, status, cost, inputs (N, 2)) at
    ``stamp``, as its CDR bytes (uav_mpc_ros.cdr.planner_status_bytes).

    ``counts``: this process's (step, relaxed steps, fallback steps) so far; ``clearance`` m to
    the nearest true range; ``stale``: the fallback for stale inputs (no problem was posed: not
    ``infeasible``).
    """
    g = plan.v[:NU] if plan.v.size else np.zeros(NU)
    flags = (plan.status == "relaxed", plan.status in ("relaxed", "fallback") and not stale,
             plan.status == "fallback")
    return cdr.planner_status_bytes(
        stamp, ifc.FRAME, mode, plan.status, float(plan.solve_ms), float(plan.cost), flags,
        counts, plan.u, float(plan.slack), g, float(clearance), plan.inputs)


def plan_report(header, node: str, mode: str, plan: Plan, step: int,
                unsafe: bool) -> DiagnosticArray:
    """Diagnostics of a plan's (mode, solver status) from ``step``, and whether some step so
    far had no safe plan (``unsafe``, uav_mpc.verdict), from the node named ``node``."""
    return DiagnosticArray(header=header, status=[DiagnosticStatus(
        level=LEVEL.get(plan.status, DiagnosticStatus.ERROR),
        name="planner",
        hardware_id=node,
        message=f"{mode}: {plan.status} from step {step}",
        values=[KeyValue(key="solve_ms", value=f"{plan.solve_ms:.3f}"),
                KeyValue(key=DIAGNOSTIC_KEY, value=str(unsafe).lower())],
    )])


def stale_report(header, node: str, text: str, names: list[str]) -> DiagnosticArray:
    """The ERROR of stale inputs ``names`` (described by ``text``) from the node ``node``."""
    return DiagnosticArray(header=header, status=[DiagnosticStatus(
        level=DiagnosticStatus.ERROR,
        name="planner",
        hardware_id=node,
        message=text,
        values=[KeyValue(key="stale", value=", ".join(names))],
    )])


def target(stamp: int, position: np.ndarray, radius: float) -> MissionTarget:
    """A runtime goal: the target ``position`` (2,) m and its ``radius`` m, at ``stamp``."""
    return MissionTarget(header=ifc.header(stamp),
                         position=Point(x=float(position[0]), y=float(position[1])),
                         radius=float(radius))


def path(msg: PathMsg, header, path: np.ndarray, dt: float) -> PathMsg:
    """``msg`` set to the predicted ``path`` (N, 2) m, pose i stamped header + (i + 1) dt s.

    The poses are reused from step to step, as many as the path has, and set in place.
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


def marker_array() -> MarkerArray:
    """The planner's markers: a green line (the path) and a blue disc (the target)."""
    line = Marker(ns="path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.pose.orientation.w = 1.0
    line.scale.x = 8.0
    line.color.g = line.color.a = 1.0
    disc = Marker(ns="target", id=0, type=Marker.CYLINDER, action=Marker.ADD)
    disc.pose.orientation.w = 1.0
    disc.scale.z = 1.0
    disc.color.b = disc.color.a = 1.0
    return MarkerArray(markers=[line, disc])


def path_markers(msg: MarkerArray, stamp: int, path: np.ndarray, target: np.ndarray,
                 radius: float) -> MarkerArray:
    """``msg`` (from :func:`marker_array`) set to the ``path`` (N, 2) m as a line and the
    ``target`` (2,) m as a disc of ``radius`` m, at ``stamp``, in place."""
    line, disc = msg.markers
    line.header = disc.header = ifc.header(stamp)
    points(line.points, path)
    disc.pose.position.x, disc.pose.position.y = (float(c) for c in target)
    disc.scale.x = disc.scale.y = 2 * float(radius)
    return msg


def points(points: list, path: np.ndarray) -> None:
    """Set the list of geometry_msgs/Point ``points`` to the (n, 2) m ``path`` (z = 0), in
    place: as many points as the path has, the existing ones reused."""
    while len(points) < len(path):
        points.append(Point())
    del points[len(path):]
    for q, p in zip(points, path.tolist()):
        q.x, q.y = p[0], p[1]


# --- the estimator --------------------------------------------------------------------------


def fix(point: np.ndarray) -> np.ndarray:
    """The position fix (2,) m of a PointStamped's point (uav_mpc_ros.cdr.point)."""
    return np.array(point[:2], float)


def estimate(stamp: int, x: np.ndarray, P: np.ndarray) -> bytes:
    """The estimate ``x`` = [p (2,) m, v (2,) m/s, ...] with covariance ``P`` (6, 6) at ``stamp``
    as a nav_msgs/Odometry's CDR bytes (uav_mpc_ros.cdr.odometry_bytes): pose and twist in
    ``map``, the orientation the heading of the estimated velocity (for display only; 0 at
    rest), the (x, y) corners of the pose and twist covariances (row-major 6x6) the position
    and velocity blocks of ``P`` (m^2, (m/s)^2)."""
    px, py, vx, vy = (float(c) for c in x[:4])
    q = ifc.yaw_quaternion(math.atan2(vy, vx) if math.hypot(vx, vy) > 0 else 0.0)
    d = np.zeros(cdr.ODOMETRY_DOUBLES)
    d[cdr.POSITION.start:cdr.POSE_COVARIANCE.start] = px, py, 0.0, q.x, q.y, q.z, q.w
    d[cdr.POSE_COVARIANCE][XY_OF_6X6] = P[0:2, 0:2].ravel()
    d[cdr.LINEAR.start:cdr.LINEAR.start + 2] = vx, vy
    d[cdr.TWIST_COVARIANCE][XY_OF_6X6] = P[2:4, 2:4].ravel()
    return cdr.odometry_bytes(stamp, ifc.FRAME, ifc.FRAME, d)
