"""Messages the nodes reuse from step to step say what freshly built ones would (no DDS graph).

The planner's path and markers and the enemy node's markers are filled in place each step
instead of being built afresh; the enemy picture, the simulator's step messages, the estimate
(and the command) are written as their CDR bytes (uav_mpc_ros: the nodes' per-step message
cost); nodes have
their QoS event handlers removed (uav_mpc_ros.spinning.without_event_handlers); the launcher
reads the stamps it follows from the bytes (uav_mpc_ros.interfaces.header_stamp_ns).

Bytes are compared as :func:`.cdr.cdr` serialises them: ``serialize_message`` leaves the CDR
alignment gaps as the heap had them (the first test shows it), ``cdr`` zeroes them.
"""

import numpy as np
import rclpy
from geometry_msgs.msg import Point, Pose, PoseStamped, Vector3
from nav_msgs.msg import Path as PathMsg
from rclpy.event_handler import EventHandler
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from uav_mpc_msgs.msg import EnemyArray, EnemyState
from visualization_msgs.msg import Marker, MarkerArray

from enemy_pkg.messages import ACTIVE_RGBA, IDLE_RGBA
from enemy_pkg.messages import markers as _markers
from enemy_pkg.messages import picture as _picture
from enemy_pkg.messages import update as _update
from planner_pkg.messages import marker_array as _marker_array
from planner_pkg.messages import path as _path
from planner_pkg.messages import path_markers as _path_markers
from planner_pkg.messages import points as _points
from uav_mpc.enemies import DefenceSystem
from uav_mpc.scenario import load_scenario
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.spinning import without_event_handlers

from .cdr import cdr
from .conftest import SCENARIOS

DT = 0.2


def fresh_pose(p) -> Pose:
    pose = Pose(position=Point(x=float(p[0]), y=float(p[1])))
    pose.orientation.w = 1.0
    return pose


def fresh_path(stamp: int, path: np.ndarray) -> PathMsg:
    poses = [PoseStamped(header=ifc.header(stamp + ifc.step_ns(i + 1, DT)), pose=fresh_pose(p))
             for i, p in enumerate(path)]
    return PathMsg(header=ifc.header(stamp), poses=poses)


def fresh_picture(stamp: int, platforms) -> EnemyArray:
    return EnemyArray(header=ifc.header(stamp), enemies=[EnemyState(
        id=p.id, position=Point(x=float(p.position[0]), y=float(p.position[1])),
        velocity=Vector3(x=float(p.velocity[0]), y=float(p.velocity[1])), range=float(p.range),
        buffer=float(p.config.buffer), layer=p.config.layer, active=bool(p.active),
        mobile=bool(p.mobile), reach_speed=float(p.reach_speed)) for p in platforms])


def test_serialize_message_leaves_the_alignment_gaps_as_the_heap_had_them_cdr_zeroes_them():
    import ctypes

    libc = ctypes.CDLL(None)
    libc.malloc.restype, libc.free.argtypes = ctypes.c_void_p, [ctypes.c_void_p]
    markers = fresh_planner_markers(ifc.step_ns(3, DT), np.ones((4, 2)), (1.0, 2.0), 30.0)
    zeroed = cdr(markers)
    n = len(zeroed)
    gaps = {i for i, b in enumerate(zeroed) if b == 0}
    dirty = []
    for _ in range(20):  # heap chunks of the buffer's size, filled with 0xAB and freed
        chunks = [libc.malloc(n) for _ in range(16)]
        for c in chunks:
            ctypes.memset(c, 0xAB, n)
        for c in chunks:
            libc.free(c)
        heap = serialize_message(markers)
        assert len(heap) == n and cdr(markers) == zeroed
        assert all(heap[i] == zeroed[i] for i in range(n) if i not in gaps)
        dirty += [i for i in gaps if heap[i] == 0xAB]
    assert dirty, "serialize_message should have left some alignment gap as the heap had it"


def test_a_reused_path_serialises_exactly_like_a_fresh_one_as_the_horizon_grows_and_shrinks():
    rng = np.random.default_rng(1)
    msg = PathMsg()
    for k, n in enumerate((20, 20, 30, 10, 0, 5)):
        stamp = ifc.step_ns(k, DT)
        path = rng.uniform(-500, 500, (n, 2))
        assert cdr(_path(msg, ifc.header(stamp), path, DT)) == cdr(fresh_path(stamp, path))


