"""Messages of the enemy node: the platforms (uav_mpc.enemies.Platform) as ROS messages.

Pure functions of their arguments (no node). Positions and ranges in m, velocities in m/s, in
``map`` (ENU); stamps in ns of ROS time. The picture and the markers are set in place on
messages kept from step to step (the node publishes them at once, which serialises them):
building two markers per platform afresh is most of the node's work per step. The picture, sent
every step, is written as its CDR bytes (uav_mpc_ros.cdr).
"""

from __future__ import annotations

import numpy as np
from visualization_msgs.msg import Marker

from uav_mpc.enemies import Platform
from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc

#: Marker colours (r, g, b, a): a platform pursuing the UAV, and one not (yet) active.
ACTIVE_RGBA = (0.9, 0.1, 0.1, 0.35)
IDLE_RGBA = (0.9, 0.6, 0.1, 0.25)


def position(odom: np.ndarray) -> np.ndarray:
    """The UAV's position (2,) m of a true state's Odometry doubles (uav_mpc_ros.cdr.odometry)."""
    return np.array(odom[cdr.POSITION][:2], float)


def picture(stamp: int, platforms: list[Platform]) -> bytes:
    """The EnemyArray of the platforms at ``stamp``, one EnemyState each, in order, as its CDR
    bytes (uav_mpc_ros.cdr.enemy_array_bytes: written directly, a tenth of building and
    serialising the message each step)."""
    return cdr.enemy_array_bytes(stamp, ifc.FRAME, [
        (p.id, float(p.position[0]), float(p.position[1]), 0.0, float(p.velocity[0]),
         float(p.velocity[1]), 0.0, float(p.range), float(p.config.buffer), p.config.layer,
         bool(p.active), bool(p.mobile), float(p.reach_speed)) for p in platforms])


def markers(platforms: list[Platform]) -> list[Marker]:
    """A range disc and an id label per platform (stamp and state set by :func:`update`)."""
    out = []
    for i, p in enumerate(platforms):
        disc = Marker(ns="range", id=i, type=Marker.CYLINDER, action=Marker.ADD)
        disc.pose.orientation.w = 1.0
        label = Marker(ns="id", id=i, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text=p.id)
        label.pose.orientation.w = 1.0
        label.scale.z = 60.0
        label.color.r = label.color.g = label.color.b = label.color.a = 1.0
        out += [disc, label]
    return out


def update(markers: list[Marker], stamp: int, platforms: list[Platform]) -> list[Marker]:
    """The markers of :func:`markers` set, in place, to the platforms' positions, ranges and
    activity at ``stamp``."""
    header = ifc.header(stamp)
    for p, disc, label in zip(platforms, markers[::2], markers[1::2]):
        x, y = float(p.position[0]), float(p.position[1])
        disc.header = label.header = header
        disc.pose.position.x, disc.pose.position.y = x, y
        disc.scale.x = disc.scale.y = 2 * float(p.range)
        disc.scale.z = 1.0
        c = disc.color
        c.r, c.g, c.b, c.a = ACTIVE_RGBA if p.active else IDLE_RGBA
        label.pose.position.x, label.pose.position.y, label.pose.position.z = x, y, 20.0
    return markers
