"""The stack's contract: topics, QoS, time stamps, parameters, the default scenario.

Every node package (sim_pkg, enemy_pkg, planner_pkg) and the bring-up (uav_mpc_bringup) import
this module, so a topic name or a QoS setting is written once. Frame ``map``, ENU, SI units
throughout.

Every message of one sample step k carries the same header stamp t_k (integer nanoseconds):
the simulator stamps the state it publishes, and each node stamps its outputs with the stamp of
the inputs they were computed from. Nodes pair messages by stamp, never by arrival order.
"""

from __future__ import annotations

import math
import os
import re
import struct
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from uav_mpc.clock import step_ns  # noqa: F401  (part of the contract: the stamp of step k)
from uav_mpc.rules import POSITIVE

FRAME = "map"
BODY_FRAME = "base_link"

#: Names are relative, so that a stack pushed into a namespace (``--ros-args -r __ns:=/uav1``,
#: ``namespace:=`` of the launch file, ``uav-mpc launch --namespace``) keeps them all inside it.
#: Global as ROS expects: /clock (use_sim_time reads it; a namespaced stack remaps it, see
#: :func:`namespace_arguments`) and /diagnostics (every node's, aggregated domain-wide).
CLOCK = "/clock"
ODOM = "uav/odom"
POSITION = "uav/position"
COMMAND = "uav/accel_cmd"
APPLIED = "uav/accel_applied"
DISTURBANCE = "sim/disturbance"
ESTIMATE = "uav/estimate"
ENEMIES = "enemies"
ENEMY_MARKERS = "enemies/markers"
PLANNER_STATUS = "planner/status"
PATH = "planner/path"
PLANNER_MARKERS = "planner/markers"
#: A fleet UAV's latest plan for the other planners (uav_mpc_msgs/FleetPlan: p_0..p_N, L_i, T*).
FLEET_PLAN = "planner/fleet_plan"
#: A fleet UAV's whole estimate covariance (uav_mpc_msgs/EstimateCovariance, 6x6 Kalman P).
ESTIMATE_COVARIANCE = "uav/estimate_covariance"
MISSION = "mission/status"
#: A content filter on a UAV's mission/status for the nodes that need only its end (a fleet's
#: planners and enemy node, of the other UAVs: DDS drops the RUNNING ones, one per UAV and
#: step, before they wake the node; uav_mpc_ros.guard.Guard.subscribe ``content_filter``).
MISSION_ENDED = "state <> 0"  # uav_mpc_msgs/MissionStatus.RUNNING
DIAGNOSTICS = "/diagnostics"
#: The views (``planner/markers``, ``enemies/markers``: RViz's and Foxglove's lines and discs;
#: ``planner/path``, the planned positions, which no node reads) go out at most about this often
#: in wall time (s; :class:`ViewThrottle`). A lockstep fleet runs tens of steps a second, and
#: ten UAVs' markers, built and sent every step, were an eighth of their planners' CPU; a
#: display needs no more than the real-time rate of the shipped 0.2 s scenarios. The data the
#: nodes and the outputs use (the picture, the planner's status with its planned inputs) still
#: goes out every step; in real time every step of the scenarios' sample periods (0.2-0.5 s)
#: shows.
VIEW_PERIOD_S = 0.2
#: The planner's target after a runtime goal (latched, uav_mpc_msgs/MissionTarget;
#: planner_pkg.goals).
TARGET = "planner/target"
#: The simulator's latched scenario (its ``~/scenario``: uav_mpc_ros.mission_scenario) and its
#: start service (``~/start``, std_srvs/Trigger).
SCENARIO = "sim/scenario"
START = "sim/start"
#: Runtime goals (planner_pkg.goals): geometry_msgs/PoseStamped, RViz's "2D Goal Pose" topic
#: (``/goal_pose`` in the root namespace), and the uav_mpc_msgs/action/FlyMission action.
GOAL_POSE = "goal_pose"
FLY_MISSION = "fly_mission"
#: Topics every rcl node publishes for itself, global whatever its namespace.
NODE_OWN = ("/rosout", "/parameter_events")
#: Topics every node of a domain shares whatever its namespace.
SHARED = (*NODE_OWN, DIAGNOSTICS)