def test_reused_path_points_are_the_path_as_it_grows_and_shrinks():
    rng = np.random.default_rng(2)
    points: list = []
    for n in (20, 20, 30, 10, 0, 5):
        path = rng.uniform(-500, 500, (n, 2))
        _points(points, path)
        assert points == [Point(x=float(x), y=float(y)) for x, y in path]


def fresh_planner_markers(stamp: int, path: np.ndarray, target, radius: float) -> MarkerArray:
    line = Marker(header=ifc.header(stamp), ns="path", id=0, type=Marker.LINE_STRIP,
                  action=Marker.ADD, points=[Point(x=float(x), y=float(y)) for x, y in path])
    line.pose.orientation.w = 1.0
    line.scale.x = 8.0
    line.color.g = line.color.a = 1.0
    disc = Marker(header=ifc.header(stamp), ns="target", id=0, type=Marker.CYLINDER,
                  action=Marker.ADD, pose=fresh_pose(target))
    disc.scale.x = disc.scale.y = 2 * radius
    disc.scale.z = 1.0
    disc.color.b = disc.color.a = 1.0
    return MarkerArray(markers=[line, disc])


def test_reused_planner_markers_serialise_like_fresh_ones_as_the_path_and_the_goal_change():
    rng = np.random.default_rng(3)
    msg = _marker_array()
    for k, n in enumerate((20, 30, 10, 0, 5)):
        stamp, path = ifc.step_ns(k, DT), rng.uniform(-500, 500, (n, 2))
        target, radius = rng.uniform(-500, 500, 2), float(rng.uniform(10, 60))
        assert cdr(_path_markers(msg, stamp, path, target, radius)) == (
            cdr(fresh_planner_markers(stamp, path, target, radius)))


def test_the_enemy_picture_written_as_bytes_is_a_fresh_messages_serialisation_along_a_flight():
    s = load_scenario(SCENARIOS / "thesis-7.1.yaml")
    defences = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
    uav = s.uav.position.copy()
    seen = set()
    for k in range(40):
        stamp = ifc.step_ns(k, DT)
        assert _picture(stamp, defences.platforms) == cdr(
            fresh_picture(stamp, defences.platforms))
        seen |= {bool(p.active) for p in defences.platforms}
        defences.step(uav, DT)
        uav += (s.target.position - uav) * 0.05  # towards the target, through the layers
    assert seen == {False, True}, "the flight should activate a layer"


def test_reused_enemy_markers_show_each_step_the_platforms_positions_ranges_and_activity():
    s = load_scenario(SCENARIOS / "thesis-7.1.yaml")
    defences = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
    markers = _markers(defences.platforms)
    uav = s.uav.position.copy()
    seen_active = False
    for k in range(40):
        stamp = ifc.step_ns(k, DT)
        out = _update(markers, stamp, defences.platforms)
        assert len(out) == 2 * len(defences.platforms)
        for p, disc, label in zip(defences.platforms, out[::2], out[1::2]):
            assert ifc.stamp_ns(disc.header.stamp) == ifc.stamp_ns(label.header.stamp) == stamp
            assert (disc.pose.position.x, disc.pose.position.y) == tuple(map(float, p.position))
            assert (label.pose.position.x, label.pose.position.y) == tuple(map(float, p.position))
            assert disc.scale.x == disc.scale.y == 2 * p.range
            rgba = (disc.color.r, disc.color.g, disc.color.b, disc.color.a)
            assert np.allclose(rgba, ACTIVE_RGBA if p.active else IDLE_RGBA)
            assert label.text == p.id
            seen_active |= bool(p.active)
        defences.step(uav, DT)
        uav += (s.target.position - uav) * 0.05  # towards the target, through the layers
    assert seen_active, "the flight should activate a layer, so that the colours change"


def test_a_node_without_event_handlers_keeps_its_endpoints_and_is_destroyed_cleanly():
    rclpy.init()
    try:
        node = rclpy.create_node("reused_messages_probe")
        pub = node.create_publisher(String, "/reused/chatter", 10)
        sub = node.create_subscription(String, "/reused/chatter", lambda m: None, 10)
        assert any(isinstance(w, EventHandler) for w in node.waitables)
        without_event_handlers(node)
        assert not any(isinstance(w, EventHandler) for w in node.waitables)
        assert pub in node.publishers and sub in node.subscriptions
        assert node.destroy_publisher(pub) and node.destroy_subscription(sub)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def fresh_estimate(stamp: int, x, P):
    import math

    from nav_msgs.msg import Odometry

    msg = Odometry(header=ifc.header(stamp), child_frame_id=ifc.FRAME)
    msg.pose.pose.position = Point(x=float(x[0]), y=float(x[1]))
    msg.pose.pose.orientation = ifc.yaw_quaternion(
        math.atan2(x[3], x[2]) if math.hypot(x[2], x[3]) > 0 else 0.0)
    msg.twist.twist.linear = Vector3(x=float(x[2]), y=float(x[3]))
    for cov, block in ((msg.pose.covariance, P[0:2, 0:2]), (msg.twist.covariance, P[2:4, 2:4])):
        cov[0], cov[1], cov[6], cov[7] = block.ravel()
    return msg


