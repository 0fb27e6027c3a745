"""An MCAP recorder inside an rclpy node: every topic, each message written as it arrives.

The file uses the ``ros2`` profile: ``cdr`` message bytes exactly as received (raw
subscriptions, no re-serialisation; log time when it arrived here, publish time the publisher's
DDS source timestamp) and ``ros2msg`` schemas with ``MSG: pkg/Type`` separators
(rosbags' generate_msgdef), which rosbags, mcap-ros2-support and Foxglove read back. The
stack's topics (interfaces.TOPICS) are subscribed before the nodes start; any other topic that
appears (/rosout, /parameter_events, ...) is picked up within a second with a QoS compatible
with its publishers. Channels carry the names the graph uses (``/uav1/uav/odom`` for a stack
pushed into ``/uav1``). A recorder node in a namespace records that stack alone: the topics
inside its namespace and /diagnostics (its own nodes' messages only, as below), not the
domain-wide /rosout and /parameter_events (the nodes' logs are in the launcher's logs/). On a
stack topic only the messages of the node that publishes it (uav_mpc_ros.interfaces.PUBLISHERS)
are recorded: an intruder's are counted (:meth:`Recorder.foreign`), not written, so that the
mission read back is the one the stack flew. The stack's topics are read with the nodes' deep
history (uav_mpc_ros.guarded.GUARDED_DEPTH): DDS keeps the last ``depth`` samples of a topic
whoever wrote them, so under a flood a shallow history loses the stack's own samples before they
are taken (a command or two of 30 under a 1e6/s flood with depth 1000). Samples of a stack
publisher that never arrived here are counted from the gaps in its publication sequence numbers
(:meth:`Recorder.missed`) and written, at the end, into the MCAP metadata record
``GAPS_METADATA`` (topic -> count). The open chunk is closed and written to the file at least
every ``FLUSH_PERIOD_S``, so a crash or kill of this process loses at most that much;
everything before is readable (uav_mpc_bringup.recording reads files without a summary
section).

A stack sample is written once the graph names its publisher (discovery of node names lags
behind the data; until then the guard holds it). So the recorder is :meth:`~Recorder.ready`
only when every stack topic's publisher is named, and the launcher lets it :meth:`~Recorder.settle`
before it stops the nodes: otherwise a mission interrupted in its first steps on a loaded
machine would leave the recording without a step (every sample still held when the nodes
went, their publishers never to be named).
"""

from __future__ import annotations

import importlib
import time
from pathlib import Path
from typing import Callable

from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guarded import (
    ANY,
    GUARDED_DEPTH,
    UNIDENTIFIED_WAIT_S,
    GuardedSubscription,
    Limits,
)

from .bag import channel_metadata

FLUSH_PERIOD_S = 0.25
DISCOVERY_PERIOD_S = 1.0
IDENTIFY_PERIOD_S = 0.05  # a stack topic whose publisher the graph does not name: re-read it
CHUNK_BYTES = 256 * 1024
DRAIN_QUIET_S = 0.3  # at the end: nothing received for this long means nothing is queued
OWN_PACKAGES = ("uav_mpc_msgs",)  # interface packages not in rosbags' Jazzy type store
#: The planner's fly_mission action topics (their names and types as rcl gives them), recorded
#: from the start: a goal's feedback is volatile, and found by discovery (every
#: DISCOVERY_PERIOD_S) a lockstep mission's first second of feedback went unrecorded.
ACTION_TOPICS = {
    f"{ifc.FLY_MISSION}/_action/feedback": "uav_mpc_msgs/action/FlyMission_FeedbackMessage",
    f"{ifc.FLY_MISSION}/_action/status": "action_msgs/msg/GoalStatusArray",
}
#: The recorder takes whatever size and rate the stack's own nodes send (only their publishers).
RECORDER_LIMITS = Limits(max_bytes=2**31 - 1, rate_hz=1e12, burst=1e12)
#: Name of the MCAP metadata record with the samples of stack publishers that never reached the
#: recorder, by topic (counts as text; absent or empty: none).
GAPS_METADATA = "uav_mpc_recorder_gaps"


