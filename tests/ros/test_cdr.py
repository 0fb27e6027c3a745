"""uav_mpc_ros.cdr reads from a message's bytes the fields rclpy deserialises, and refuses bytes
that are not such a message."""

import numpy as np
import pytest
from geometry_msgs.msg import AccelStamped, PointStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String
from uav_mpc_msgs.msg import (
    EnemyArray,
    EnemyState,
    EstimateCovariance,
    FleetPlan,
    MissionStatus,
    PlannerStatus,
)

from uav_mpc_ros import cdr
from uav_mpc_ros import interfaces as ifc

RNG = np.random.default_rng(22)
#: frame ids of every length mod 8: each puts the doubles after them at another alignment
FRAMES = ["", "m", "map", "base_link", "ab", "abcd", "abcdefg", "abcdefgh", "uav1/odom"]


def stamped(msg, frame: str, ns: int):
    msg.header.frame_id, msg.header.stamp = frame, ifc.to_stamp(ns)
    return msg


@pytest.mark.parametrize("frame", FRAMES)
def test_an_odometry_reads_as_rclpy_deserialises_it(frame):
    msg = stamped(Odometry(child_frame_id=frame[::-1]), frame, 123_456_789_012)
    pose, twist = msg.pose, msg.twist
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = RNG.normal(size=3)
    o = pose.pose.orientation
    o.x, o.y, o.z, o.w = RNG.normal(size=4)
    pose.covariance = RNG.normal(size=36)
    twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z = RNG.normal(size=3)
    twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z = RNG.normal(size=3)
    twist.covariance = RNG.normal(size=36)
    stamp, d = cdr.odometry(serialize_message(msg))
    assert stamp == 123_456_789_012
    p, lin = pose.pose.position, twist.twist.linear
    assert list(d[cdr.POSITION]) == [p.x, p.y, p.z]
    assert list(d[3:7]) == [o.x, o.y, o.z, o.w]
    assert list(d[cdr.POSE_COVARIANCE]) == list(pose.covariance)
    assert list(d[cdr.LINEAR]) == [lin.x, lin.y, lin.z]
    assert list(d[cdr.TWIST_COVARIANCE]) == list(twist.covariance)


@pytest.mark.parametrize("frame", FRAMES)
def test_an_acceleration_and_a_point_read_as_rclpy_deserialises_them(frame):
    a = stamped(AccelStamped(), frame, 7)
    a.accel.linear.x, a.accel.linear.y, a.accel.linear.z = RNG.normal(size=3)
    a.accel.angular.x = 5.0
    stamp, v = cdr.accel(serialize_message(a))
    assert stamp == 7 and list(v) == [a.accel.linear.x, a.accel.linear.y, a.accel.linear.z]
    p = stamped(PointStamped(), frame, -3)
    p.point.x, p.point.y, p.point.z = RNG.normal(size=3)
    stamp, v = cdr.point(serialize_message(p))
    assert stamp == -3 and list(v) == [p.point.x, p.point.y, p.point.z]


@pytest.mark.parametrize("n", [0, 1, 7, 20])
def test_an_enemy_picture_reads_as_rclpy_deserialises_it(n):
    enemies = []
    for i in range(n):
        e = EnemyState(id="e" * (i % 9), range=float(RNG.uniform(50, 500)),
                       buffer=float(RNG.uniform(0, 20)), layer=i % 3, active=bool(i % 2),
                       mobile=bool(i % 3), reach_speed=float(RNG.uniform(0, 30)))
        e.position.x, e.position.y, e.position.z = RNG.normal(size=3) * 1000
        e.velocity.x, e.velocity.y = RNG.normal(size=2)
        enemies.append(e)
    msg = stamped(EnemyArray(enemies=enemies), "map", 10**9)
    stamp, platforms = cdr.enemy_array(serialize_message(msg))
    assert stamp == 10**9 and len(platforms) == n
    for e, p in zip(enemies, platforms):
        assert p.id == e.id and list(p.position) == [e.position.x, e.position.y]
        assert (p.range, p.buffer, p.reach_speed) == (e.range, e.buffer, e.reach_speed)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("n", [0, 1, 2, 40])
