"""``uav-mpc launch --foxglove``: a WebSocket client (as Foxglove is) gets the channels live.

The client speaks the Foxglove WebSocket protocol (subprotocol foxglove.sdk.v1): it reads the
advertised channels, subscribes to two, decodes the CDR bytes it receives, and publishes a goal
on /goal_pose that a ROS node of the test receives.
"""

import json
import os
import signal
import socket
import struct
import time

import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from uav_mpc_msgs.msg import PlannerStatus
from websockets.sync.client import connect

from uav_mpc_ros import interfaces as ifc

from .conftest import Launch, descendants, short_scenario

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01  # server -> client binary opcode
CLIENT_MESSAGE_DATA = 0x01  # client -> server binary opcode


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def connect_when_up(url: str, run: Launch, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while True:
        try:
            return connect(url, subprotocols=[SUBPROTOCOL], open_timeout=5)
        except OSError:
            if time.monotonic() > deadline or run.popen.poll() is not None:
                raise AssertionError(f"no Foxglove server at {url}:\n{run.output}") from None
            time.sleep(0.2)


def next_json(ws, op: str) -> dict:
    while True:
        msg = ws.recv(timeout=30)
        if isinstance(msg, str) and json.loads(msg)["op"] == op:
            return json.loads(msg)


@pytest.fixture
def live(ros_env, tmp_path):
    port = free_port()
    scenario = short_scenario(tmp_path, "thesis-7.1", 30.0)
    run = Launch(
        str(scenario),
        "--mode",
        "nominal",
        "--record",
        str(tmp_path / "run"),
        "--foxglove",
        "--foxglove-port",
        str(port),
    )
    try:
        yield run, f"ws://127.0.0.1:{port}"
        if run.popen.poll() is None:
            os.killpg(run.popen.pid, signal.SIGINT)  # the mission need not fly to its end
            run.wait(60)
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()


def test_a_websocket_client_receives_every_stack_channel_live(live):
    run, url = live
    with connect_when_up(url, run) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        assert "cdr" in next_json(ws, "serverInfo")["supportedEncodings"]
        channels = {c["topic"]: c for c in next_json(ws, "advertise")["channels"]}
        assert {t: c["schemaName"] for t, c in channels.items()} == {
            ifc.resolve(t): typename for t, typename in ifc.TOPICS.items()}  # the graph's names
        assert all(
            c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg" for c in channels.values()
        )
        wanted = {1: (ifc.ODOM, Odometry), 2: (ifc.PLANNER_STATUS, PlannerStatus)}
        ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [
                        {"id": sid, "channelId": channels[ifc.resolve(topic)]["id"]}
                        for sid, (topic, _) in wanted.items()
                    ],
                }
            )
        )
        received: dict[int, list] = {1: [], 2: []}
        while not all(len(v) >= 5 for v in received.values()):
            msg = ws.recv(timeout=60)
            if isinstance(msg, bytes) and msg[0] == MESSAGE_DATA:
                sid, _ = struct.unpack_from("<IQ", msg, 1)
                received[sid].append(deserialize_message(msg[13:], wanted[sid][1]))
    assert {m.header.frame_id for m in received[1]} == {ifc.FRAME}
    assert {m.mode for m in received[2]} == {"nominal"}
    assert run.wait(120) == 0, run.output
    assert "Foxglove live view: " + url in run.output


def test_a_goal_published_by_the_client_reaches_the_ros_graph(live, probe):
    run, url = live
    goals = []
    probe.node.create_subscription(PoseStamped, ifc.GOAL_POSE, goals.append, 10)
    goal = PoseStamped()
    goal.header.frame_id = ifc.FRAME
    goal.pose.position.x, goal.pose.position.y = 2500.0, 2000.0
    with connect_when_up(url, run) as ws:
        ws.send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [
                        {
                            "id": 7,
                            "topic": ifc.resolve(ifc.GOAL_POSE),
                            "encoding": "cdr",
                            "schemaName": "geometry_msgs/msg/PoseStamped",
                        }
                    ],
                }
            )
        )

        def sent_and_heard():
            ws.send(struct.pack("<BI", CLIENT_MESSAGE_DATA, 7) + serialize_message(goal))
            probe.spin_for(0.2)
            return goals

        probe.spin_until(sent_and_heard, 30, f"the client's goal on {ifc.GOAL_POSE}\n{run.output}")
    assert (goals[0].pose.position.x, goals[0].pose.position.y) == (2500.0, 2000.0)
