"""Subscriptions that know who sent each message, and take only what the gate accepts.

rclpy 7.1 (Jazzy) gives a subscription callback a message info without the publisher: its dict
holds ``source_timestamp``, ``received_timestamp`` and the two sequence numbers, but not the
``publisher_gid`` that rcl's ``rmw_message_info_t`` carries. :class:`GuardedSubscription` is an
rclpy Waitable (the executor's extension point, as for actions and QoS events) around an
ordinary rcl subscription: when the executor finds it ready, it takes every queued sample with
``rcl_take_serialized_message`` (through ctypes, :mod:`.rcl_take`, with the ABI it assumes), which
fills the publisher GID, and decides from the bytes and the GID alone, before deserialising:

- a sample from a publisher other than the trusted one of the expected node
  (uav_mpc.gate.SourceMatch, fed with ``get_publishers_info_by_topic`` and the sample's
  publisher) is dropped: foreign;
- a sample from a publisher the graph does not name yet (discovery of node names lags behind
  the data) waits, at most ``UNIDENTIFIED_WAIT_S`` and ``UNIDENTIFIED_MAX`` samples, for the
  graph to say whose it is;
- a sample larger than ``max_bytes``, or beyond the topic's rate limit (uav_mpc.gate.RateLimit),
  is dropped unread;
- the rest is deserialised (or passed as bytes, ``raw``; or read by ``read``, a function of
  the bytes such as uav_mpc_ros.cdr's readers) to the callback with a message info dict that
  adds ``publisher_gid`` (bytes) to rclpy's keys; bytes that do not deserialise as the topic's
  type (a publisher of another layout under the same type name) are dropped.

Every drop is counted by reason in ``rejections``; :class:`.guard.DropReport` turns the counts
of a node's guarded subscriptions into a diagnostics WARN naming the topic and the limit, at
most once per ``REPORT_PERIOD_S`` (:mod:`.guard`, with the node's guard parameters). The GID is
what DDS says: a participant that forges its GUID or its node name is not detected here (docs,
threat model); SROS2 authenticates both.
"""

from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field
from typing import Callable

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.serialization import deserialize_message
from rclpy.type_support import check_is_valid_msg_type
from rclpy.waitable import NumberOfEntities, Waitable

from uav_mpc.assumptions import (
    MAX_INPUT_BURST,
    MAX_INPUT_RATE_HZ,
    MAX_MESSAGE_BYTES,
)
from uav_mpc.gate import (
    ANY,
    FOREIGN,
    MALFORMED,
    OVERSIZED,
    RATE,
    Publisher,
    RateLimit,
    Rejections,
    SourceMatch,
)

from . import interfaces as ifc
from .rcl_take import (
    RCL_RET_OK,
    RMW_GID_STORAGE_SIZE,
    MessageInfo,
    SerializedMessage,
    info_dict,
    libraries,
    set_content_filter,
)

#: Reader history of a guarded input (samples). DDS keeps the last ``depth`` samples of a topic
#: whoever wrote them, so a flood pushes the trusted writer's sample out of a shallow history
#: before the node takes it: with a depth of 1000 or less, a flood of 3-4 kHz on a loaded
#: 2-core machine costs the estimator fixes (steps flown on the safe command); 10,000 loses
#: none. The guard drains the history at every wake-up, so it stays short (RSS grew by
#: under 2 MB under the flood); a node stalled for long holds at most this many samples per input.
GUARDED_DEPTH = 10000
TAKE_BATCH = (
    256  # samples taken per executor visit at most, so that a flood cannot starve the rest
)
GRAPH_REFRESH_S = 0.2  # a sample from an untrusted publisher re-reads the graph at most this often
UNNAMED_REFRESH_S = 0.01  # the same for a publisher the graph does not name yet
WAITING_PERIOD_S = 0.05  # held samples are looked at again this often (wall time)
UNIDENTIFIED_WAIT_S = 5.0
#: Samples held per subscription while the graph does not name their publisher: a restarted
#: node receives the latched history (depth 100 per topic) before discovery names its writers,
#: and with 16 it lost most of it (the restarted estimator never caught up, on a loaded machine).
UNIDENTIFIED_MAX = 4 * ifc.STACK_QOS.depth
def qualified(node, name: str) -> str:
    """A node name as the graph spells it: absolute, or relative to ``node``'s namespace; ``*``."""
    if name == ANY or name.startswith("/"):
        return name
    ns = node.get_namespace().rstrip("/")
    return f"{ns}/{name}"


@dataclass
class Limits:
    """What a guarded subscription accepts besides its source: bytes per sample, rate, burst."""

    max_bytes: int = MAX_MESSAGE_BYTES
    rate_hz: float = MAX_INPUT_RATE_HZ
    burst: float = MAX_INPUT_BURST


@dataclass
class _Waiting:
    since: float
    samples: list = field(default_factory=list)


