"""Replay a recording onto a running ROS 2 graph: the rosbag-free ``ros2 bag play``.

``uav-mpc replay DIR [--rate R] [--delay S] [--namespace NS]`` (uav_mpc_bringup.command) calls
:func:`replay`. DIR is a rosbag2 directory (``metadata.yaml`` beside the ``.mcap``, what
``uav-mpc launch --record DIR`` writes, uav_mpc_bringup.bag). Every recorded topic but the
nodes' own ``/rosout`` and ``/parameter_events`` is published again, each with the QoS its
publishers offered when it was recorded (a transient-local topic stays latched for late joiners
such as RViz), the recorded CDR bytes unchanged, spaced as they were received by the recorder,
divided by ``rate``.
Under the recorded names (``/uav1/uav/odom`` for a stack recorded in ``/uav1``), or with
``namespace`` the stack's topics moved into that namespace (uav_mpc_ros.interfaces.resolve:
``/uav2/uav/odom``, its clock ``/uav2/clock``; /diagnostics stays global).
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

from uav_mpc_ros import interfaces as ifc

from .bag import METADATA_FILE

#: Topics every node publishes for itself: replaying them would mix two graphs' logs and events.
SKIPPED = ifc.NODE_OWN
DELAY_S = 1.0  # default wait after creating the publishers, for subscribers to match (discovery)
ACK_TIMEOUT_S = 5.0  # at the end: wait this long at most for reliable subscribers to acknowledge


def _qos(connection):
    """The QoS to publish a recorded connection with: its first offered one, else the stack's."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    offered = connection.ext.offered_qos_profiles
    if not offered:
        return ifc.qos_of(connection.topic)
    q = offered[0]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(1, q.depth),
        reliability=ReliabilityPolicy[q.reliability.name],
        durability=DurabilityPolicy[q.durability.name],
    )


class Stopped(Exception):
    """SIGINT or SIGTERM arrived: stop publishing."""


def _stop(sig, frame) -> None:
    raise Stopped(sig)


def _renamed(directory: Path, namespace: str | None):
    """Recorded topic -> the topic to publish it on (module docstring; None: as recorded)."""
    import yaml

    if namespace is None:
        return lambda topic: topic
    info = yaml.safe_load((directory / METADATA_FILE).read_text())["rosbag2_bagfile_information"]
    recorded = (info.get("custom_data") or {}).get("namespace", "/")
    return lambda topic: ifc.resolve(ifc.stack_name(topic, recorded) or topic, namespace)


def replay(directory: Path, rate: float = 1.0, delay: float = DELAY_S,
           namespace: str | None = None) -> int:
    """Publish the recording in ``directory`` at ``rate`` times its recorded speed; exit status.

    ``namespace``: publish the stack's topics in that namespace instead of the recorded one.

    0 when everything was published, 130/143 when interrupted by SIGINT/SIGTERM.
    Raises FileNotFoundError (no metadata.yaml) or ValueError (rate not > 0).
    """
    import rclpy
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions
    from rosbags.rosbag2 import Reader

    from .recorder import message_class

    directory = Path(directory)
    if not rate > 0:
        raise ValueError(f"--rate: expected a number > 0, got {rate!r}")
    if not (directory / METADATA_FILE).is_file():
        raise FileNotFoundError(f"{directory}: not a rosbag2 directory (no {METADATA_FILE})")
    topic_of = _renamed(directory, namespace)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("replay")
    count = 0
    previous = {sig: signal.signal(sig, _stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with Reader(directory) as bag:
            connections = [c for c in bag.connections if c.topic not in SKIPPED and c.msgcount]
            publishers = {
                c.id: node.create_publisher(message_class(c.msgtype), topic_of(c.topic), _qos(c))
                for c in connections
            }
            total = sum(c.msgcount for c in connections)
            span = bag.duration * 1e-9
            print(
                f"uav-mpc replay: {total} messages on {len(connections)} topics from {directory}, "
                f"{span:.3g} s recorded, at {rate:g}x",
                flush=True,
            )
            time.sleep(delay)
            wall0, first = time.monotonic(), None
            for connection, t, raw in bag.messages(connections):
                first = t if first is None else first
                delay = wall0 + (t - first) * 1e-9 / rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                publishers[connection.id].publish(bytes(raw))
                count += 1
            for pub in publishers.values():
                pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        print(f"replayed {count} messages in {time.monotonic() - wall0:.3g} s", flush=True)
        return 0
    except Stopped as stopped:
        sig = signal.Signals(stopped.args[0])
        print(f"interrupted ({sig.name}) after {count} messages", flush=True)
        return 128 + sig.value
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        node.destroy_node()
        rclpy.try_shutdown()