#: Topic -> message type of the stack (what the recorder subscribes to before the nodes start).
TOPICS: dict[str, str] = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    ODOM: "nav_msgs/msg/Odometry",
    POSITION: "geometry_msgs/msg/PointStamped",
    COMMAND: "geometry_msgs/msg/AccelStamped",
    APPLIED: "geometry_msgs/msg/AccelStamped",
    DISTURBANCE: "geometry_msgs/msg/AccelStamped",
    ESTIMATE: "nav_msgs/msg/Odometry",
    ENEMIES: "uav_mpc_msgs/msg/EnemyArray",
    ENEMY_MARKERS: "visualization_msgs/msg/MarkerArray",
    PLANNER_STATUS: "uav_mpc_msgs/msg/PlannerStatus",
    PATH: "nav_msgs/msg/Path",
    PLANNER_MARKERS: "visualization_msgs/msg/MarkerArray",
    MISSION: "uav_mpc_msgs/msg/MissionStatus",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
}

#: Who publishes each stack topic (node names, relative to the stack's namespace).
PUBLISHERS: dict[str, tuple[str, ...]] = {
    CLOCK: ("sim",),
    ODOM: ("sim",),
    POSITION: ("sim",),
    APPLIED: ("sim",),
    DISTURBANCE: ("sim",),
    MISSION: ("sim",),
    ENEMIES: ("enemy",),
    ENEMY_MARKERS: ("enemy",),
    ESTIMATE: ("estimator",),
    COMMAND: ("planner",),
    PLANNER_STATUS: ("planner",),
    PATH: ("planner",),
    PLANNER_MARKERS: ("planner",),
    DIAGNOSTICS: ("sim", "enemy", "estimator", "planner"),
    FLEET_PLAN: ("planner",),
    ESTIMATE_COVARIANCE: ("estimator",),
}

