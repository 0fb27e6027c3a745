"""How the nodes spin (uav_mpc_ros.spinning): rclpy's EventsExecutor, around its faults.

Real DDS in the test process: a node on :func:`spin` with a steady timer and a guarded
subscription (the stack's kind of input) from a publisher in another context. spin() runs in a
thread, bounded by WAIT_S. With rclpy 7.1.5's own ``EventsExecutor.spin()`` in its place the
first test does not pass: the run hangs (that spin ignores the shutdown and cannot be stopped).
"""

import gc
import os
import signal
import threading
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from uav_mpc_ros.guarded import GuardedSubscription, destroy_guarded
from uav_mpc_ros.interfaces import DDS_PROFILE_ENV
from uav_mpc_ros.spinning import finish, run_node, spin

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
WAIT_S = 30.0


def node_in(name: str, domain: int):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    return rclpy.create_node(name, context=context)


def spun(node) -> tuple[threading.Thread, list]:
    """spin(node) in a thread; what it returned or raised lands in the list."""
    out: list = []

    def run():
        try:
            out.append(spin(node))
        except ExternalShutdownException as exc:
            out.append(exc)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread, out


def test_spin_runs_timers_and_guarded_inputs_until_the_node_finishes(ros_env):
    domain = int(ros_env["ROS_DOMAIN_ID"])
    listener, talker = node_in("listener", domain), node_in("talker", domain)
    got, ticks = [], []
    thread = None
    try:
        GuardedSubscription(listener, String, "/chatter", QOS,
                            lambda m, info: got.append((m.data, info["publisher_gid"])),
                            sources=("talker",))

        def tick():
            ticks.append(time.monotonic())
            if len(got) >= 5:
                finish(listener, "done: five heard")

        listener.create_timer(0.05, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        pub = talker.create_publisher(String, "/chatter", QOS)
        thread, result = spun(listener)
        deadline = time.monotonic() + WAIT_S
        i = 0
        while thread.is_alive() and time.monotonic() < deadline:
            pub.publish(String(data=f"m{i}"))
            i += 1
            time.sleep(0.05)
        thread.join(1.0)
        assert not thread.is_alive(), f"spin did not end: {len(ticks)} ticks, {len(got)} heard"
        assert result == ["done: five heard"]
        assert len(got) >= 5 and got[0][0].startswith("m") and len(got[0][1]) > 0
        assert len(ticks) >= 2
    finally:
        if thread is None or not thread.is_alive():  # a spin that never ends keeps its node
            destroy_guarded(listener)
            for n in (listener, talker):
                n.destroy_node()
                n.context.try_shutdown()


def test_spin_ends_as_rclpy_spin_does_when_the_context_shuts_down(ros_env):
    node = node_in("quitter", int(ros_env["ROS_DOMAIN_ID"]))
    try:
        node.create_timer(0.05, lambda: None)
        thread, result = spun(node)
        time.sleep(0.3)
        assert thread.is_alive()  # nothing finished it yet
        node.context.shutdown()
        thread.join(WAIT_S)
        assert not thread.is_alive() and isinstance(result[0], ExternalShutdownException)
    finally:
        node.destroy_node()
        node.context.try_shutdown()


def test_a_node_run_by_run_node_keeps_its_start_up_out_of_full_collections(ros_env):
    frozen: list[int] = []

    def factory():
        node = rclpy.create_node("freezer")

        def tick():
            frozen.append(gc.get_freeze_count())
            finish(node, "frozen counted")

        node.create_timer(0.05, tick)
        return node

    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    profile = os.environ.get(DDS_PROFILE_ENV)
    try:
        assert run_node(factory, argv=["freezer"]) == 0
    finally:  # what run_node does to its process, undone for the tests after this one
        gc.unfreeze()
        for s, h in handlers.items():  # ignored as it stops
            signal.signal(s, h)
        if profile is None:  # the stack's DDS profile, set for its children
            os.environ.pop(DDS_PROFILE_ENV, None)
        else:
            os.environ[DDS_PROFILE_ENV] = profile
    assert frozen and frozen[0] > 10_000  # modules, rclpy, the node: all of start-up
