"""A live Foxglove view: the foxglove-sdk WebSocket server fed by the launcher's recorder.

``uav-mpc launch --foxglove`` starts :class:`FoxgloveBridge` in the launcher's process. It
advertises one channel per stack topic (interfaces.TOPICS, named as on the ROS graph:
``/uav/odom``, or ``/uav1/uav/odom`` for ``--namespace uav1``), with the ROS 2 schema Foxglove
decodes (encoding ``ros2msg``, the same text the recording carries) and ``cdr`` messages, and
forwards the bytes the recorder receives (no second subscription, no re-serialisation). Open it
in Foxglove with "Open connection" -> "Foxglove WebSocket" -> ``ws://HOST:PORT``, and the shipped
layout (share/uav_mpc_bringup/views/foxglove-layout.json). A client may publish
geometry_msgs/msg/PoseStamped (CDR) on the stack's ``goal_pose`` (``/goal_pose`` in the root
namespace: the 3D panel's pose tool): it is published onto the ROS graph as is; any other
client topic is refused with a log line.
"""

from __future__ import annotations

import time
from typing import Callable

DEFAULT_PORT = 8765  # Foxglove's default WebSocket port
GOAL_TYPE = "geometry_msgs/msg/PoseStamped"


class _ClientGoals:
    """foxglove ServerListener: goal_pose from clients onto the ROS graph, nothing else."""

    def __init__(self, node):
        from geometry_msgs.msg import PoseStamped

        from uav_mpc_ros import interfaces as ifc

        self.node = node
        self.publisher = node.create_publisher(PoseStamped, ifc.GOAL_POSE, 10)
        self.topic = self.publisher.topic_name  # as the graph names it
        self.accepted: set[tuple[int, int]] = set()  # (client id, client channel id)

    def on_client_advertise(self, client, channel) -> None:
        if (
            channel.topic == self.topic
            and channel.encoding == "cdr"
            and channel.schema_name == GOAL_TYPE
        ):
            self.accepted.add((client.id, channel.id))
        else:
            self.node.get_logger().warning(
                f"foxglove client {client.id}: not publishing {channel.topic} "
                f"({channel.schema_name}, "
                f"{channel.encoding}); clients may publish only {GOAL_TYPE} in cdr on {self.topic}"
            )

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        self.accepted.discard((client.id, client_channel_id))

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        if (client.id, client_channel_id) in self.accepted:
            self.publisher.publish(bytes(data))


class FoxgloveBridge:
    """The WebSocket server on ``host:port`` (port 0: any free one) with a channel per stack topic.

    ``store``: a rosbags type store that knows every stack message
    (uav_mpc_bringup.recorder.typestore); ``topics``: the stack's topics -> type (default the
    single stack's, uav_mpc_ros.interfaces.TOPICS; a fleet's: every UAV's too).
    """

    def __init__(self, node, store, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 topics: dict[str, str] | None = None):
        import foxglove

        from uav_mpc_ros import interfaces as ifc

        from .recorder import schema_text

        self.server = foxglove.start_server(
            name="uav-mpc",
            host=host,
            port=port,
            supported_encodings=["cdr"],
            capabilities=[foxglove.Capability.ClientPublish],
            server_listener=_ClientGoals(node),
        )
        self.url = f"ws://{host}:{self.server.port}"
        self.channels = {
            topic: foxglove.Channel(
                node.resolve_topic_name(topic),
                message_encoding="cdr",
                schema=foxglove.Schema(
                    name=typename,
                    encoding="ros2msg",
                    data=schema_text(store, typename).encode(),
                ),
            )
            for topic, typename in (topics or ifc.TOPICS).items()
        }

    def listeners(self) -> dict[str, Callable[[bytes], None]]:
        """Topic -> function forwarding a received CDR message to its channel."""
        return {
            topic: (lambda data, ch=ch: ch.log(bytes(data), log_time=time.time_ns()))
            for topic, ch in self.channels.items()
        }

    def stop(self) -> None:
        for ch in self.channels.values():
            ch.close()
        self.server.stop()