def test_the_estimate_written_as_bytes_is_a_fresh_odometrys_serialisation_at_rest_and_moving():
    from planner_pkg.messages import estimate as _estimate

    rng = np.random.default_rng(4)
    for k, x in enumerate((np.zeros(6), rng.normal(size=6) * 30, rng.normal(size=6))):
        P = rng.normal(size=(6, 6))
        assert _estimate(ifc.step_ns(k, DT), x, P) == cdr(fresh_estimate(ifc.step_ns(k, DT), x, P))


def test_the_launcher_reads_a_header_stamp_from_the_bytes_as_deserialising_would():
    import struct

    import pytest
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from uav_mpc_msgs.msg import MissionStatus

    for ns in (0, 1_500_000_000, -2_000_000_001, (2**31 - 1) * 10**9 + 999_999_999):
        for cls in (Odometry, EnemyArray, MissionStatus, PointStamped):
            msg = cls(header=ifc.header(ns))
            msg.header.frame_id = "a frame name of some length"
            assert ifc.header_stamp_ns(serialize_message(msg)) == ns
    assert ifc.header_stamp_ns(b"\x00\x00\x00\x00" + struct.pack(">iI", -3, 7)) == -3 * 10**9 + 7
    for bad in (b"\x00\x01\x00\x00\x01", b"\x00\x07\x00\x00" + bytes(8)):  # short; XCDR2
        with pytest.raises(ValueError):
            ifc.header_stamp_ns(bad)



def fresh_odometry(stamp: int, plant, along_heading: bool):
    from geometry_msgs.msg import Point
    from nav_msgs.msg import Odometry

    msg = Odometry(header=ifc.header(stamp), child_frame_id=ifc.BODY_FRAME)
    msg.pose.pose.position = Point(x=float(plant.position[0]), y=float(plant.position[1]),
                                   z=float(plant.altitude_m))
    msg.pose.pose.orientation = ifc.yaw_roll_quaternion(plant.heading,
                                                        np.radians(plant.roll_deg))
    v, c, sn = plant.velocity, np.cos(plant.heading), np.sin(plant.heading)
    msg.twist.twist.linear = (
        Vector3(x=plant.speed) if along_heading
        else Vector3(x=float(c * v[0] + sn * v[1]), y=float(-sn * v[0] + c * v[1])))
    return msg


def test_the_simulators_step_messages_written_as_bytes_are_fresh_ones_serialised_in_flight():
    from geometry_msgs.msg import Accel, AccelStamped, PointStamped
    from rosgraph_msgs.msg import Clock
    from uav_mpc_msgs.msg import MissionStatus

    from sim_pkg import messages as sim
    from uav_mpc.plant import UnicyclePlant

    plant = UnicyclePlant(np.array([10.0, -5.0]), np.array([11.1, 16.6]), wind=np.array([3, 1]))
    rng = np.random.default_rng(4)
    for k in range(12):
        stamp, u, p = ifc.step_ns(k, DT), rng.uniform(-20, 20, 2), rng.uniform(-900, 900, 2)
        along = k % 2 == 0  # the forward speed alone, then a crab's sideways speed too
        state, text = (0, "") if k < 11 else (1, "reached_target")
        fresh = (
            AccelStamped(header=ifc.header(stamp), accel=Accel(linear=Vector3(x=u[0], y=u[1]))),
            PointStamped(header=ifc.header(stamp), point=Point(x=p[0], y=p[1])),
            fresh_odometry(stamp, plant, along),
            MissionStatus(header=ifc.header(stamp), state=state, time_s=0.2 * k, step=k,
                          message=text),
            Clock(clock=ifc.to_stamp(stamp)))
        written = (sim.accel(stamp, u), sim.fix(stamp, p), sim.odometry(stamp, plant, along),
                   sim.mission_status(stamp, state, 0.2 * k, k, text), sim.clock(stamp))
        for data, built in zip(written, fresh):
            assert data == cdr(built), type(built).__name__
        plant.step(u, DT)
