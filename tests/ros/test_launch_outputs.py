"""The launch file's recorder node: the outputs of ``uav-mpc launch`` from a graph launch started.

``ros2 launch uav_mpc_bringup mission.launch.py out:=DIR`` starts ``/recorder``
(uav_mpc_bringup.recorder_node) beside the stack, the simulator waiting for its ``sim/start``.
Here the stack and the recorder node are started as that launch file starts them (the same
installed executables and parameters, each a process of its own over DDS, the recorder by
``ros2 run``'s arguments): a fleet writes the headless fleet's files, its generated views show
every UAV on topics the graph carried, and a SIGINT or SIGTERM to every process mid-mission
(launch's Ctrl-C) leaves a complete recording and the outputs of what was flown. When a real
``ros2`` command line is on the PATH (it is not on the package index: docs/ros.md), the launch
file itself is run too.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess

import pytest
import yaml

from uav_mpc.fleet import simulate_fleet, summarise_fleet
from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc_bringup import launcher, views
from uav_mpc_bringup.recording import mission_log, read
from uav_mpc_ros import interfaces as ifc

from .conftest import DATA, SCENARIOS

FLEET = DATA / "fleet-converge.yaml"
WAIT_S = 240.0
STRIKE_AT_STEP = 10


def start(scenario_path, out, mode="nominal"):
    """The stack of ``scenario_path`` and its recorder node as mission.launch.py out:=DIR starts
    them; (recorder process, the stack's processes)."""
    scenario = load_scenario(scenario_path)
    log_dir = out / "logs"
    log_dir.mkdir(parents=True)
    env = {"PYTHONUNBUFFERED": "1"}
    params = launcher.stack_parameters(scenario, mode, realtime=False)
    params["sim"]["exit_at_end"] = False  # the launch file's, with out: the recorder ends it
    nodes = launcher.start_nodes(scenario, params, log_dir, env)
    recorder = launcher.start_node("uav_mpc_bringup", "recorder_node", "recorder",
                                   {"scenario": str(scenario_path), "out": str(out),
                                    "mode": mode}, log_dir, env)
    return recorder, nodes


@pytest.fixture(scope="module")
def fleet(module_ros_env, tmp_path_factory):
    """fleet-converge recorded to its end by the recorder node: its output directory."""
    out = tmp_path_factory.mktemp("recorder") / "run"
    recorder, nodes = start(FLEET, out)
    try:
        code = recorder.popen.wait(WAIT_S)
    finally:
        launcher.stop_nodes([recorder, *nodes])
    assert code == 0, recorder.tail(40)
    return out


def test_the_recorder_node_writes_the_headless_fleet_outputs(fleet):
    headless = summarise_fleet(simulate_fleet(load_scenario(FLEET), mode="nominal"))
    summary = json.loads((fleet / "summary.json").read_text())
    assert set(summary) == set(headless)
    ids = [u.id for u in load_scenario(FLEET).members]
    assert [u["id"] for u in summary["uavs"]] == ids
    assert summary["all_reached"] and summary["separation_violations"] == 0
    assert summary["min_separation_m"] >= yaml.safe_load(FLEET.read_text())["fleet"][
        "separation_m"]
    assert summary["arrival_spread_s"] <= yaml.safe_load(FLEET.read_text())["fleet"][
        "arrival_window_s"]
    for uav, row in zip(ids, summary["uavs"]):
        track = read_csv(fleet / uav / "trajectory.csv")
        assert len(track) == row["steps"] and row["reached_target"]
    assert (fleet / "enemies.csv").stat().st_size > 0 and (fleet / "mission.png").stat().st_size
    assert (fleet / "metadata.yaml").exists()  # the rosbag2 directory, as uav-mpc launch's


def test_the_fleet_views_show_every_uav_on_topics_the_graph_carried(fleet):
    """Each UAV has its own odometry, path and markers displays, on topics with its planner's
    or the simulator's messages in the recording."""
    _, messages = read(fleet / "recording.mcap")
    carried = {topic for topic, *_ in messages}
    rviz = yaml.safe_load((fleet / views.RVIZ).read_text())["Visualization Manager"]
    shown = {d["Topic"]["Value"] for d in rviz["Displays"] if "Topic" in d}
    foxglove = json.loads((fleet / views.FOXGLOVE).read_text())["configById"]["3D!map"]
    for uav in ("uav1", "uav2", "uav3"):
        for name in (ifc.ODOM, ifc.ESTIMATE, ifc.PATH, ifc.PLANNER_MARKERS):
            assert f"/{uav}/{name}" in shown and f"{uav}/{name}" in carried, (uav, name)
        for name in (ifc.ODOM, ifc.PATH, ifc.PLANNER_MARKERS):
            assert f"/{uav}/{name}" in foxglove["topics"]
    assert f"/{ifc.ENEMY_MARKERS}" in shown and ifc.ENEMY_MARKERS in carried
    assert all(t.startswith("/") for t in shown)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_to_the_recorder_node_keeps_the_recording_and_writes_the_outputs(
    probe, tmp_path, sig
):
    from rosbags.highlevel import AnyReader
    from uav_mpc_msgs.msg import MissionStatus

    out = tmp_path / "run"
    steps: list[int] = []
    probe.node.create_subscription(MissionStatus, ifc.MISSION, lambda m: steps.append(m.step),
                                   ifc.STACK_QOS)
    recorder, nodes = start(SCENARIOS / "thesis-7.1.yaml", out)
    try:
        probe.spin_until(lambda: steps and steps[-1] >= STRIKE_AT_STEP, 90,
                         f"step {STRIKE_AT_STEP}")
        for n in [*nodes, recorder]:  # as launch on a Ctrl-C: every process, at once
            os.killpg(n.popen.pid, sig)
        code = recorder.popen.wait(60)
        heard = max(steps)
    finally:
        launcher.stop_nodes([recorder, *nodes])
    assert code == 0, recorder.tail(40)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["end_reason"] == f"interrupted ({signal.Signals(sig).name})"
    assert not summary["reached_target"]
    assert len(mission_log(out / "recording.mcap").trajectory) > STRIKE_AT_STEP
    assert summary["steps"] >= heard - 1  # the last step heard may still be on its way here
    assert (out / "trajectory.csv").exists() and (out / "mission.png").exists()
    with AnyReader([out / "recording.mcap"]) as reader:  # a complete file (summary section)
        assert reader.message_count > 0 and reader.duration > 0


def test_a_recorder_node_without_its_parameters_exits_2_naming_them(ros_env, tmp_path):
    exe = launcher.executable("uav_mpc_bringup", "recorder_node")
    run = subprocess.run([str(exe), "--ros-args", "-p", f"out:={tmp_path}"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2
    assert "error: /recorder: parameters scenario and out" in run.stderr


@pytest.mark.skipif(shutil.which("ros2") is None,
                    reason="no ros2 command line (not on the package index: docs/ros.md)")
def test_ros2_launch_with_out_writes_the_fleet_outputs(ros_env, tmp_path):
    """The launch file as a user types it: exits 0 after the mission, the files written."""
    out = tmp_path / "run"
    run = subprocess.run(["ros2", "launch", "uav_mpc_bringup", "mission.launch.py",
                          f"scenario:={FLEET}", f"out:={out}"],
                         capture_output=True, text=True, timeout=WAIT_S, start_new_session=True)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_reached"] and summary["separation_violations"] == 0
    for uav in ("uav1", "uav2", "uav3"):
        assert read_csv(out / uav / "trajectory.csv")
    assert (out / "mission.png").exists() and (out / views.RVIZ).exists()
