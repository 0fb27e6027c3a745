"""Guarded subscriptions (uav_mpc_ros.guarded): the publisher of every sample, from DDS, decides.

Real DDS participants (one rclpy context each) in the test process: a listener trusts node
``talker`` on /chatter; a node ``rogue`` and an impostor also named ``talker`` publish more,
and bigger, on the same topic.
"""

import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from uav_mpc_msgs.msg import MissionStatus

from uav_mpc.gate import FOREIGN, OVERSIZED
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guarded import GuardedSubscription, Limits, destroy_guarded

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Participant:
    def __init__(self, name: str, domain_id: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)

    def close(self):
        destroy_guarded(self.node)
        self.node.destroy_node()
        self.context.try_shutdown()


def spin(executor, seconds: float, until=lambda: False):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not until():
        executor.spin_once(timeout_sec=0.02)


def test_only_the_trusted_node_gets_through_and_every_drop_is_counted(ros_env):
    domain = int(ros_env["ROS_DOMAIN_ID"])
    listener, talker, rogue = (Participant(n, domain) for n in ("listener", "talker", "rogue"))
    impostor = None
    got = []
    try:
        sub = GuardedSubscription(
            listener.node,
            String,
            "/chatter",
            QOS,
            lambda m, i: got.append((m.data, i)),
            sources=("talker",),
            limits=Limits(max_bytes=1000),
        )
        ex = SingleThreadedExecutor(context=listener.context)
        ex.add_node(listener.node)
        pub_t = talker.node.create_publisher(String, "/chatter", QOS)
        pub_r = rogue.node.create_publisher(String, "/chatter", QOS)
        spin(ex, 10, lambda: sub.publisher_count() == 2)
        time.sleep(1.0)  # node names reach the graph after the endpoints
        for i in range(50):
            pub_t.publish(String(data=f"talker {i}"))
            for _ in range(10):
                pub_r.publish(String(data=f"rogue {i}"))
            spin(ex, 0.01)
        pub_t.publish(String(data="x" * 5000))  # from the trusted node, but over the size limit
        impostor = Participant("talker", domain)  # same name, new participant, after the real one
        pub_i = impostor.node.create_publisher(String, "/chatter", QOS)
        spin(ex, 10, lambda: sub.publisher_count() == 3)
        time.sleep(1.0)
        pub_t.publish(String(data="talker beat"))  # alive: within 2 s of the impostor's samples
        spin(ex, 0.2)
        for i in range(20):
            pub_i.publish(String(data=f"impostor {i}"))
        pub_t.publish(String(data="talker last"))
        spin(ex, 10, lambda: got and got[-1][0] == "talker last")
        spin(ex, 0.5)
        talker_gid = {
            bytes(p.endpoint_gid)[:16]
            for p in listener.node.get_publishers_info_by_topic("/chatter")
            if p.node_name == "talker"
        } & {i["publisher_gid"] for _, i in got}
    finally:
        for p in (listener, talker, rogue, impostor):
            if p is not None:
                p.close()
    expected = [f"talker {i}" for i in range(50)] + ["talker beat", "talker last"]
    assert [d for d, _ in got] == expected
    assert (
        len(talker_gid) == 1
    ), "every accepted sample carries the talker's GID as the graph lists it"
    assert sub.dropped.counts[FOREIGN] == 500 + 20
    assert sub.dropped.counts[OVERSIZED] == 1


def test_a_subscription_is_identified_once_the_graph_names_its_nodes_publisher(ros_env):
    """What the recorder waits for before the mission starts (uav_mpc_bringup.recorder.ready)."""
    domain = int(ros_env["ROS_DOMAIN_ID"])
    listener, talker = (Participant(n, domain) for n in ("listener", "talker"))
    try:
        sub = GuardedSubscription(listener.node, String, "/chatter", QOS, lambda m, i: None,
                                  sources=("talker",))
        ex = SingleThreadedExecutor(context=listener.context)
        ex.add_node(listener.node)
        spin(ex, 0.5)
        sub.refresh(time.monotonic())
        before = sub.identified()
        pub = talker.node.create_publisher(String, "/chatter", QOS)

        def named():
            sub.refresh(time.monotonic())
            return sub.identified()

        spin(ex, 20, named)
        after = sub.identified()
        talker.node.destroy_publisher(pub)
        spin(ex, 20, lambda: not named())
        gone = sub.identified()
    finally:
        for p in (listener, talker):
            p.close()
    assert (before, after, gone) == (False, True, False)


def test_a_content_filter_keeps_the_samples_it_does_not_match_from_the_subscriber(ros_env):
    # a fleet's planners and enemy node take the UAVs' end statuses alone (MISSION_ENDED)
    domain = int(ros_env["ROS_DOMAIN_ID"])
    listener, sim = Participant("listener", domain), Participant("sim", domain)
    got = []
    try:
        sub = GuardedSubscription(listener.node, MissionStatus, "/uav2/mission/status", QOS,
                                  lambda m, i: got.append((m.step, m.state)), sources=("sim",))
        filtered = sub.filter(ifc.MISSION_ENDED)
        ex = SingleThreadedExecutor(context=listener.context)
        ex.add_node(listener.node)
        pub = sim.node.create_publisher(MissionStatus, "/uav2/mission/status", QOS)
        spin(ex, 10, lambda: sub.publisher_count() == 1)
        time.sleep(1.0)  # node names reach the graph after the endpoints
        for k in range(30):
            ended = k == 29
            pub.publish(MissionStatus(step=k, state=MissionStatus.REACHED_TARGET if ended
                                      else MissionStatus.RUNNING))
            spin(ex, 0.01)
        spin(ex, 10, lambda: got and got[-1][0] == 29)
        spin(ex, 0.3)
    finally:
        listener.close()
        sim.close()
    assert filtered, "Fast DDS filters content"
    assert got == [(29, MissionStatus.REACHED_TARGET)]
