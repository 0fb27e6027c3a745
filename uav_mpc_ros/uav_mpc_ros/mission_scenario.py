"""One scenario per stack, owned by the simulator: ``sim/scenario`` (uav_mpc_msgs/MissionScenario).

The simulator publishes the scenario it flies (name, path, the file's text, dt, seed) once on
its latched ``~/scenario`` topic. Every other node takes its scenario from there
(:class:`ScenarioSource`): started without a ``scenario`` parameter it waits for that message;
started with one (to run without a simulator, e.g. a planner on a replay) it flies that file and,
if a simulator appears whose scenario differs, refuses with an error naming both
(:class:`ScenarioConflict`: ``run_node`` exits 2). So ``ros2 run`` of the four nodes with the
scenario given to ``/sim`` alone flies the mission, and a mismatch (other dt, other platforms)
is caught instead of every fix being dropped as off the sample grid.
"""

from __future__ import annotations

import time
from pathlib import Path

import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .interfaces import SCENARIO, StartupError

#: The simulator publishes ``~/scenario``; the others subscribe to ``sim/scenario``.
TOPIC = SCENARIO
QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
WAIT_QUIET_S = (
    2.0  # waiting for the simulator's scenario: say so after this long (a start-up race)
)
WAIT_LOG_PERIOD_S = 10.0  # and then this often


class ScenarioConflict(StartupError):
    """A node was given a scenario other than the one the simulator flies."""


def message(path: str, seed: int, flown=None):
    """The MissionScenario of the file at ``path`` (validated) flown with noise ``seed``.

    ``flown``: the Scenario the simulator flies when it differs from the file's (its ``plant``
    and ``aircraft`` parameters), published as its YAML instead of the file's text.
    """
    from uav_mpc_msgs.msg import MissionScenario

    from uav_mpc.scenario import load_scenario, scenario_dict

    s = load_scenario(path) if flown is None else flown
    return MissionScenario(
        name=s.name,
        path=str(Path(path).resolve()),
        text=(Path(path).read_text() if flown is None
              else yaml.safe_dump(scenario_dict(flown), sort_keys=False)),
        dt=float(s.planner.dt),
        seed=int(seed),
    )


def same(text_a: str, text_b: str) -> bool:
    """Whether two scenario files describe the same mission (same YAML data)."""
    return yaml.safe_load(text_a) == yaml.safe_load(text_b)


class ScenarioSource:
    """The scenario of a node other than the simulator: ``given`` (a file path, or "" for /sim's).

    :meth:`scenario` returns it, waiting (spinning ``node``) for the simulator's when none was
    given; afterwards a simulator's scenario that differs from it raises ScenarioConflict out
    of the node's spin.
    """

    def __init__(self, node, given: str, whole: bool = False):
        from uav_mpc_msgs.msg import MissionScenario

        self.node = node
        self.given = given
        self.whole = whole  # a fleet's whole scenario (the enemy node), not one UAV's (own)
        self.flown: tuple[str, str] | None = None  # (where it came from, text) once chosen
        self.received = None
        #: A fleet's whole scenario and this node's UAV's rank in it (None, 0: one UAV)
        self.fleet = None
        self.index = 0
        node.create_subscription(MissionScenario, TOPIC, self.on_scenario, QOS)

    def on_scenario(self, msg) -> None:
        self.received = msg
        if self.flown is not None and not same(self.flown[1], msg.text):
            raise ScenarioConflict(
                f"{self.node.get_fully_qualified_name()} was given the scenario {self.flown[0]}, "
                f"but the simulator flies {msg.name} ({msg.path}); give the scenario to the "
                "simulator alone "
                f"(the other nodes take it from {self.node.resolve_topic_name(TOPIC)})"
            )

    def scenario(self):
        """The Scenario to fly (uav_mpc.scenario), and where it came from (for logs)."""
        import rclpy

        from uav_mpc.flight_envelope import flown_scenario
        from uav_mpc.scenario import load_scenario, parse_scenario

        if self.given:
            s = load_scenario(self.given)
            self.flown = (f"{s.name} ({self.given})", Path(self.given).read_text())
            if self.received is not None:
                self.on_scenario(self.received)
            return flown_scenario(self.own(s)), self.given
        topic = self.node.resolve_topic_name(TOPIC)
        next_log = time.monotonic() + WAIT_QUIET_S
        while self.received is None:
            if time.monotonic() >= next_log:
                self.node.get_logger().info(
                    f"waiting for the simulator's scenario on {topic} "
                    "(or give -p scenario:=FILE to run without a simulator)"
                )
                next_log += WAIT_LOG_PERIOD_S
            rclpy.spin_once(self.node, timeout_sec=0.1)
        msg = self.received
        self.flown = (f"{msg.name} ({msg.path})", msg.text)
        s = parse_scenario(yaml.safe_load(msg.text), f"{msg.path} (from {topic})")
        return flown_scenario(self.own(s)), f"{msg.path} (from {topic})"

    def own(self, s):
        """This node's mission of scenario ``s``: a fleet's UAV named by the node's namespace.

        A fleet UAV's estimator and planner run in ``/<id>`` (uav_mpc_ros.interfaces.
        fleet_arguments): they fly that member (:meth:`uav_mpc.scenario.Scenario.member`), and
        :attr:`fleet` keeps the whole fleet. StartupError if no UAV has that id.
        """
        if not s.is_fleet or self.whole:
            return s
        uav_id = self.node.get_namespace().rstrip("/").rsplit("/", 1)[-1]
        ids = [u.id for u in s.members]
        if uav_id not in ids:
            raise StartupError(
                f"{self.node.get_fully_qualified_name()}: {s.name} is a fleet of "
                f"{', '.join(ids)}; run this node in the namespace of one of them "
                f"(--ros-args -r __ns:=/{ids[0]})")
        self.fleet, self.index = s, ids.index(uav_id)
        return s.member(self.index)