def test_a_plan_reads_as_rclpy_deserialises_it(frame, n):
    msg = stamped(PlannerStatus(mode=frame[::-1], solver_status="optimal" + frame), frame, 99)
    msg.solve_time_ms, msg.cost, msg.relaxed, msg.step = 1.5, -2.0, True, 7
    msg.first_input, msg.first_decision = list(RNG.normal(size=n % 3)), list(RNG.normal(size=n))
    msg.slack, msg.clearance = 0.25, 31.0
    msg.planned_inputs = list(RNG.normal(size=n))
    stamp, u = cdr.planner_status(serialize_message(msg))
    assert stamp == 99 and list(u) == list(msg.planned_inputs)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("n", [0, 1, 21])
def test_a_fleet_plan_reads_as_rclpy_deserialises_it(frame, n):
    msg = stamped(FleetPlan(plan_time_s=12.25, path_xy=list(RNG.normal(size=2 * n) * 1e3),
                            remaining_m=float("nan") if n == 1 else 3456.5,
                            agreed_arrival_s=float(RNG.uniform(0, 500))), frame, 5 * 10**8)
    plan = cdr.fleet_plan(serialize_message(msg))
    assert plan.stamp == 5 * 10**8 and plan.plan_time_s == msg.plan_time_s
    assert list(plan.path_xy) == list(msg.path_xy)
    assert plan.agreed_arrival_s == msg.agreed_arrival_s
    assert plan.remaining_m == msg.remaining_m or np.isnan(msg.remaining_m)
    assert np.isnan(plan.remaining_m) == np.isnan(msg.remaining_m)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("n", [0, 1, 21])
def test_a_fleet_plan_written_as_bytes_deserialises_as_rclpy_reads_it(frame, n):
    path = RNG.normal(size=(n, 2)) * 1e3
    data = cdr.fleet_plan_bytes(10**9 + 1, frame, 7.5, path, 12.0, float("nan"))
    msg = deserialize_message(data, FleetPlan)
    assert ifc.stamp_ns(msg.header.stamp) == 10**9 + 1 and msg.header.frame_id == frame
    assert msg.plan_time_s == 7.5 and list(msg.path_xy) == list(path.ravel())
    assert msg.remaining_m == 12.0 and np.isnan(msg.agreed_arrival_s)
    assert len(data) == len(serialize_message(msg))  # no byte more or less than rclpy's


def test_a_covariance_reads_as_rclpy_deserialises_it():
    P = RNG.normal(size=(6, 6))
    msg = stamped(EstimateCovariance(covariance=list(P.ravel())), "map", 42)
    stamp, read = cdr.estimate_covariance(serialize_message(msg))
    assert stamp == 42 and read.shape == (6, 6) and (read == P).all()


def test_a_covariance_written_as_bytes_deserialises_as_rclpy_reads_it():
    P = RNG.normal(size=(6, 6))
    data = cdr.estimate_covariance_bytes(10**9 + 7, "map", P)
    msg = deserialize_message(data, EstimateCovariance)
    assert ifc.stamp_ns(msg.header.stamp) == 10**9 + 7 and msg.header.frame_id == "map"
    assert list(msg.covariance) == list(P.ravel())
    assert len(data) == len(serialize_message(msg))
    with pytest.raises(ValueError, match="6, 6"):
        cdr.estimate_covariance_bytes(0, "map", P[:3])


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("text", ["", "reached_target", "abc"])
def test_a_mission_status_reads_as_rclpy_deserialises_it(frame, text):
    msg = stamped(MissionStatus(state=MissionStatus.TIMEOUT, time_s=12.6, step=63, message=text),
                  frame, 12_600_000_000)
    assert cdr.mission_status(serialize_message(msg)) == (
        12_600_000_000, MissionStatus.TIMEOUT, 12.6, 63, text)


def test_bytes_of_another_layout_under_the_plans_type_are_refused():
    with pytest.raises(ValueError):
        cdr.planner_status(serialize_message(String(data="not a plan")))


@pytest.mark.parametrize("read,msg", [
    (cdr.odometry, Odometry()), (cdr.accel, AccelStamped()), (cdr.point, PointStamped()),
    (cdr.enemy_array, EnemyArray(enemies=[EnemyState(id="e1")])),
    (cdr.planner_status, PlannerStatus(planned_inputs=[1.0, 2.0])),
    (cdr.fleet_plan, FleetPlan(path_xy=[1.0, 2.0])), (cdr.estimate_covariance,
                                                       EstimateCovariance()),
    (cdr.mission_status, MissionStatus(message="max_time"))])