#: Every stack topic but /clock: reliable, and transient-local so that a node (or the recorder)
#: matched late still receives the samples it missed; the depth covers a late match at start-up.
#: Volatile subscribers (RViz, Foxglove, ``ros2 topic echo``) are compatible with it; a
#: hand-made publisher into the stack needs ``--qos-durability transient_local``.
STACK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: /clock: reliable, volatile (what rclpy's time source and ros2 bag expect).
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def qos_of(topic: str) -> QoSProfile:
    return CLOCK_QOS if topic == CLOCK else STACK_QOS


# --- namespaces -----------------------------------------------------------------------------


def namespace_of(name: str) -> str:
    """A namespace as ROS spells it: ``uav1``, ``/uav1/`` -> ``/uav1``; ``""`` -> ``/``.

    Raises ValueError naming the problem when ``name`` is not a valid namespace.
    """
    parts = name.strip().strip("/").split("/")
    if parts == [""]:
        return "/"
    for p in parts:
        if not (p.isascii() and p.replace("_", "a").isalnum()) or p[0].isdigit():
            raise ValueError(
                f"namespace {name!r}: expected names of letters, digits and _ separated by /, "
                "none starting with a digit (e.g. uav1 or fleet/uav1)"
            )
    return "/" + "/".join(parts)


#: Every node of a stack remaps /clock to its namespace's ``clock`` (rcl expands the relative
#: replacement in the node's namespace; in the root namespace it is /clock itself). Two lockstep
#: simulators in one domain step at their own pace, so each stack has its own clock: one shared
#: /clock would have two writers, and each stack's time would jump back and forth.
CLOCK_REMAP = (CLOCK, "clock")


def namespace_arguments(namespace: str) -> list[str]:
    """The ``--ros-args`` remappings that push a node into the stack ``namespace``.

    Every relative name follows ``__ns``; /clock follows :data:`CLOCK_REMAP`. Nothing in the
    root namespace.
    """
    ns = namespace_of(namespace)
    if ns == "/":
        return []
    return ["-r", f"__ns:={ns}", "-r", ":=".join(CLOCK_REMAP)]


#: The world's topics every UAV's nodes of a fleet take from the world's nodes (the simulator's
#: scenario, the enemy picture): remapped out of the UAV's namespace (:func:`fleet_arguments`).
FLEET_WORLD = (SCENARIO, ENEMIES)


#: The stack topics each UAV of a fleet has in its namespace ``<id>/``; the rest (/clock, the
#: enemy picture, the fleet's mission/status, /diagnostics) are the world's.
UAV_TOPICS = (ODOM, POSITION, COMMAND, APPLIED, DISTURBANCE, ESTIMATE, PLANNER_STATUS, PATH,
              PLANNER_MARKERS, MISSION)
#: The topics a fleet's UAV has that a single UAV's stack has not (not in :data:`TOPICS`): its
#: planner's plan for the others (planner_pkg.fleet_link) and its estimator's whole covariance.
FLEET_TOPICS = {FLEET_PLAN: "uav_mpc_msgs/msg/FleetPlan",
                ESTIMATE_COVARIANCE: "uav_mpc_msgs/msg/EstimateCovariance"}
#: The nodes of each UAV of a fleet, in its namespace (the simulator and the enemy node: the
#: world's).
UAV_NODES = ("estimator", "planner")


def fleet_topics(ids: list[str]) -> dict[str, str]:
    """A fleet's stack topics (names relative to its namespace) -> message type."""
    world = {t: typ for t, typ in TOPICS.items() if t not in UAV_TOPICS or t == MISSION}
    own = {**{t: TOPICS[t] for t in UAV_TOPICS}, **FLEET_TOPICS}
    return {**world, **{f"{i}/{t}": typ for i in ids for t, typ in own.items()}}


def fleet_publishers(ids: list[str]) -> dict[str, tuple[str, ...]]:
    """Who publishes each of a fleet's stack topics (node names relative to its namespace)."""
    of = lambda i, role: role if role not in UAV_NODES else f"{i}/{role}"  # noqa: E731
    out = {t: PUBLISHERS[t] for t in fleet_topics([]) if t != DIAGNOSTICS}
    out.update({f"{i}/{t}": tuple(of(i, r) for r in PUBLISHERS[t])
                for i in ids for t in (*UAV_TOPICS, *FLEET_TOPICS)})
    out[DIAGNOSTICS] = ("sim", "enemy", *(f"{i}/{r}" for i in ids for r in UAV_NODES))
    return out


def uav_namespace(uav_id: str, namespace: str = "/") -> str:
    """The namespace of UAV ``uav_id``'s estimator and planner, a fleet flown in ``namespace``."""
    return namespace_of(f"{namespace_of(namespace).rstrip('/')}/{uav_id}")


def fleet_arguments(uav_id: str, namespace: str = "/") -> list[str]:
    """The ``--ros-args`` of a fleet UAV's node: into ``/<namespace>/<id>``, on the world's clock.

    Its own names (``uav/odom``, ``planner/path``, ...) go into the UAV's namespace; /clock and
    :data:`FLEET_WORLD` are the fleet's (the one simulator's and enemy node's, in ``namespace``).
    """
    args = ["-r", f"__ns:={uav_namespace(uav_id, namespace)}"]
    for rule in fleet_remappings(namespace):
        args += ["-r", ":=".join(rule)]
    return args


def fleet_remappings(namespace: str = "/") -> list[tuple[str, str]]:
    """The remappings (from, to) of a fleet UAV's node: /clock and :data:`FLEET_WORLD` to the
    world's names in ``namespace``."""
    return [(name, resolve(name, namespace)) for name in (CLOCK, *FLEET_WORLD)]


def resolve(name: str, namespace: str = "/") -> str:
    """The graph's name of stack name ``name`` in a stack pushed into ``namespace``.

    Relative names go into the namespace, /clock too (:data:`CLOCK_REMAP`), other absolute
    names stay.
    """
    ns = namespace_of(namespace).rstrip("/")
    if name == CLOCK:
        return f"{ns}{CLOCK}"
    return name if name.startswith("/") else f"{ns}/{name}"


def stack_name(topic: str, namespace: str = "/") -> str | None:
    """The inverse of :func:`resolve`: the stack name of graph name ``topic``.

    A relative name for a topic inside ``namespace``, the name itself for a shared one
    (:data:`SHARED`), None for a topic of another namespace.
    """
    ns = namespace_of(namespace).rstrip("/")
    if topic == f"{ns}{CLOCK}":
        return CLOCK
    if topic in SHARED:
        return topic
    if topic.startswith(f"{ns}/"):
        return topic[len(ns) + 1:]
    return None


# --- time ----------------------------------------------------------------------------------


NS_PER_S = 1_000_000_000


def header_stamp_ns(cdr: bytes) -> int:
    """The header stamp (ns) of a serialised message whose first field is a std_msgs/Header,
    read from its bytes without deserialising the message.

    CDR (XCDR1, what rmw serialises ROS messages as): a 4-byte encapsulation header, its second
    byte 1 for little-endian and 0 for big-endian, then the data, which starts with the
    stamp's int32 sec and uint32 nanosec. Deserialising an Odometry took 105 us and an
    EnemyArray of 7 platforms 135 us, warm, for the launcher's watch that needs only this.

    Raises:
        ValueError: fewer than 12 bytes, or an encapsulation other than plain CDR.
    """
    if len(cdr) < 12:
        raise ValueError(f"{len(cdr)} bytes: too short for a CDR message with a header (12)")
    if cdr[0] != 0 or cdr[1] not in (0, 1):
        raise ValueError(f"encapsulation {cdr[:2].hex()}: not plain CDR (0000 or 0001)")
    sec, nanosec = struct.unpack_from("<iI" if cdr[1] else ">iI", cdr, 4)
    return sec * NS_PER_S + nanosec


def path_positions(cdr: bytes) -> tuple[int, np.ndarray]:
    """The header stamp (ns) and the pose positions (N, 2) m (x, y) of a serialised nav_msgs/Path.

    Read from its CDR bytes (:func:`header_stamp_ns`): a fleet's planner takes the other UAVs'
    paths every step, and deserialising a Path of 10 poses into Python objects took some 20
    times as long. Each field is aligned to its size from the data's start (the byte after the
    encapsulation): the header's string frame_id, the uint32 pose count, then per PoseStamped
    its header and seven float64 (position x, y, z, orientation x, y, z, w).

    Raises:
        ValueError: not plain CDR, or fewer bytes than the message's fields need.
    """
    stamp = header_stamp_ns(cdr)
    e = "<" if cdr[1] else ">"

    def aligned(o: int, size: int) -> int:
        return o + (-(o - 4)) % size

    try:
        o = 12 + 4 + struct.unpack_from(e + "I", cdr, 12)[0]  # frame_id
        o = aligned(o, 4)
        (count,) = struct.unpack_from(e + "I", cdr, o)
        if count * 72 > len(cdr):
            raise ValueError(f"{len(cdr)} bytes: too short for {count} poses")
        o += 4
        points = np.empty((count, 2))
        for i in range(count):
            o = aligned(o, 4) + 8  # the pose's stamp
            o += 4 + struct.unpack_from(e + "I", cdr, o)[0]  # its frame_id
            o = aligned(o, 8)
            points[i] = struct.unpack_from(e + "dd", cdr, o)
            o += 56
    except struct.error as exc:
        raise ValueError(f"{len(cdr)} bytes: too short for the Path's fields ({exc})") from None
    return stamp, points


def stamp_ns(stamp) -> int:
    """A builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def to_stamp(ns: int):
    """Integer nanoseconds as a builtin_interfaces/Time."""
    sec, nanosec = sec_nanosec(ns)
    return Time(sec=sec, nanosec=nanosec)


def sec_nanosec(ns: int) -> tuple[int, int]:
    """Integer nanoseconds as the (sec, nanosec) of a builtin_interfaces/Time, nanosec in
    [0, 1e9)."""
    return divmod(ns, NS_PER_S)


def header(ns: int):
    return Header(stamp=to_stamp(ns), frame_id=FRAME)


def yaw_quaternion(yaw: float):
    """A rotation by ``yaw`` (rad) about +z as a geometry_msgs/Quaternion."""
    return Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def yaw_roll_quaternion(yaw: float, roll: float):
    """Yaw (rad) about +z, then roll (rad) about the body's +x (REP-103 FLU: roll > 0 lowers the
    right wing, a right bank) as a geometry_msgs/Quaternion; roll 0 is :func:`yaw_quaternion`.
    """
    cy, sy, cr, sr = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(roll / 2), math.sin(roll / 2)
    return Quaternion(x=cy * sr, y=sy * sr, z=sy * cr, w=cy * cr)


def quaternion_yaw(q) -> float:
    """Yaw (rad, in [-pi, pi)) of a rotation: yaw then roll (:func:`yaw_roll_quaternion`)."""
    if q.x == 0 and q.y == 0:  # about +z alone
        return (2 * math.atan2(q.z, q.w) + math.pi) % (2 * math.pi) - math.pi
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def quaternion_roll(q) -> float:
    """Roll (rad, > 0 right wing down) of a yaw-then-roll rotation (yaw_roll_quaternion)."""
    return math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y))


# --- where things are installed -------------------------------------------------------------


def package_prefix(package: str) -> Path:
    """Install prefix of a package: the ament index if AMENT_PREFIX_PATH is set, else this venv."""
    if os.environ.get("AMENT_PREFIX_PATH"):
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix

        try:
            return Path(get_package_prefix(package))
        except PackageNotFoundError:
            pass
    return Path(sys.prefix)


#: The environment variable that names the Fast DDS XML profile a process loads at rclpy.init.
DDS_PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"


def dds_profile() -> Path:
    """The stack's Fast DDS profile (share/uav_mpc_ros/fastdds.xml: why, in its comment)."""
    return package_share("uav_mpc_ros") / "fastdds.xml"


