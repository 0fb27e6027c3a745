"""The fields a node needs of the stack's largest per-step messages, read from their CDR bytes.

rclpy's ``deserialize_message`` builds every nested message as a Python object: an Odometry
took 105-320 us and an EnemyArray of 7 platforms 135-380 us (quiet to loaded machine), each
step, on the lockstep chain (the planner waits for both). Read here with ``struct`` and
``numpy.frombuffer`` (a few us), from the same bytes a guarded subscription takes
(uav_mpc_ros.guarded, ``read``). The layout is XCDR1, what rmw serialises ROS messages as
(:func:`.interfaces.header_stamp_ns`): each field aligned to its size from the data's start
(the byte after the 4-byte encapsulation), a string as a uint32 length (with its NUL) and its
bytes, a sequence as a uint32 count and its elements. Every reader reads every field and
raises ValueError for bytes that are not such a message (too short, a count or a length beyond
the bytes), which the guard drops as malformed, as it does bytes rclpy cannot deserialise.

The messages a node publishes every step on the lockstep chain are written the other way, as
their CDR bytes (:class:`Writer`, every alignment gap zero), for a publisher's ``publish``
(it takes bytes as they are): setting a Python message and publishing it (rclpy converts it
to its C message, rmw serialises that) took 80-120 us for an Odometry and 25-30 us for an
AccelStamped on a loaded machine, the bytes about 5 us.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

from .interfaces import header_stamp_ns

#: Doubles of an Odometry after its header and child frame: pose position (3), orientation (4),
#: pose covariance (36, row-major 6x6), twist linear (3), angular (3), twist covariance (36).
ODOMETRY_DOUBLES = 85
POSITION, POSE_COVARIANCE = slice(0, 3), slice(7, 43)  # of the odometry's doubles
LINEAR, TWIST_COVARIANCE = slice(43, 46), slice(49, 85)


class Reader:
    """A cursor over one message's CDR bytes, just past its header (stamp and frame_id)."""

    def __init__(self, data: bytes):
        self.stamp = header_stamp_ns(data)  # checks the encapsulation
        self.data, self.order = data, "<" if data[1] else ">"
        self.o = 12
        self.string()  # the header's frame_id

    def align(self, size: int) -> None:
        self.o += -(self.o - 4) % size

    def unpack(self, fmt: str, size: int) -> tuple:
        """The next fields of ``fmt`` (aligned to ``size``, the first field's size)."""
        return self.unpack_struct(struct.Struct(self.order + fmt), size)

    def unpack_struct(self, fields: struct.Struct, size: int) -> tuple:
        """The next ``fields`` (of this message's byte order, aligned to ``size``)."""
        self.align(size)
        try:
            out = fields.unpack_from(self.data, self.o)
        except struct.error as exc:
            raise ValueError(f"{len(self.data)} bytes: too short ({exc})") from None
        self.o += fields.size
        return out

    def doubles(self, n: int) -> np.ndarray:
        """The next ``n`` float64, aligned (a read-only view of the bytes)."""
        self.align(8)
        if self.o + 8 * n > len(self.data):
            raise ValueError(f"{len(self.data)} bytes: too short for {n} doubles at {self.o}")
        out = np.frombuffer(self.data, self.order + "f8", n, self.o)
        self.o += 8 * n
        return out

    def string(self) -> str:
        (n,) = self.unpack("I", 4)
        if self.o + n > len(self.data):
            raise ValueError(f"{len(self.data)} bytes: a string of {n} bytes at {self.o}")
        text = self.data[self.o:self.o + max(n - 1, 0)].decode()  # without its NUL
        self.o += n
        return text

    def sequence(self) -> np.ndarray:
        """The next float64[] (a read-only view of the bytes)."""
        return self.doubles(self.count(8))

    def count(self, least_bytes: int) -> int:
        """A sequence's length, each element at least ``least_bytes`` long."""
        (n,) = self.unpack("I", 4)
        if n * least_bytes > len(self.data) - self.o:
            raise ValueError(f"{len(self.data)} bytes: too short for {n} elements")
        return n


def odometry(data: bytes) -> tuple[int, np.ndarray]:
    """A nav_msgs/Odometry's stamp (ns) and its :data:`ODOMETRY_DOUBLES` doubles (in order:
    position, orientation, pose covariance, twist linear, angular, twist covariance: the
    slices :data:`POSITION` ...)."""
    r = Reader(data)
    r.string()  # child_frame_id
    return r.stamp, r.doubles(ODOMETRY_DOUBLES)


def accel(data: bytes) -> tuple[int, np.ndarray]:
    """A geometry_msgs/AccelStamped's stamp (ns) and linear acceleration (3,) (the angular read
    too: the whole message is there)."""
    r = Reader(data)
    return r.stamp, r.doubles(6)[:3]


def point(data: bytes) -> tuple[int, np.ndarray]:
    """A geometry_msgs/PointStamped's stamp (ns) and point (3,)."""
    r = Reader(data)
    return r.stamp, r.doubles(3)


