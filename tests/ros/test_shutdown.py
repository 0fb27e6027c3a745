"""The launcher leaves no process behind and keeps the recording: a node killed, SIGINT, even SIGKILL.

Each test flies thesis-7.1 (nominal, lockstep: a few hundred steps) and strikes once the probe
has seen the mission at step 10. "No process behind" means no live process carries the
launcher's pid in its environment (the launcher marks every child so).
"""

import json
import os
import signal
import time

import pytest
from sim_pkg import interfaces as ifc
from sim_pkg.recorder import FLUSH_PERIOD_S
from sim_pkg.recording import mission_log
from uav_mpc_msgs.msg import MissionStatus

from .conftest import SCENARIOS, Launch, descendants

STRIKE_AT_STEP = 10


@pytest.fixture
def flying(probe, tmp_path):
    """A launcher whose mission has reached STRIKE_AT_STEP; it is killed with everything left if a test fails."""
    out = tmp_path / "run"
    run = Launch(str(SCENARIOS / "thesis-7.1.yaml"), "--mode", "nominal", "--record", str(out))
    steps = []  # (time.monotonic(), step) as the probe hears /mission/status
    probe.node.create_subscription(MissionStatus, ifc.MISSION, lambda m: steps.append((time.monotonic(), m.step)),
                                   ifc.STACK_QOS)
    try:
        probe.spin_until(lambda: steps and steps[-1][1] >= STRIKE_AT_STEP, 90, f"step {STRIKE_AT_STEP}\n{run.output}")
        yield run, out, probe, steps
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()


def wait_until_gone(launcher_pid, timeout=15.0):
    deadline = time.monotonic() + timeout
    while descendants(launcher_pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return descendants(launcher_pid)


def recorded_steps(out):
    return len(mission_log(out / "recording.mcap").trajectory)


def test_a_killed_node_ends_the_mission_cleanly(flying):
    run, out, _, steps = flying
    os.kill(run.node_pids()["planner"], signal.SIGKILL)
    assert run.wait(60) == 1
    assert not wait_until_gone(run.popen.pid, 0.0), run.output
    assert "/planner exited with code -9" in run.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"].startswith("aborted: /planner exited") and not summary["reached_target"]
    assert summary["steps"] > max(step for _, step in steps)  # every step announced before the kill is there


def test_sigint_stops_every_node_and_writes_the_outputs(flying):
    run, out, _, steps = flying
    run.popen.send_signal(signal.SIGINT)
    assert run.wait(60) == 130
    assert not wait_until_gone(run.popen.pid, 0.0), run.output
    assert json.loads((out / "summary.json").read_text())["end_reason"] == "interrupted (SIGINT)"
    assert recorded_steps(out) > max(step for _, step in steps)


def test_a_killed_launcher_takes_its_nodes_along_and_leaves_a_readable_recording(flying):
    run, out, probe, steps = flying
    probe.spin_until(lambda: time.monotonic() - steps[0][0] > 2 * FLUSH_PERIOD_S, 10, "the mission to fly on")
    killed = time.monotonic()
    run.popen.send_signal(signal.SIGKILL)
    run.wait(10)
    assert not wait_until_gone(run.popen.pid), "nodes outlived their launcher"
    # The recording holds (at least) every step that was over one flush period before the kill.
    flushed = max(step for t, step in steps if t < killed - FLUSH_PERIOD_S - 0.1)
    assert recorded_steps(out) > flushed


def test_a_bad_scenario_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nplanner: {mode: nominal}\n")
    run = Launch(str(bad), "--record", str(tmp_path / "out"))
    assert run.wait(60) == 2
    assert "bad.yaml: invalid scenario" in run.output and "missing required key" in run.output
    assert not (tmp_path / "out").exists()