#: The writers' heartbeat period (s) of a lockstep stack's profile (:func:`dds_profile_text`).
#: A reliable writer announces what it holds every heartbeat period while a sample is not yet
#: acknowledged, and every matched reader answers: in lockstep, where samples flow without a
#: pause, that is two messages per writer and reader each period, each waking a process,
#: whatever the step rate (docs/fleet.md, "Ten UAVs in lockstep"). A lockstep step waits for
#: its inputs however long they take (below the simulator's ``step_timeout``, 1 s by default),
#: so a sample lost under a flood costs a lockstep mission wall time only, at most this period;
#: real time keeps the installed 50 ms, which a real-time step needs (fastdds.xml).
LOCKSTEP_HEARTBEAT_S = 0.5


def dds_profile_text(lockstep: bool = False) -> str:
    """The stack's Fast DDS profile (:func:`dds_profile`), for a lockstep stack with the
    writers' heartbeat period :data:`LOCKSTEP_HEARTBEAT_S` instead of the installed one."""
    text = dds_profile().read_text()
    if not lockstep:
        return text
    sec, nanosec = divmod(round(LOCKSTEP_HEARTBEAT_S * NS_PER_S), NS_PER_S)
    return re.sub(r"<heartbeatPeriod>.*?</heartbeatPeriod>",
                  f"<heartbeatPeriod><sec>{sec}</sec><nanosec>{nanosec}</nanosec></heartbeatPeriod>",
                  text, count=1, flags=re.S)


