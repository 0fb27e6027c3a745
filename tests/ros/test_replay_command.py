"""``uav-mpc replay DIR``: a recording published again onto a running graph reaches subscribers.

The committed 4 s thesis-7.1 run (data/replay.mcap) is made a rosbag2 directory
(uav_mpc_bringup.bag)
and replayed at 10x, after a 5 s delay for discovery, to a subscriber with the QoS of the
shipped RViz config (reliable, transient-local: one that matches late still gets the history);
with ``--namespace uav2``, under /uav2.
"""

import shutil
import subprocess

import pytest
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from uav_mpc_msgs.msg import EnemyArray

from uav_mpc_bringup.bag import write_metadata
from uav_mpc_bringup.recording import decode, read
from uav_mpc_ros import interfaces as ifc

from .conftest import DATA, UAV_MPC

TOPICS = {ifc.ODOM: Odometry, ifc.ENEMIES: EnemyArray, ifc.COMMAND: AccelStamped}


@pytest.mark.parametrize("namespace", [None, "uav2"])
def test_a_replayed_recording_reaches_a_subscriber_in_recorded_order(probe, tmp_path, namespace):
    bag = tmp_path / "run"
    bag.mkdir()
    shutil.copy(DATA / "replay.mcap", bag / "recording.mcap")
    write_metadata(bag / "recording.mcap")
    _, messages = read(bag / "recording.mcap")
    recorded = {t: [ifc.stamp_ns(m.header.stamp) for m in decode(messages, t)] for t in TOPICS}
    heard = {t: [] for t in TOPICS}
    like_rviz = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for topic, cls in TOPICS.items():
        probe.node.create_subscription(
            cls, ifc.resolve(topic, namespace or "/"),
            lambda m, t=topic: heard[t].append(ifc.stamp_ns(m.header.stamp)), like_rviz
        )
    run = subprocess.Popen(
        [str(UAV_MPC), "replay", str(bag), "--rate", "10", "--delay", "5",
         *(["--namespace", namespace] if namespace else [])],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        probe.spin_until(
            lambda: run.poll() is not None and heard == recorded,
            60,
            f"the replayed messages: heard {({t: len(v) for t, v in heard.items()})}",
        )
    finally:
        run.kill()
        output = run.communicate()[0]
    assert run.returncode == 0, output
    assert "uav-mpc replay:" in output and "at 10x" in output
    assert all(len(v) >= 20 for v in heard.values())
