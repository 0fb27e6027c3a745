"""The recorder keeps recording whatever its listeners do."""

import time

import pytest

TOPIC = "/chatter"  # a topic the recorder discovers; its listener goes by the stack name
LISTENED = "chatter"
MESSAGES = 10


@pytest.fixture(autouse=True)
def _quiet_logs(monkeypatch):
    monkeypatch.setenv("RCUTILS_LOGGING_SEVERITY_THRESHOLD", "FATAL")


def wait_for(condition, timeout: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return condition()


def test_a_listener_that_raises_loses_neither_the_message_nor_the_recording(ros_env, tmp_path):
    import rclpy
    from mcap.reader import make_reader
    from std_msgs.msg import String

    from uav_mpc_bringup.recorder import Recorder
    from uav_mpc_ros import spinning

    heard = []

    def faulty(data: bytes) -> None:  # a listener with a bug on every other message
        heard.append(data)
        if len(heard) % 2:
            raise ValueError("a listener's bug")

    path = tmp_path / "recording.mcap"
    rclpy.init()
    try:
        node, talker = rclpy.create_node("recorder"), rclpy.create_node("talker")
        recorder = Recorder(node, path, "test", {}, {LISTENED: faulty})
        stop = spinning.spin_in_thread(node, "recorder")
        publisher = talker.create_publisher(String, TOPIC, 10)
        try:
            assert wait_for(lambda: publisher.get_subscription_count() > 0), "never subscribed"
            for i in range(MESSAGES):
                publisher.publish(String(data=f"message {i}"))
                assert wait_for(lambda: len(heard) > i), f"message {i} was not heard"
        finally:
            stop()
            recorder.close()
    finally:
        rclpy.try_shutdown()
    assert recorder.listener_errors() == {TOPIC: MESSAGES // 2}
    with open(path, "rb") as f:
        recorded = [m.data for _, c, m in make_reader(f).iter_messages() if c.topic == TOPIC]
    assert recorded == heard and len(recorded) == MESSAGES


def test_a_listener_that_raises_keeps_the_message_from_the_next_ones_of_its_topic():
    from uav_mpc_bringup.launcher import _chained

    heard = []

    def watch(data: bytes) -> None:  # the launcher's follower, with a bug
        raise ValueError("bad status")

    chained = _chained({"status": watch}, {"status": heard.append, "other": heard.append})
    with pytest.raises(ValueError, match="bad status"):  # still raised: the recorder counts it
        chained["status"](b"sample")
    assert heard == [b"sample"]  # the listener after it (the Foxglove bridge) got the message
