"""Messages of the simulator: the true aircraft, the step's inputs and reports as ROS messages.

Pure functions of their arguments (no node). Positions in m, velocities in m/s, accelerations
in m/s^2, in ``map`` (ENU) unless said otherwise; stamps in ns of ROS time. The messages the
simulator publishes every step (``accel``, ``fix``, ``odometry``, ``mission_status``,
``clock``) are written as their CDR bytes (uav_mpc_ros.cdr, for the publishers' ``publish``):
a fleet's simulator publishes five per UAV and step, on the lockstep chain, and setting a
Python message for rclpy to convert and serialise cost 25-120 us each.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from uav_mpc.gate import Rejections
from uav_mpc.plant import Plant
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import REJECTED_DIAGNOSTICS


def accel(stamp: int, a) -> bytes:
    """The acceleration ``a`` (2,) m/s^2 at ``stamp``: a geometry_msgs/AccelStamped."""
    return cdr.accel_bytes(stamp, ifc.FRAME, float(a[0]), float(a[1]))


def acceleration(linear: np.ndarray) -> np.ndarray:
    """The (x, y) acceleration (2,) m/s^2 of a command's linear (uav_mpc_ros.cdr.accel)."""
    return np.array(linear[:2], float)


def clock(stamp: int) -> bytes:
    """/clock at ``stamp``: a rosgraph_msgs/Clock."""
    return cdr.clock_bytes(stamp)


def fix(stamp: int, p) -> bytes:
    """The position fix ``p`` (2,) m taken at ``stamp``: a geometry_msgs/PointStamped."""
    return cdr.point_bytes(stamp, ifc.FRAME, float(p[0]), float(p[1]))


def mission_status(stamp: int, state: int, t: float, k: int, text: str) -> bytes:
    """The mission's state at step ``k`` (time ``t`` s), with the end reason ``text``: a
    uav_mpc_msgs/MissionStatus."""
    return cdr.mission_status_bytes(stamp, ifc.FRAME, state, t, k, text)


def odometry(stamp: int, plant: Plant, along_heading: bool) -> bytes:
    """The true state of ``plant``, a nav_msgs/Odometry: pose in map (z the altitude, the
    orientation yaw then roll: RViz shows the bank), twist in base_link (linear.x the signed
    forward speed, linear.y the sideways ground speed of a crab in wind; ``along_heading``: the
    forward speed alone, as for the unicycle in still air); covariances zero.
    """
    p, v, heading = plant.position, plant.velocity, plant.heading
    q = ifc.yaw_roll_quaternion(float(heading), math.radians(plant.roll_deg))
    d = np.zeros(cdr.ODOMETRY_DOUBLES)
    d[cdr.POSITION] = float(p[0]), float(p[1]), float(plant.altitude_m)
    d[cdr.POSITION.stop:cdr.POSE_COVARIANCE.start] = q.x, q.y, q.z, q.w
    if along_heading:
        d[cdr.LINEAR.start] = float(plant.speed)
    else:
        c, sn = math.cos(heading), math.sin(heading)
        d[cdr.LINEAR.start:cdr.LINEAR.start + 2] = (float(c * v[0] + sn * v[1]),
                                                    float(-sn * v[0] + c * v[1]))
    return cdr.odometry_bytes(stamp, ifc.FRAME, ifc.BODY_FRAME, d)


def commands_report(stamp: int, node: str, level: int, text: str, k: int,
                    u: np.ndarray) -> DiagnosticArray:
    """The diagnostics of step ``k`` flown on the safe command ``u`` (2,) m/s^2, or of the first
    in time again (``level``, ``text``), from the node ``node``."""
    return DiagnosticArray(header=ifc.header(stamp), status=[DiagnosticStatus(
        level=level,
        name="sim: commands",
        message=text,
        hardware_id=node,
        values=[KeyValue(key="step", value=str(k)),
                KeyValue(key="command", value=f"{u[0]:.17g} {u[1]:.17g}")],
    )])


def rejections_report(stamp: int, node: str, text: str,
                      rejected: Rejections) -> DiagnosticArray:
    """The WARN of the commands refused so far: the ``total`` and one value per reason."""
    values = [KeyValue(key="total", value=str(rejected.total))] + [
        KeyValue(key=r, value=str(n)) for r, n in rejected.counts.items()]
    return DiagnosticArray(header=ifc.header(stamp), status=[DiagnosticStatus(
        level=DiagnosticStatus.WARN, name=REJECTED_DIAGNOSTICS, message=text,
        hardware_id=node, values=values)])
