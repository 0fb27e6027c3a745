"""Messages of the simulator: the true aircraft, the step's inputs and reports as ROS messages.

Pure functions of their arguments (no node). Positions in m, velocities in m/s, accelerations
in m/s^2, in ``map`` (ENU) unless said otherwise; stamps in ns of ROS time. The messages the
simulator publishes every step (``accel``, ``fix``, ``odometry``, ``mission_status``,
``clock``) can be given a message to set in place instead of building one (``msg``; the node
keeps one per topic, published at once, which serialises it): a fleet's simulator publishes
five per UAV and step, and a generated message's constructor builds its header, stamp and
vectors afresh, each importing its types again.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PointStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock as ClockMsg
from uav_mpc_msgs.msg import MissionStatus

from uav_mpc.gate import Rejections
from uav_mpc.plant import Plant
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import REJECTED_DIAGNOSTICS


def _stamped(msg, stamp: int):
    """``msg``, whose first field is a std_msgs/Header, stamped ``stamp`` in ``map``."""
    t = msg.header.stamp
    t.sec, t.nanosec = ifc.sec_nanosec(stamp)
    msg.header.frame_id = ifc.FRAME
    return msg


def accel(stamp: int, a, msg: AccelStamped | None = None) -> AccelStamped:
    """The acceleration ``a`` (2,) m/s^2 at ``stamp`` (``msg`` set in place, if given)."""
    msg = _stamped(AccelStamped() if msg is None else msg, stamp)
    msg.accel.linear.x, msg.accel.linear.y = float(a[0]), float(a[1])
    return msg


def acceleration(linear: np.ndarray) -> np.ndarray:
    """The (x, y) acceleration (2,) m/s^2 of a command's linear (uav_mpc_ros.cdr.accel)."""
    return np.array(linear[:2], float)


def clock(stamp: int, msg: ClockMsg | None = None) -> ClockMsg:
    """/clock at ``stamp`` (``msg`` set in place, if given)."""
    msg = ClockMsg() if msg is None else msg
    msg.clock.sec, msg.clock.nanosec = ifc.sec_nanosec(stamp)
    return msg


def fix(stamp: int, p, msg: PointStamped | None = None) -> PointStamped:
    """The position fix ``p`` (2,) m taken at ``stamp`` (``msg`` set in place, if given)."""
    msg = _stamped(PointStamped() if msg is None else msg, stamp)
    msg.point.x, msg.point.y, msg.point.z = float(p[0]), float(p[1]), 0.0
    return msg


def mission_status(stamp: int, state: int, t: float, k: int, text: str,
                   msg: MissionStatus | None = None) -> MissionStatus:
    """The mission's state at step ``k`` (time ``t`` s), with the end reason ``text``
    (``msg`` set in place, if given)."""
    msg = _stamped(MissionStatus() if msg is None else msg, stamp)
    msg.state, msg.time_s, msg.step, msg.message = state, t, k, text
    return msg


def odometry(stamp: int, plant: Plant, along_heading: bool,
             msg: Odometry | None = None) -> Odometry:
    """The true state of ``plant``: pose in map (z the altitude, the orientation yaw then roll:
    RViz shows the bank), twist in base_link (linear.x the signed forward speed, linear.y the
    sideways ground speed of a crab in wind; ``along_heading``: the forward speed alone, as for
    the unicycle in still air). ``msg``: set in place, if given (its covariances stay zero).
    """
    p, v, heading = plant.position, plant.velocity, plant.heading
    msg = _stamped(Odometry() if msg is None else msg, stamp)
    msg.child_frame_id = ifc.BODY_FRAME
    position = msg.pose.pose.position
    position.x, position.y, position.z = float(p[0]), float(p[1]), float(plant.altitude_m)
    msg.pose.pose.orientation = ifc.yaw_roll_quaternion(
        float(heading), math.radians(plant.roll_deg))
    linear = msg.twist.twist.linear
    if along_heading:
        linear.x, linear.y = float(plant.speed), 0.0
    else:
        c, sn = math.cos(heading), math.sin(heading)
        linear.x = float(c * v[0] + sn * v[1])
        linear.y = float(-sn * v[0] + c * v[1])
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
