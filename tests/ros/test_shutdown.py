"""The launcher leaves no process behind and keeps the recording.

Cases: a node killed, SIGINT, SIGTERM, even SIGKILL.

Each test flies thesis-7.1 (nominal, lockstep: a few hundred steps) and strikes once the probe
has seen the mission at step 10. "No process behind" means no live process carries the
launcher's pid in its environment (the launcher marks every child so). Killing the planner or
the estimator does not end the mission (test_faults.py).
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from uav_mpc_bringup.recorder import FLUSH_PERIOD_S
from uav_mpc_bringup.recording import mission_log

from .conftest import SCENARIOS, Launch, descendants
from .conftest import flying as launched

STRIKE_AT_STEP = 10


@pytest.fixture
def flying(probe, tmp_path):
    """A launcher whose mission reached STRIKE_AT_STEP; killed with all it left if a test fails."""
    out = tmp_path / "run"
    with launched(probe, SCENARIOS / "thesis-7.1.yaml", out, STRIKE_AT_STEP) as (run, steps):
        yield run, out, probe, steps


def wait_until_gone(launcher_pid, timeout=15.0):
    deadline = time.monotonic() + timeout
    while descendants(launcher_pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return descendants(launcher_pid)


def recorded_steps(out):
    return len(mission_log(out / "recording.mcap").trajectory)


@pytest.mark.parametrize("node", ["sim", "enemy"])
def test_a_killed_sim_or_enemy_node_ends_the_mission_cleanly_with_a_readable_recording(
    flying, node
):
    from rosbags.highlevel import AnyReader

    run, out, _, steps = flying
    os.kill(run.node_pids()[node], signal.SIGKILL)
    assert run.wait(60) == 1
    assert not wait_until_gone(run.popen.pid, 0.0), run.output
    assert f"/{node} exited with code -9" in run.output
    summary = json.loads((out / "summary.json").read_text())
    assert (
        summary["end_reason"].startswith(f"aborted: /{node} exited")
        and not summary["reached_target"]
    )
    # Every step announced before the kill is there, but that a killed simulator may have sent
    # its last step to the probe and not yet to the recorder (a writer delivers reader by reader).
    assert summary["steps"] >= max(step for _, step in steps) + (node != "sim")
    # a complete file (summary section), not just readable
    with AnyReader([out / "recording.mcap"]) as reader:
        assert reader.message_count > 0 and reader.duration > 0


@pytest.mark.parametrize(
    "sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"]
)
def test_a_signal_stops_every_node_and_writes_the_outputs(flying, sig, code):
    run, out, _, steps = flying
    run.popen.send_signal(sig)
    assert run.wait(60) == code
    assert not wait_until_gone(run.popen.pid, 0.0), run.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == f"interrupted ({signal.Signals(sig).name})"
    assert recorded_steps(out) > max(step for _, step in steps)


def test_a_killed_launcher_takes_its_nodes_along_and_leaves_a_readable_recording(flying):
    run, out, probe, steps = flying
    probe.spin_until(
        lambda: time.monotonic() - steps[0][0] > 2 * FLUSH_PERIOD_S, 10, "the mission to fly on"
    )
    killed = time.monotonic()
    run.popen.send_signal(signal.SIGKILL)
    run.wait(10)
    assert not wait_until_gone(run.popen.pid), "nodes outlived their launcher"
    # The recording holds (at least) every step that was over one flush period before the kill.
    flushed = max(step for t, step in steps if t < killed - FLUSH_PERIOD_S - 0.1)
    assert recorded_steps(out) > flushed


#: Missions whose launcher is killed in test_nodes_killed_with_their_launcher_stop_without_a_crash
#: (with rclpy's own signal handler, some node crashes in about half of such missions).
KILLED_MISSIONS = 3


def test_nodes_killed_with_their_launcher_stop_without_a_crash(probe, tmp_path):
    """The parent-death SIGTERM reaches the four nodes at once while they pass lockstep steps
    along: each ends its spin after the running callback and exits without a fault or a
    traceback (uav_mpc_ros.spinning: rclpy's own handler shut the context down under that
    callback, and the executor segfaulted)."""
    for k in range(KILLED_MISSIONS):
        out = tmp_path / f"run{k}"
        with launched(probe, SCENARIOS / "thesis-7.1.yaml", out, STRIKE_AT_STEP) as (run, _):
            run.popen.send_signal(signal.SIGKILL)
            run.wait(10)
            assert not wait_until_gone(run.popen.pid), "nodes outlived their launcher"
        logs = {log.stem: log.read_text() for log in (out / "logs").glob("*.log")}
        assert {"sim", "enemy", "estimator", "planner"} <= set(logs)
        crashed = {name: text[-800:] for name, text in logs.items()
                   if "Fatal Python error" in text or "Traceback" in text}
        assert not crashed, f"mission {k}: {crashed}"


def test_a_bad_scenario_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nplanner: {mode: nominal}\n")
    run = Launch(str(bad), "--record", str(tmp_path / "out"))
    assert run.wait(60) == 2
    assert "bad.yaml: invalid scenario" in run.output and "missing required key" in run.output
    assert not (tmp_path / "out").exists()


#: A node whose callback finds the context shut down under it, as rclpy's SIGINT handler does
#: in a process started with SIGINT ignored (the background of a non-interactive shell).
RACING_NODE = """
import sys
import rclpy
from rclpy.node import Node
from std_msgs.msg import Empty
from uav_mpc_ros.spinning import run_node

class Racing(Node):
    def __init__(self):
        super().__init__("racing")
        self.pub = self.create_publisher(Empty, "racing", 1)
        self.create_timer(0.05, self.tick)

    def tick(self):
        rclpy.shutdown()  # what the signal handler does between two statements of a callback
        self.pub.publish(Empty())

sys.exit(run_node(Racing, sys.argv))
"""


def test_a_callback_caught_by_the_shutdown_ends_the_node_cleanly(ros_env):
    run = subprocess.run([sys.executable, "-c", RACING_NODE], env={**os.environ, **ros_env},
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