#: The file name of a lockstep stack's Fast DDS profile (:func:`stack_profile_env`).
LOCKSTEP_PROFILE = "fastdds-lockstep.xml"


def stack_profile_env(directory: Path, realtime: bool) -> dict[str, str]:
    """The environment that gives a stack's processes the Fast DDS profile of its time mode:
    in lockstep the profile of :func:`dds_profile_text` (``lockstep``), written into
    ``directory`` (the mission's logs), in real time the installed one; nothing when the
    user's environment names a profile of their own (theirs wins)."""
    current = os.environ.get(DDS_PROFILE_ENV)
    if current and Path(current) != dds_profile() and Path(current).name != LOCKSTEP_PROFILE:
        return {}
    if realtime:
        return {DDS_PROFILE_ENV: str(dds_profile())}
    path = Path(directory) / LOCKSTEP_PROFILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dds_profile_text(lockstep=True))
    return {DDS_PROFILE_ENV: str(path)}


def use_dds_profile() -> None:
    """Load the stack's Fast DDS profile in this process and its children, unless the user's
    environment names one already (theirs wins). Call before ``rclpy.init``."""
    if dds_profile().is_file():
        os.environ.setdefault(DDS_PROFILE_ENV, str(dds_profile()))


def package_share(package: str) -> Path:
    return package_prefix(package) / "share" / package


def default_scenario() -> str:
    """The scenario a node flies when given none: thesis-7.1, shipped with the uav_mpc core."""
    from uav_mpc.scenarios import scenario_file

    return str(scenario_file())


