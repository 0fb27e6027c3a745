"""Replay regression: a recorded run's inputs, fed to a fresh planner node, give its commands back.

The inputs are the recorded estimates and platforms.

data/replay.mcap is a 4 s run (20 steps) of thesis-7.1 with its noise and the nominal planner
through the whole stack (data/README.md says how it was made). The test publishes the recorded
bytes of /uav/estimate and /enemies step by step into a new /planner process and compares the
commands it sends with the recorded ones.
"""

import numpy as np
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from uav_mpc_msgs.msg import EnemyArray

from uav_mpc_bringup.launcher import start_node, stop_nodes
from uav_mpc_bringup.recording import decode, read
from uav_mpc_ros import interfaces as ifc

from .conftest import DATA

FIRST_COMMAND_TIMEOUT_S = 60.0  # the planner process starts (imports, discovery) before answering


def raw_by_stamp(messages, topic, cls):
    from rclpy.serialization import deserialize_message

    return {ifc.stamp_ns(deserialize_message(data, cls).header.stamp): data
            for t, _, _, data in messages if t == topic}


def test_replayed_estimates_and_enemies_give_the_recorded_commands_back(probe, tmp_path):
    meta, messages = read(DATA / "replay.mcap")
    recorded = {ifc.stamp_ns(c.header.stamp): (c.accel.linear.x, c.accel.linear.y)
                for c in decode(messages, ifc.COMMAND)}
    estimates = raw_by_stamp(messages, ifc.ESTIMATE, Odometry)
    enemies = raw_by_stamp(messages, ifc.ENEMIES, EnemyArray)
    assert len(recorded) == 20
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(meta["scenario_yaml"])
    me = probe.node.get_name()  # the test plays the estimator and the enemy node
    planner = start_node(
        "planner_pkg",
        "planner_node",
        "planner",
        {"scenario": str(scenario), "mode": meta["mode"], "source_estimator": me,
         "source_enemy": me},
        tmp_path,
        {},
    )
    try:
        pub_estimate = probe.node.create_publisher(Odometry, ifc.ESTIMATE, ifc.STACK_QOS)
        pub_enemies = probe.node.create_publisher(EnemyArray, ifc.ENEMIES, ifc.STACK_QOS)
        replayed = {}
        probe.node.create_subscription(
            AccelStamped,
            ifc.COMMAND,
            lambda m: replayed.setdefault(
                ifc.stamp_ns(m.header.stamp), (m.accel.linear.x, m.accel.linear.y)
            ),
            ifc.STACK_QOS,
        )
        for i, stamp in enumerate(sorted(recorded)):
            pub_estimate.publish(estimates[stamp])
            pub_enemies.publish(enemies[stamp])
            probe.spin_until(
                lambda: stamp in replayed,
                FIRST_COMMAND_TIMEOUT_S if i == 0 else 10.0,
                f"the command for step {i}\n{planner.tail()}",
            )
    finally:
        stop_nodes([planner])
    assert planner.popen.returncode == 0, planner.tail()
    stamps = sorted(recorded)
    np.testing.assert_allclose(
        [replayed[s] for s in stamps], [recorded[s] for s in stamps], rtol=0, atol=1e-9
    )
