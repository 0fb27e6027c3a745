"""A node's input guard: whom its inputs trust, their limits, and the report of what it drops.

Each node declares the guard's parameters (:func:`guard_params`: ``source_<role>``, the node
whose messages on that role's topics it takes, and the size, rate, burst and pending limits)
and builds one :class:`Guard`, whose :meth:`Guard.subscribe` makes a guarded subscription
(:mod:`.guarded`) that trusts the publisher of the topic's role (:data:`.interfaces.PUBLISHERS`)
within those limits; :class:`DropReport` publishes the drops as one diagnostics WARN per
REPORT_PERIOD_S.
"""

from __future__ import annotations

import copy
import time
from typing import Callable

from uav_mpc.assumptions import (
    MAX_INPUT_BURST,
    MAX_INPUT_RATE_HZ,
    MAX_MESSAGE_BYTES,
    MAX_PENDING_STAMPS,
)
from uav_mpc.gate import ANY, Rejections

from . import interfaces as ifc
from .guarded import GUARDED_DEPTH, GuardedSubscription, Limits

REPORT_PERIOD_S = 1.0
#: Name of the simulator's diagnostics status that counts the commands it refused.
REJECTED_DIAGNOSTICS = "sim: rejected commands"


class DropReport:
    """A node's drops on its guarded subscriptions: one diagnostics WARN per REPORT_PERIOD_S."""

    def __init__(self, node, publisher, name: str):
        self.node, self.publisher, self.name = node, publisher, name
        self.subscriptions: list[GuardedSubscription] = []
        self.reported: dict[str, int] = {}
        self.last = -float("inf")

    def add(self, sub: GuardedSubscription) -> GuardedSubscription:
        self.subscriptions.append(sub)
        return sub

    def text(self) -> list[str]:
        """One sentence per topic with drops: counts by reason and the limits."""
        out = []
        for s in self.subscriptions:
            if s.dropped.total:
                out.append(
                    f"{s.topic_name}: dropped "
                    + "; ".join(
                        f"{n} {r} ({s.limit_text(r)})" for r, n in s.dropped.counts.items()
                    )
                )
        return out

    def check(self, stamp_ns: int) -> None:
        """Publish the WARN if anything was dropped since the last one, once the period passed."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        now = time.monotonic()
        counts = {s.topic_name: s.dropped.total for s in self.subscriptions}
        grown = any(n > self.reported.get(t, 0) for t, n in counts.items())
        if not grown or now - self.last < REPORT_PERIOD_S:
            return
        self.reported, self.last = counts, now
        lines = self.text()
        text = " | ".join(lines)
        self.node.get_logger().warning(text)
        values = [
            KeyValue(key=f"{s.topic_name}: {r}", value=str(n))
            for s in self.subscriptions
            for r, n in s.dropped.counts.items()
        ]
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN,
            name=f"{self.name}: inputs",
            message=text,
            hardware_id=self.node.get_fully_qualified_name(),
            values=values,
        )
        self.publisher.publish(DiagnosticArray(header=ifc.header(stamp_ns), status=[status]))


# --- a node's guarded inputs, configured by its parameters ----------------------------------

ROLES = ("sim", "enemy", "estimator", "planner")


def _node_name_check(v: str) -> str | None:
    ok = v == ANY or (
        v and all(part.replace("_", "a").isalnum() for part in v.strip("/").split("/"))
    )
    return None if ok else f"expected a node name (letters, digits, _ and /) or '*', got {v!r}"


def guard_params(roles: tuple[str, ...]) -> list[ifc.Param]:
    """The parameters of a node's input guard: whose messages it takes (per role), its limits."""
    big = 2**31 - 1
    return [
        ifc.Param(
            f"source_{r}",
            r,
            f"node whose messages on the {r} node's topics are accepted "
            "(relative to this node's namespace, or absolute; '*': any publisher)",
            _node_name_check,
            read_only=True,
        )
        for r in roles
    ] + [
        ifc.Param(
            "max_message_bytes",
            MAX_MESSAGE_BYTES,
            "larger serialized messages are dropped unread",
            range=(1, big),
            read_only=True,
        ),
        ifc.Param(
            "max_input_rate",
            MAX_INPUT_RATE_HZ,
            "messages per second (wall) accepted per input topic",
            ifc.positive,
            (1e-3, 1e9),
            True,
        ),
        ifc.Param(
            "max_input_burst",
            MAX_INPUT_BURST,
            "messages accepted at once above the rate",
            range=(1, big),
            read_only=True,
        ),
        ifc.Param(
            "max_pending",
            MAX_PENDING_STAMPS,
            "messages held per input waiting for their partners",
            range=(1, big),
            read_only=True,
        ),
    ]


class Guard:
    """A node's guarded inputs: subscriptions limited by its guard parameters, one drop report.

    ``stamp()`` gives the stamp (ns) of the diagnostics the report publishes (default: the node's
    clock, which is t_k on /clock in lockstep).
    """

    def __init__(
        self, node, diagnostics_publisher, name: str, stamp: Callable[[], int] | None = None
    ):
        value = lambda n: node.get_parameter(n).value  # noqa: E731
        self.node = node
        self.limits = Limits(
            value("max_message_bytes"), value("max_input_rate"), value("max_input_burst")
        )
        self.max_pending = value("max_pending")
        self.report = DropReport(node, diagnostics_publisher, name)
        self.stamp = stamp or (lambda: node.get_clock().now().nanoseconds)
        from rclpy.clock import Clock, ClockType

        node.create_timer(
            REPORT_PERIOD_S,
            lambda: self.report.check(self.stamp()),
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )

    def subscribe(
        self,
        msg_type,
        topic: str,
        callback: Callable,
        rejections: Rejections | None = None,
        raw: bool = False,
        qos=None,
        sources: tuple[str, ...] | None = None,
        contract: str | None = None,
        content_filter: str | None = None,
        read: Callable[[bytes], object] | None = None,
    ) -> GuardedSubscription:
        """A guarded subscription to ``topic`` (the graph's name, or relative to the node).

        ``contract``: the stack topic it is (:data:`.interfaces.PUBLISHERS`, default ``topic``):
        whose role's ``source_<role>`` parameters are trusted and its QoS; ``sources``: trust
        these node names instead (a fleet's per-UAV topics: the node of that UAV);
        ``content_filter``: take only the samples that match it
        (:meth:`GuardedSubscription.filter`; the callback still checks, for a middleware that
        does not filter); ``read``: the callback is given ``read(bytes)`` instead of the
        deserialised message (uav_mpc_ros.cdr), a ValueError of it drops the sample as malformed.
        """
        contract = contract or topic
        if sources is None:
            sources = tuple(self.node.get_parameter(f"source_{r}").value
                            for r in ifc.PUBLISHERS[contract])
        if qos is None:
            qos = copy.copy(ifc.qos_of(contract))
            qos.depth = max(qos.depth, GUARDED_DEPTH)
        sub = GuardedSubscription(
            self.node, msg_type, topic, qos, callback, sources, self.limits, raw, rejections, read
        )
        if content_filter:
            sub.filter(content_filter)
        return self.report.add(sub)