# --- parameters -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """A node parameter: default, description, optional numeric range, and a check.

    ``check(value)`` returns a reason (str) when the value is invalid, else None. The range is
    written into the description (``ros2 param describe`` shows it) but not into the
    descriptor's integer/floating-point range: rclpy checks those before the node's callback,
    and answers with its own range text instead of the check's reason.
    """

    name: str
    default: Any
    description: str
    check: Callable[[Any], str | None] = lambda v: None
    range: tuple[float, float] | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        text = self.description
        if self.range is not None:
            if isinstance(self.default, bool) or not isinstance(self.default, (int, float)):
                raise TypeError(f"{self.name}: a range needs a numeric default")
            text += f" (range {self.range[0]:g} ... {self.range[1]:g})"
        return ParameterDescriptor(name=self.name, description=text, read_only=self.read_only)


class StartupError(RuntimeError):
    """A node cannot start: a bad parameter (with the reason) or a conflicting scenario."""


class Parameters:
    """A node's declared parameters behind one on-set-parameters callback.

    The callback rejects a change with the reason given by the parameter's check, or by
    ``extra_check(values)``, which sees every declared value as it would be after the change
    (and must accept a dict that lacks parameters not declared yet). It also runs on
    declaration, so a bad ``-p name:=value`` at start-up raises StartupError naming the node,
    the parameter, the value and the reason.
    """

    def __init__(self, node, extra_check: Callable[[dict], str | None] | None = None):
        self.node = node
        self.params: dict[str, Param] = {}
        self.extra_check = extra_check
        self.rejected = ""  # the reason of the last rejection
        node.add_on_set_parameters_callback(self.on_set)

    def declare(self, *params: Param) -> None:
        from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

        for p in params:
            self.params[p.name] = p
            node = self.node.get_fully_qualified_name()
            try:
                self.node.declare_parameter(p.name, p.default, p.descriptor())
            except InvalidParameterValueException:
                raise StartupError(
                    f"{node}: parameter {self.rejected}"
                ) from None  # "name: reason"
            except InvalidParameterTypeException as exc:
                raise StartupError(
                    f"{node}: parameter {p.name}: expected a {type(p.default).__name__} ({exc})"
                ) from None

    def values(self) -> dict:
        return {
            n: self.node.get_parameter(n).value for n in self.params if self.node.has_parameter(n)
        }

    def on_set(self, changes) -> SetParametersResult:
        values = self.values()
        reason = ""
        for c in changes:
            p = self.params.get(c.name)
            if p is None:
                continue
            why = p.check(c.value)
            if why:
                reason = f"{c.name}: {why}"
                break
            values[c.name] = c.value
        reason = reason or (self.extra_check(values) if self.extra_check else None) or ""
        self.rejected = reason
        return SetParametersResult(successful=not reason, reason=reason)


def check_scenario(path: str) -> str | None:
    from uav_mpc.scenario import ScenarioError, load_scenario

    if path == "":
        return None  # the simulator's (mission_scenario)
    try:
        s = load_scenario(path)
    except ScenarioError as exc:
        return str(exc)
    return fleet_refusal(s, path)


def fleet_refusal(s, path: str) -> str | None:
    """Why the stack does not fly scenario ``s`` (the file at ``path``) as a fleet, or None.

    A fleet flies the unicycle plant (uav_mpc.fleet), through the stack as headless.
    """
    if not s.is_fleet or s.plant.model == "unicycle":
        return None
    return (f"{path}: plant.model {s.plant.model}: a fleet (uavs:) flies the unicycle plant "
            "(docs/fleet.md)")


def scenario_param(owner: bool) -> Param:
    """``scenario``: the simulator's (``owner``) defaults to the packaged thesis-7.1; the other
    nodes' to "", the scenario the simulator publishes (uav_mpc_ros.mission_scenario). Read-only.
    """
    if owner:
        return Param(
            "scenario",
            default_scenario(),
            "mission scenario YAML file (format: scenarios/README.md)",
            check_scenario,
            read_only=True,
        )
    return Param(
        "scenario",
        "",
        "mission scenario YAML file; empty: the one the simulator flies "
        "(published on sim/scenario); a different one is refused",
        check_scenario,
        read_only=True,
    )


def positive(v: float) -> str | None:
    """Parameter check: None if ``v`` is a finite number > 0, else the reason (uav_mpc.rules)."""
    return POSITIVE.reason(v)


class ViewThrottle:
    """Whether a view is due: at most once per ``period_s`` of wall time (10 % less, so that
    a real-time stack of that sample period, whose steps jitter, shows every step); the first
    call is always due.

    >>> views = ViewThrottle(60.0)
    >>> views.due(), views.due()
    (True, False)
    """

    def __init__(self, period_s: float = VIEW_PERIOD_S):
        self.period_ns = int(0.9 * period_s * 1e9)
        self.last: int | None = None  # time.monotonic_ns() of the last view due

    def due(self) -> bool:
        now = time.monotonic_ns()
        if self.last is not None and now - self.last < self.period_ns:
            return False
        self.last = now
        return True