def message_class(typename: str):
    """The Python class of a ``pkg/msg/Type`` name, or of an action's topic type
    ``pkg/action/Action_FeedbackMessage`` (the action's ``Impl``; also ``Action_Feedback``)."""
    pkg, kind, name = typename.split("/")
    module = importlib.import_module(f"{pkg}.{kind}")
    if kind != "action":
        return getattr(module, name)
    action, _, part = name.partition("_")
    cls = getattr(module, action)
    return getattr(cls, part, None) or getattr(cls.Impl, part)


def typestore():
    """rosbags' Jazzy type store plus this project's messages and actions (installed files).

    An action ``A`` of package ``pkg`` gives ``pkg/action/A_Goal``, ``A_Result``, ``A_Feedback``
    and its feedback topic's ``A_FeedbackMessage`` (goal id + feedback, as rosidl generates it),
    and the same types under ``pkg/msg/`` names, from which :func:`schema_text` writes text.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    for pkg in OWN_PACKAGES:
        share = ifc.package_share(pkg)
        for f in sorted((share / "msg").glob("*.msg")):
            store.register(get_types_from_msg(f.read_text(), f"{pkg}/msg/{f.stem}"))
        for f in sorted((share / "action").glob("*.action")):
            goal, result, feedback = f.read_text().split("\n---\n")
            for kind in ("action", "msg"):
                base = f"{pkg}/{kind}/{f.stem}"
                for part, text in (("Goal", goal), ("Result", result), ("Feedback", feedback)):
                    store.register(get_types_from_msg(text, f"{base}_{part}"))
                store.register(get_types_from_msg(
                    f"unique_identifier_msgs/UUID goal_id\n{base}_Feedback feedback",
                    f"{base}_FeedbackMessage"))
    return store


def schema_text(store, typename: str) -> str:
    """The ``ros2msg`` schema of ``typename`` (embedded types after ``MSG: pkg/Type`` lines).

    rosbags writes text for ``pkg/msg/`` types only: an action's types are written from their
    ``pkg/msg/`` twins (:func:`typestore`); the text names embedded types ``pkg/Type`` anyway.
    """
    return store.generate_msgdef(typename.replace("/action/", "/msg/"), ros_version=2)[0]


class Recorder:
    """Records into ``path``; ``metadata`` (str -> str) goes into an MCAP metadata record ``name``.

    ``listeners`` maps a topic to a function called with each raw message after it is written
    (the launcher watches the mission this way). A listener that raises loses neither that
    message nor the recording: the error is logged (the first of each topic) and counted
    (:meth:`listener_errors`), and the recorder goes on.
    """

    def __init__(
        self,
        node,
        path: Path,
        name: str,
        metadata: dict[str, str],
        listeners: dict[str, Callable[[bytes], None]] | None = None,
        uavs: tuple[str, ...] = (),
    ):
        self.node = node
        #: the stack's topics -> type and -> their publishers: a fleet's (``uavs``, its ids:
        #: each UAV's topics in ``<id>/``) or the single stack's
        self.topics = ifc.fleet_topics(list(uavs)) if uavs else ifc.TOPICS
        self.publishers = ifc.fleet_publishers(list(uavs)) if uavs else ifc.PUBLISHERS
        self.action_topics = {f"{i}/{t}": typ for i in uavs for t, typ in ACTION_TOPICS.items()
                              } if uavs else ACTION_TOPICS
        self.listeners = listeners or {}
        self.store = typestore()
        self.file = open(path, "wb")
        self.writer = Writer(self.file, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="uav_mpc recorder")
        self.writer.add_metadata(name, metadata)
        self.schemas: dict[str, int] = {}
        self.namespace = node.get_namespace()
        #: by the graph's name of the topic; on stack topics (``stack``) only their node's
        #: samples are written, on the others anyone's (ANY)
        self.subscriptions: dict[str, GuardedSubscription] = {}
        self.stack: set[str] = set()
        self.unrecordable: set[str] = set()
        self.dirty = False
        self.last_write = time.monotonic()
        self.sequence: dict[tuple[str, bytes], int] = {}  # (topic, publisher GID): last number
        self.gaps: dict[str, int] = {}
        self._listener_faults: dict[str, int] = {}  # by topic: listener calls that raised
        for topic, typename in self.topics.items():
            qos = ifc.qos_of(topic)
            self.subscribe(
                topic,
                typename,
                QoSProfile(depth=GUARDED_DEPTH, reliability=qos.reliability,
                           durability=qos.durability),
                [qos],
            )
        # reliable, volatile: any publisher serves
        for topic, typename in self.action_topics.items():
            self.subscribe(topic, typename, QoSProfile(depth=1000), [QoSProfile(depth=10)])
        node.create_timer(DISCOVERY_PERIOD_S, self.discover)
        node.create_timer(IDENTIFY_PERIOD_S, self.identify)
        node.create_timer(FLUSH_PERIOD_S, self.flush)

    def ready(self) -> bool:
        """Whether every stack topic and the action's have a publisher matched, and the graph
        names each stack topic's: the mission may start with nothing of it unrecorded."""
        return self.connected([*self.topics, *self.action_topics]) and all(
            s.identified() for s in self.guarded())

    def guarded(self) -> list[GuardedSubscription]:
        """The subscriptions to stack topics (only their node's samples are written).

        A snapshot (``list`` copies the dict at once): the launcher's thread asks while the
        executor's may subscribe to a new topic."""
        return [s for t, s in list(self.subscriptions.items()) if t in self.stack]

    def identify(self) -> None:
        """Re-read the graph for the stack topics whose publisher it has not named yet."""
        now = time.monotonic()
        for sub in self.guarded():
            if not sub.identified():
                sub.refresh(now)

    def holding(self) -> int:
        """Samples waiting for the graph to name their (still listed) publisher."""
        return sum(s.held() for s in self.guarded() if s.publisher_count() > 0)

    def settle(self, limit_s: float = UNIDENTIFIED_WAIT_S) -> None:
        """Wait (while another thread spins the node) until no sample waits for its publisher's
        name, at most ``limit_s``."""
        deadline = time.monotonic() + limit_s
        while self.holding() and time.monotonic() < deadline:
            time.sleep(0.02)

    def connected(self, topics) -> bool:
        """Whether every one of ``topics`` has a publisher matched to our subscription."""
        return all(
            self.subscriptions[self.node.resolve_topic_name(t)].publisher_count() > 0
            for t in topics
        )

    def subscribe(
        self, topic: str, typename: str, qos: QoSProfile, offered: list[QoSProfile]
    ) -> None:
        """Record ``topic`` (a stack name or the graph's); ``offered``: its publishers' QoS, kept
        in the channel (rosbag2)."""
        topic = self.node.resolve_topic_name(topic)
        try:
            cls = message_class(typename)
            if typename not in self.schemas:
                text = schema_text(self.store, typename)
                self.schemas[typename] = self.writer.register_schema(
                    typename, "ros2msg", text.encode()
                )
            type_hash = self.store.hash_rihs01(typename)
        except Exception as exc:  # an interface this process cannot import or describe
            if topic not in self.unrecordable:
                self.node.get_logger().warning(f"not recording {topic} ({typename}): {exc}")
            self.unrecordable.add(topic)
            return
        channel = self.writer.register_channel(
            topic, "cdr", self.schemas[typename], channel_metadata(offered, type_hash)
        )
        name = ifc.stack_name(topic, self.namespace)
        listener = self.listeners.get(name)
        stack = name in self.publishers  # a stack topic

        def write(data: bytes, info) -> None:
            # publish_time: when the publisher sent it (DDS source timestamp, this machine's
            # clock), so latencies between nodes do not include this recorder's delay.
            now = time.time_ns()
            self.writer.add_message(channel, log_time=now, data=data,
                                    publish_time=info["source_timestamp"])
            self.dirty = True
            self.last_write = time.monotonic()
            if stack:
                self.count_gap(topic, info["publisher_gid"], info["publication_sequence_number"])
            if listener is not None:
                self.call_listener(listener, topic, data)

        if stack:  # only its node's messages are written (uav_mpc_ros.guarded)
            self.stack.add(topic)
        # a waitable, not a subscription with a callback(msg, info) (uav_mpc_ros.spinning)
        self.subscriptions[topic] = GuardedSubscription(
            self.node, cls, topic, qos, write, self.publishers.get(name, (ANY,)), RECORDER_LIMITS,
            raw=True)

    def call_listener(self, listener: Callable[[bytes], None], topic: str, data: bytes) -> None:
        """Give ``data`` (written already) to ``listener``; what it raises is logged and counted.

        The recorder's callbacks run on its executor's thread: an exception let through would
        end that thread, and with it the recording, mid-mission.
        """
        try:
            listener(data)
        except Exception as exc:  # any fault of a listener: the recording goes on
            faults = self._listener_faults[topic] = self._listener_faults.get(topic, 0) + 1
            if faults == 1:
                self.node.get_logger().error(
                    f"the listener of {topic} raised {exc!r} on a recorded message; "
                    "the recording goes on (further errors of this topic are counted)")

    def listener_errors(self) -> dict[str, int]:
        """Listener calls that raised, by topic (the message itself was recorded)."""
        return dict(self._listener_faults)

    def count_gap(self, topic: str, gid: bytes, number: int) -> None:
        """Count the samples of publisher ``gid`` on ``topic`` before ``number`` never received."""
        last = self.sequence.get((topic, gid))
        if last is not None and number > last + 1:
            self.gaps[topic] = self.gaps.get(topic, 0) + number - last - 1
        self.sequence[(topic, gid)] = max(number, last or 0)

    def missed(self) -> dict[str, int]:
        """Samples of the stack's publishers that never reached the recorder, by topic."""
        return dict(self.gaps)

    def foreign(self) -> dict[str, int]:
        """Messages on stack topics not recorded (not from the node that owns them), by stack
        name of the topic (uav_mpc_ros.interfaces: ``uav/accel_cmd``).

        In a namespace, /diagnostics is not counted: every stack of the domain publishes there
        (its nodes' messages alone are recorded all the same).
        """
        shared = ifc.DIAGNOSTICS if self.namespace != "/" else None
        return {ifc.stack_name(t, self.namespace): s.dropped.total
                for t, s in self.subscriptions.items()
                if t in self.stack and s.dropped.total and t != shared}

    def discover(self) -> None:
        """Subscribe to topics that appeared since, with a QoS each of their publishers serves."""
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions or topic in self.unrecordable or not self.ours(topic):
                continue
            pubs = self.node.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            best_effort = any(
                p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in pubs
            )
            latched = all(
                p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs
            )
            self.subscribe(
                topic,
                types[0],
                QoSProfile(
                    depth=1000,
                    reliability=(
                        ReliabilityPolicy.BEST_EFFORT
                        if best_effort
                        else ReliabilityPolicy.RELIABLE
                    ),
                    durability=(
                        DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE
                    ),
                ),
                [p.qos_profile for p in pubs],
            )

    def ours(self, topic: str) -> bool:
        """Whether ``topic`` (the graph's name) belongs to this recorder's stack."""
        name = ifc.stack_name(topic, self.namespace)
        return name is not None and (self.namespace == "/" or name not in ifc.NODE_OWN)

    def flush(self) -> None:
        if self.dirty:
            self.writer.flush()
            self.dirty = False

    def drain(self, quiet_s: float = DRAIN_QUIET_S, limit_s: float = 5.0) -> None:
        """Wait (while another thread spins the node) until nothing has arrived for ``quiet_s``."""
        deadline = time.monotonic() + limit_s
        while time.monotonic() - self.last_write < quiet_s and time.monotonic() < deadline:
            time.sleep(0.02)

    def close(self) -> None:
        """Stop receiving, write the summary and close the file."""
        for sub in self.subscriptions.values():
            sub.destroy()
        self.subscriptions.clear()
        self.writer.add_metadata(GAPS_METADATA, {t: str(n) for t, n in self.gaps.items()})
        self.writer.finish()
        self.file.close()