def planner_status(data: bytes) -> tuple[int, np.ndarray]:
    """A uav_mpc_msgs/PlannerStatus's stamp (ns) and planned_inputs (2N,) m/s^2 (every field
    read: bytes of another layout raise ValueError)."""
    r = Reader(data)
    r.string(), r.string()  # mode, solver_status
    r.doubles(2)  # solve_time_ms, cost
    r.unpack("3B", 1)  # relaxed, infeasible, fallback
    r.unpack("3I", 4)  # step, relaxed_steps, fallback_steps
    r.sequence()  # first_input
    r.doubles(1)  # slack
    r.sequence()  # first_decision
    r.doubles(1)  # clearance
    return r.stamp, r.sequence()


class Status(NamedTuple):
    """A uav_mpc_msgs/MissionStatus: its stamp (ns), state, time_s (s), step and message."""

    stamp: int
    state: int
    time_s: float
    step: int
    message: str


def mission_status(data: bytes) -> Status:
    """A uav_mpc_msgs/MissionStatus read from its bytes."""
    r = Reader(data)
    (state,) = r.unpack("B", 1)
    (time_s,) = r.unpack("d", 8)
    (step,) = r.unpack("I", 4)
    return Status(r.stamp, state, time_s, step, r.string())


class Platform(NamedTuple):
    """One uav_mpc_msgs/EnemyState: position (x, y) m, ranges m, reach speed m/s."""

    id: str
    position: tuple[float, float]  # m
    range: float
    buffer: float
    reach_speed: float


#: A uav_mpc_msgs/EnemyState after its id (aligned to 8): position, velocity (3 + 3), range,
#: buffer; layer, active, mobile (uint8, bool, bool); 5 bytes to reach_speed's alignment.
ENEMY_STATE = "8d3B5xd"


def enemy_array(data: bytes) -> tuple[int, list[Platform]]:
    """A uav_mpc_msgs/EnemyArray's stamp (ns) and platforms."""
    r = Reader(data)
    state = struct.Struct(r.order + ENEMY_STATE)
    out = []
    for _ in range(r.count(4 + state.size)):
        name = r.string()
        x, y, _, _, _, _, rng, buffer, _, _, _, reach = r.unpack_struct(state, 8)
        out.append(Platform(name, (x, y), rng, buffer, reach))
    return r.stamp, out


class Writer:
    """A message's little-endian CDR bytes, field by field, every alignment gap zero: the
    encapsulation, then a std_msgs/Header (``stamp`` ns, ``frame_id``)."""

    def __init__(self, stamp: int, frame_id: str):
        self.data = bytearray(b"\x00\x01\x00\x00")
        self.pack("iI", 4, *divmod(stamp, 1_000_000_000))
        self.string(frame_id)

    def align(self, size: int) -> None:
        self.data += bytes(-(len(self.data) - 4) % size)

    def pack(self, fmt: str, size: int, *values) -> None:
        """``values`` as ``fmt``, aligned to ``size`` (the first field's size)."""
        self.align(size)
        self.data += struct.pack("<" + fmt, *values)

    def string(self, text: str) -> None:
        raw = text.encode()
        self.pack("I", 4, len(raw) + 1)
        self.data += raw + b"\x00"

    def doubles(self, values) -> None:
        """float64 values (a fixed-size array's or a struct's fields), aligned."""
        self.align(8)
        self.data += np.ascontiguousarray(values, "<f8").tobytes()

    def sequence(self, values) -> None:
        """A float64[]: its count, then its values, aligned (as Fast CDR aligns them, also when
        there are none)."""
        values = np.ascontiguousarray(values, "<f8").ravel()
        self.pack("I", 4, values.size)
        self.doubles(values)


def enemy_array_bytes(stamp: int, frame_id: str, states: list[tuple]) -> bytes:
    """A uav_mpc_msgs/EnemyArray's CDR bytes (what rmw serialises, its gaps zero): one EnemyState
    per ``states`` row (id, position x, y, z, velocity x, y, z, range, buffer, layer, active,
    mobile, reach_speed), for a publisher's ``publish`` (it takes bytes as they are)."""
    w = Writer(stamp, frame_id)
    w.pack("I", 4, len(states))
    for name, *fields in states:
        w.string(name)
        w.pack(ENEMY_STATE, 8, *fields)
    return bytes(w.data)


def accel_bytes(stamp: int, frame_id: str, ax: float, ay: float) -> bytes:
    """A geometry_msgs/AccelStamped's CDR bytes: linear (ax, ay, 0) m/s^2, angular zero."""
    w = Writer(stamp, frame_id)
    w.pack("6d", 8, ax, ay, 0.0, 0.0, 0.0, 0.0)
    return bytes(w.data)


def point_bytes(stamp: int, frame_id: str, x: float, y: float, z: float = 0.0) -> bytes:
    """A geometry_msgs/PointStamped's CDR bytes."""
    w = Writer(stamp, frame_id)
    w.pack("3d", 8, x, y, z)
    return bytes(w.data)