class GuardedSubscription(Waitable):
    """A subscription to ``topic`` that hands ``callback(msg, info)`` only the samples of
    ``sources`` (node names; ``*``: any), within ``limits`` (module docstring)."""

    def __init__(
        self,
        node,
        msg_type,
        topic: str,
        qos,
        callback: Callable,
        sources: tuple[str, ...],
        limits: Limits | None = None,
        raw: bool = False,
        rejections: Rejections | None = None,
        read: Callable[[bytes], object] | None = None,
    ):
        super().__init__(node.default_callback_group)
        rcl, rcutils = libraries()
        check_is_valid_msg_type(msg_type)
        with node.handle:
            self.handle = _rclpy.Subscription(
                node.handle, msg_type, topic, qos.get_c_qos_profile()
            )
        self.node, self.msg_type, self.topic, self.callback, self.raw, self.read = (
            node,
            msg_type,
            topic,
            callback,
            raw,
            read,
        )
        self.topic_name = self.handle.get_topic_name()
        self.limits = limits or Limits()
        self.rate = RateLimit(self.limits.rate_hz, self.limits.burst)
        self.matches = [SourceMatch(qualified(node, s)) for s in sources]
        self.rejections = rejections if rejections is not None else Rejections()
        self.dropped = Rejections()  # this topic's own drops (``rejections`` may be shared)
        self.limit_texts: dict[str, str] = {}  # the limit behind a drop reason of the node's own
        self.named: set[bytes] = set()  # GIDs the graph named at the last refresh
        self.refreshed = -float("inf")
        self.waiting: dict[bytes, _Waiting] = {}
        self.buffer, self.info = SerializedMessage(), MessageInfo()
        if (
            rcutils.rcutils_uint8_array_init(
                ctypes.byref(self.buffer),
                4096,
                ctypes.byref(rcutils.rcutils_get_default_allocator()),
            )
            != RCL_RET_OK
        ):
            raise MemoryError("cannot allocate the serialized-message buffer")
        self.index = None
        self.timer = None  # releases held samples when nothing else arrives
        node.add_waitable(self)
        self.refresh(time.monotonic())

    # --- the graph ------------------------------------------------------------------------

    def refresh(self, now: float, sender: bytes | None = None) -> None:
        """Re-read the topic's publishers; re-match; log a change of trust."""
        self.refreshed = now
        pubs = [
            Publisher(qualified_name(i), bytes(i.endpoint_gid)[:RMW_GID_STORAGE_SIZE])
            for i in self.node.get_publishers_info_by_topic(self.topic_name)
        ]
        self.named = {p.gid for p in pubs if not p.node.endswith(UNKNOWN_NODE)}
        for m in self.matches:
            text = m.update([p for p in pubs if p.gid in self.named], now, sender)
            if text:
                self.node.get_logger().info(f"{self.topic_name}: {text}")

    def trusts(self, gid: bytes) -> bool:
        return any(m.trusts(gid) for m in self.matches)

    def identified(self) -> bool:
        """Whether every expected node has a publisher here that the graph names (matched)."""
        return all(m.identified() for m in self.matches)

    def held(self) -> int:
        """Samples held for a publisher the graph does not name yet (safe from another thread:
        ``list`` copies the dict at once)."""
        return sum(len(w.samples) for w in list(self.waiting.values()))

    def publisher_count(self) -> int:
        return self.handle.get_publisher_count()

    def filter(self, expression: str) -> bool:
        """Take only the samples matching ``expression`` (DDS SQL on the message's fields;
        :func:`.rcl_take.set_content_filter`): the others never wake the node. Returns whether
        the middleware filters; if not, every sample still comes (the callback must check)."""
        return set_content_filter(self.handle.pointer, expression)

    # --- Waitable -------------------------------------------------------------------------

    def add_to_wait_set(self, wait_set) -> None:
        self.index = wait_set.add_subscription(self.handle)

    def is_ready(self, wait_set) -> bool:
        return self.index is not None and wait_set.is_ready("subscription", self.index)

    def get_num_entities(self) -> NumberOfEntities:
        return NumberOfEntities(num_subs=1)

    def __enter__(self):
        self.handle.__enter__()
        return self

    def __exit__(self, *exc):
        self.handle.__exit__(*exc)

    def take_data(self) -> list:
        """Take up to TAKE_BATCH samples; keep the accepted as (bytes, info), count the rest."""
        rcl, _ = libraries()
        now = time.monotonic()
        accepted = self.release_waiting(now)
        with self.handle:
            pointer = self.handle.pointer
            for _ in range(TAKE_BATCH):
                if (
                    rcl.rcl_take_serialized_message(
                        pointer, ctypes.byref(self.buffer), ctypes.byref(self.info), None
                    )
                    != RCL_RET_OK
                ):
                    break
                gid = bytes(self.info.publisher_gid.data)
                if gid not in self.named or not self.trusts(gid):
                    if now - self.refreshed > (
                        UNNAMED_REFRESH_S if gid not in self.named else GRAPH_REFRESH_S
                    ):
                        self.refresh(now, gid)
                if gid not in self.named:
                    self.wait_for_name(gid, now)
                    continue
                if not self.trusts(gid):
                    self.drop(FOREIGN)
                    continue
                self.accept(gid, now, accepted)
        return accepted

    def accept(self, gid: bytes, now: float, into: list) -> None:
        """Size and rate checks on the buffered sample of trusted ``gid``; copy it if it passes."""
        for m in self.matches:
            m.heard(gid, now)
        if self.buffer.buffer_length > self.limits.max_bytes:
            self.drop(OVERSIZED)
            return
        if not self.rate.allow(now):
            self.drop(RATE)
            return
        info = {
            "source_timestamp": self.info.source_timestamp,
            "received_timestamp": self.info.received_timestamp,
            "publication_sequence_number": self.info.publication_sequence_number,
            "reception_sequence_number": self.info.reception_sequence_number,
            "publisher_gid": gid,
        }
        into.append((ctypes.string_at(self.buffer.buffer, self.buffer.buffer_length), info))

    def wait_for_name(self, gid: bytes, now: float) -> None:
        """Hold a sample of a publisher the graph does not name yet (bounded)."""
        if self.buffer.buffer_length > self.limits.max_bytes:
            self.drop(OVERSIZED)
            return
        if self.held() >= UNIDENTIFIED_MAX:
            self.drop(FOREIGN)
            return
        w = self.waiting.setdefault(gid, _Waiting(now))
        if self.timer is None:
            from rclpy.clock import Clock, ClockType

            self.timer = self.node.create_timer(
                WAITING_PERIOD_S, self.on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
        elif self.timer.is_canceled():
            self.timer.reset()
        w.samples.append(
            (
                ctypes.string_at(self.buffer.buffer, self.buffer.buffer_length),
                info_dict(self.info),
            )
        )

    def release_waiting(self, now: float) -> list:
        """The held samples now named and trusted; drop the others named, or held too long."""
        out = []
        if not self.waiting:
            return out
        if now - self.refreshed > GRAPH_REFRESH_S:
            self.refresh(now)
        for gid, w in list(self.waiting.items()):
            if gid in self.named:
                del self.waiting[gid]
                if not self.trusts(gid):
                    self.refresh(now, gid)  # the first claimant to send may be matched
                for data, info in w.samples:
                    if self.trusts(gid) and self.rate.allow(now):
                        out.append((data, {**info, "publisher_gid": gid}))
                    else:
                        self.drop(FOREIGN if not self.trusts(gid) else RATE)
            elif now - w.since > UNIDENTIFIED_WAIT_S:
                del self.waiting[gid]
                self.drop(FOREIGN, len(w.samples))
        return out

    def on_timer(self) -> None:
        """Deliver held samples whose publisher the graph has named meanwhile."""
        for data, info in self.release_waiting(time.monotonic()):
            self.deliver(data, info)
        if not self.waiting:
            self.timer.cancel()

    def drop(self, reason: str, n: int = 1) -> None:
        self.rejections.add(reason, n)
        self.dropped.add(reason, n)

    async def execute(self, taken: list) -> None:
        for data, info in taken:
            self.deliver(data, info)

    def deliver(self, data: bytes, info: dict) -> None:
        """Hand an accepted sample to the callback; drop it if it is not a ``msg_type``."""
        if self.raw:
            self.callback(data, info)
            return
        try:
            msg = (deserialize_message(data, self.msg_type) if self.read is None
                   else self.read(data))
        except Exception:  # noqa: BLE001 - the bytes are someone else's: whatever fails, drop
            # Mostly rclpy's RMWError (Fast CDR could not read the bytes); once in a fresh-clone
            # run, a TypeError from pybind11 converting what it read ("Unable to convert function
            # return value to a Python type"), which ended the simulator.
            self.drop(MALFORMED)
            return
        self.callback(msg, info)

    def limit_text(self, reason: str) -> str:
        """The limit behind a drop reason, in words."""
        return {
            OVERSIZED: f"limit {self.limits.max_bytes} bytes",
            RATE: f"limit {self.limits.rate_hz:g}/s, " f"burst {self.limits.burst:g}",
            FOREIGN: "only " + ", ".join(m.expected for m in self.matches),
            MALFORMED: f"not a {self.msg_type.__module__.split('.')[0]}/"
            f"{self.msg_type.__name__}",
            **self.limit_texts,
        }.get(reason, "")

    def destroy(self) -> None:
        _, rcutils = libraries()
        self.node.remove_waitable(self)
        if self.timer is not None:
            self.node.destroy_timer(self.timer)
        self.handle.destroy_when_not_in_use()
        rcutils.rcutils_uint8_array_fini(ctypes.byref(self.buffer))


UNKNOWN_NODE = (
    "_NODE_NAME_UNKNOWN_"  # what rmw reports for an endpoint whose node is not known yet
)


def destroy_guarded(node) -> None:
    """Destroy a node's guarded subscriptions (before ``node.destroy_node()``)."""
    for w in [w for w in node.waitables if isinstance(w, GuardedSubscription)]:
        w.destroy()


def qualified_name(info) -> str:
    """Fully qualified node name of a TopicEndpointInfo."""
    ns = info.node_namespace.rstrip("/")
    return f"{ns}/{info.node_name}"
