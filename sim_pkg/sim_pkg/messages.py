"""Messages of the simulator: the true aircraft, the step's inputs and reports as ROS messages.

Pure functions of their arguments (no node). Positions in m, velocities in m/s, accelerations
in m/s^2, in ``map`` (ENU) unless said otherwise; stamps in ns of ROS time.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Point, PointStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock as ClockMsg
from uav_mpc_msgs.msg import MissionStatus

from uav_mpc.gate import Rejections
from uav_mpc.plant import Plant
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import REJECTED_DIAGNOSTICS


def point(p) -> Point:
    """The point (p_x, p_y, 0) m."""
    return Point(x=float(p[0]), y=float(p[1]), z=0.0)


def accel(stamp: int, a) -> AccelStamped:
    """The acceleration ``a`` (2,) m/s^2 at ``stamp``."""
    msg = AccelStamped(header=ifc.header(stamp))
    msg.accel.linear.x, msg.accel.linear.y = float(a[0]), float(a[1])
    return msg


def acceleration(msg: AccelStamped) -> np.ndarray:
    """The (x, y) acceleration (2,) m/s^2 of a command."""
    return np.array([msg.accel.linear.x, msg.accel.linear.y])


def clock(stamp: int) -> ClockMsg:
    """/clock at ``stamp``."""
    return ClockMsg(clock=ifc.to_stamp(stamp))


def fix(stamp: int, p) -> PointStamped:
    """The position fix ``p`` (2,) m taken at ``stamp``."""
    return PointStamped(header=ifc.header(stamp), point=point(p))


def mission_status(stamp: int, state: int, t: float, k: int, text: str) -> MissionStatus:
    """The mission's state at step ``k`` (time ``t`` s), with the end reason ``text``."""
    return MissionStatus(header=ifc.header(stamp), state=state, time_s=t, step=k, message=text)


def odometry(stamp: int, plant: Plant, along_heading: bool) -> Odometry:
    """The true state of ``plant``: pose in map (z the altitude, the orientation yaw then roll:
    RViz shows the bank), twist in base_link (linear.x the signed forward speed, linear.y the
    sideways ground speed of a crab in wind; ``along_heading``: the forward speed alone, as for
    the unicycle in still air).
    """
    p, v, heading = plant.position, plant.velocity, plant.heading
    msg = Odometry(header=ifc.header(stamp), child_frame_id=ifc.BODY_FRAME)
    msg.pose.pose.position = point((p[0], p[1]))
    msg.pose.pose.position.z = float(plant.altitude_m)
    msg.pose.pose.orientation = ifc.yaw_roll_quaternion(
        float(heading), math.radians(plant.roll_deg))
    if along_heading:
        msg.twist.twist.linear.x = float(plant.speed)
    else:
        c, sn = math.cos(heading), math.sin(heading)
        msg.twist.twist.linear.x = float(c * v[0] + sn * v[1])
        msg.twist.twist.linear.y = float(-sn * v[0] + c * v[1])
    return msg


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