def odometry_bytes(stamp: int, frame_id: str, child_frame_id: str, doubles: np.ndarray
                   ) -> bytes:
    """A nav_msgs/Odometry's CDR bytes from its :data:`ODOMETRY_DOUBLES` doubles, in the order
    :func:`odometry` reads them (the slices :data:`POSITION` ...)."""
    if np.shape(doubles) != (ODOMETRY_DOUBLES,):
        raise ValueError(f"an Odometry has {ODOMETRY_DOUBLES} doubles, not {np.shape(doubles)}")
    w = Writer(stamp, frame_id)
    w.string(child_frame_id)
    w.doubles(doubles)
    return bytes(w.data)


def mission_status_bytes(stamp: int, frame_id: str, state: int, time_s: float, step: int,
                         message: str) -> bytes:
    """A uav_mpc_msgs/MissionStatus's CDR bytes."""
    w = Writer(stamp, frame_id)
    w.pack("B", 1, state)
    w.pack("d", 8, time_s)
    w.pack("I", 4, step)
    w.string(message)
    return bytes(w.data)


def clock_bytes(stamp: int) -> bytes:
    """A rosgraph_msgs/Clock's CDR bytes (its time ``stamp`` ns; no header)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(stamp, 1_000_000_000))


class FleetPlanFields(NamedTuple):
    """A uav_mpc_msgs/FleetPlan's fields (its names), stamp (ns) for its header."""

    stamp: int
    plan_time_s: float  # s
    path_xy: np.ndarray  # (2(N + 1),) m: x_0, y_0, x_1, ... (empty: the UAV has left)
    remaining_m: float  # m (NaN: not told)
    agreed_arrival_s: float  # s (NaN: not "together")


def fleet_plan(data: bytes) -> FleetPlanFields:
    """A uav_mpc_msgs/FleetPlan read from its bytes (a fleet planner hears nine a step).

    The path is a writable copy, as the headless fleet's plans are: planned against read-only
    views of the bytes, a fleet through the stack parted from the headless one by 2 mm within
    12 s (tests/ros/test_fleet.py), the plans' arrays the same to the bit.
    """
    r = Reader(data)
    (plan_time,) = r.unpack("d", 8)
    path = r.sequence()
    remaining, agreed = r.unpack("2d", 8)
    return FleetPlanFields(r.stamp, plan_time, path.copy(), remaining, agreed)


def fleet_plan_bytes(stamp: int, frame_id: str, plan_time_s: float, path_xy: np.ndarray,
                     remaining_m: float, agreed_arrival_s: float) -> bytes:
    """A uav_mpc_msgs/FleetPlan's CDR bytes (``path_xy`` flattened x_0, y_0, ...), for a
    publisher's ``publish``."""
    w = Writer(stamp, frame_id)
    w.pack("d", 8, plan_time_s)
    w.sequence(path_xy)
    w.pack("2d", 8, remaining_m, agreed_arrival_s)
    return bytes(w.data)


def estimate_covariance(data: bytes) -> tuple[int, np.ndarray]:
    """A uav_mpc_msgs/EstimateCovariance's stamp (ns) and covariance (6, 6) (row-major; a
    writable copy, as :func:`fleet_plan`'s path)."""
    r = Reader(data)
    return r.stamp, r.doubles(36).reshape(6, 6).copy()


def estimate_covariance_bytes(stamp: int, frame_id: str, covariance: np.ndarray) -> bytes:
    """A uav_mpc_msgs/EstimateCovariance's CDR bytes: ``covariance`` (6, 6), row-major."""
    if np.shape(covariance) != (6, 6):
        raise ValueError(f"an EstimateCovariance is (6, 6), not {np.shape(covariance)}")
    w = Writer(stamp, frame_id)
    w.doubles(np.ravel(covariance))
    return bytes(w.data)


def planner_status_bytes(stamp: int, frame_id: str, mode: str, solver_status: str,
                         solve_time_ms: float, cost: float, flags: tuple[bool, bool, bool],
                         counts: tuple[int, int, int], first_input, slack: float,
                         first_decision, clearance: float, planned_inputs) -> bytes:
    """A uav_mpc_msgs/PlannerStatus's CDR bytes, its fields in order (what
    :func:`planner_status` reads): ``flags`` are (relaxed, infeasible, fallback), ``counts``
    (step, relaxed_steps, fallback_steps); the sequences are float64[]."""
    w = Writer(stamp, frame_id)
    w.string(mode)
    w.string(solver_status)
    w.pack("2d", 8, solve_time_ms, cost)
    w.pack("3B", 1, *flags)
    w.pack("3I", 4, *counts)
    w.sequence(first_input)
    w.pack("d", 8, slack)
    w.sequence(first_decision)
    w.pack("d", 8, clearance)
    w.sequence(planned_inputs)
    return bytes(w.data)