def test_bytes_too_short_for_the_message_are_refused(read, msg):
    data = serialize_message(msg)
    read(data)
    for cut in (0, 3, 11, 13, len(data) // 2, len(data) - 1):
        with pytest.raises(ValueError):
            read(data[:cut])


def test_a_count_or_a_length_beyond_the_bytes_is_refused():
    data = bytearray(serialize_message(stamped(EnemyArray(), "", 0)))
    data[-4:] = (10**6).to_bytes(4, "little")  # the platforms' count
    with pytest.raises(ValueError, match="elements"):
        cdr.enemy_array(bytes(data))
    data = bytearray(serialize_message(stamped(Odometry(), "", 0)))
    data[12:16] = (10**6).to_bytes(4, "little")  # the frame id's length
    with pytest.raises(ValueError, match="string"):
        cdr.odometry(bytes(data))


# --- written: the bytes rmw serialises a fresh message into ---------------------------------


def zeroed(msg) -> bytes:
    from .cdr import cdr

    return cdr(msg)


@pytest.mark.parametrize("frame", FRAMES)
def test_stamped_accelerations_points_and_odometry_are_written_as_rmw_serialises_them(frame):
    from geometry_msgs.msg import Quaternion

    ns = 123_456_789_012
    ax, ay = RNG.normal(size=2)
    a = stamped(AccelStamped(), frame, ns)
    a.accel.linear.x, a.accel.linear.y = ax, ay
    assert cdr.accel_bytes(ns, frame, ax, ay) == zeroed(a)
    x, y, z = RNG.normal(size=3)
    p = stamped(PointStamped(), frame, ns)
    p.point.x, p.point.y, p.point.z = x, y, z
    assert cdr.point_bytes(ns, frame, x, y, z) == zeroed(p)
    d = RNG.normal(size=cdr.ODOMETRY_DOUBLES)
    o = stamped(Odometry(child_frame_id=frame[::-1]), frame, ns)
    pose, twist = o.pose, o.twist
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = d[cdr.POSITION]
    pose.pose.orientation = Quaternion(x=d[3], y=d[4], z=d[5], w=d[6])
    pose.covariance = d[cdr.POSE_COVARIANCE]
    twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z = d[cdr.LINEAR]
    twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z = d[46:49]
    twist.covariance = d[cdr.TWIST_COVARIANCE]
    assert cdr.odometry_bytes(ns, frame, frame[::-1], d) == zeroed(o)
    with pytest.raises(ValueError, match="85 doubles"):
        cdr.odometry_bytes(ns, frame, frame, d[:-1])


@pytest.mark.parametrize("text", ["", "r", "reached_target", "max_time", "abcdefg"])
@pytest.mark.parametrize("frame", FRAMES[:4])
def test_a_mission_status_is_written_as_rmw_serialises_it(frame, text):
    msg = stamped(MissionStatus(state=MissionStatus.REACHED_TARGET, time_s=91.4, step=457,
                                message=text), frame, -1_500_000_001)
    assert cdr.mission_status_bytes(-1_500_000_001, frame, MissionStatus.REACHED_TARGET, 91.4,
                                    457, text) == zeroed(msg)


@pytest.mark.parametrize("ns", [0, 1, 1_500_000_000, -2_000_000_001, (2**31 - 1) * 10**9])
def test_the_clock_is_written_as_rmw_serialises_it(ns):
    from rosgraph_msgs.msg import Clock

    assert cdr.clock_bytes(ns) == zeroed(Clock(clock=ifc.to_stamp(ns)))


@pytest.mark.parametrize("frame", FRAMES[:4])
@pytest.mark.parametrize("n", [0, 1, 2, 40])
def test_a_planner_status_is_written_as_rmw_serialises_it_and_reads_back(frame, n):
    first_input, first_decision = RNG.normal(size=2), RNG.normal(size=n % 3)
    planned = RNG.normal(size=n)
    msg = stamped(PlannerStatus(
        mode=frame[::-1], solver_status="relaxed" + frame, solve_time_ms=1.5, cost=-2.0,
        relaxed=True, infeasible=bool(n % 2), fallback=False, step=7, relaxed_steps=3,
        fallback_steps=n, first_input=list(first_input), slack=0.25,
        first_decision=list(first_decision), clearance=31.0, planned_inputs=list(planned)),
        frame, 99)
    data = cdr.planner_status_bytes(
        99, frame, frame[::-1], "relaxed" + frame, 1.5, -2.0, (True, bool(n % 2), False),
        (7, 3, n), first_input, 0.25, first_decision, 31.0, planned)
    assert data == zeroed(msg)
    assert cdr.planner_status(data)[0] == 99
    assert list(cdr.planner_status(data)[1]) == list(planned)
