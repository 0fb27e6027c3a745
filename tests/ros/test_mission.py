"""A full mission through the stack (``uav-mpc launch``) flies like ``uav-mpc simulate``.

The stack runs in lockstep on /clock.

head-on-30 with the nominal planner: noiseless, so the stack and the headless loop see the
same numbers; 106 steps, a few seconds.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate
from uav_mpc_bringup.recording import decode, mission_log, read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, launch

SCENARIO = SCENARIOS / "head-on-30.yaml"
PATH_TOLERANCE_M = 3.0  # "within a few metres"
TOPICS = {ifc.resolve(t) for t in ifc.TOPICS}  # as the graph (and the recording) names them


@pytest.fixture(scope="module")
def run(module_ros_env, tmp_path_factory):
    out = tmp_path_factory.mktemp("head-on-30")
    rc, output = launch(str(SCENARIO), "--mode", "nominal", "--record", str(out))
    assert rc == 0, output
    return out, output


@pytest.fixture(scope="module")
def headless():
    return simulate(load_scenario(SCENARIO), mode="nominal")


def test_mission_reaches_the_target_without_violation(run):
    out, output = run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached_target"] and summary["end_reason"] == "reached_target"
    assert summary["violation_steps"] == 0 and summary["infeasible_steps"] == 0
    for name in ("trajectory.csv", "enemies.csv", "mission.png", "recording.mcap"):
        assert (out / name).stat().st_size > 0
    assert (
        f"recording: {out / 'recording.mcap'}" in output
        and f"plot:      {out / 'mission.png'}" in output
    )


def test_summary_and_path_agree_with_uav_mpc_simulate(run, headless):
    out, _ = run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == len(headless.trajectory)
    assert summary["time_s"] == headless.time_s
    assert (
        summary["mode"] == headless.mode and summary["reached_target"] == headless.reached_target
    )
    stack = np.array([[r["x"], r["y"]] for r in read_csv(out / "trajectory.csv")])
    alone = np.array([[r["x"], r["y"]] for r in headless.trajectory])
    assert np.max(np.linalg.norm(stack - alone, axis=1)) < PATH_TOLERANCE_M
    _, c = headless.clearances()
    assert summary["min_clearance_m"] == pytest.approx(float(c.min()), abs=0.5)


def test_a_composed_stack_runs_its_four_nodes_in_two_processes_and_flies_the_same(
        run, tmp_path):
    out, _ = run
    composed = tmp_path / "composed"
    rc, output = launch(str(SCENARIO), "--mode", "nominal", "--compose", "--record", str(composed))
    assert rc == 0, output
    started = {line.split()[0] for line in output.splitlines()
               if line.startswith("  /") and " pid " in line}
    assert started == {"/world", "/uav"}
    flown = lambda d: [(r["t"], r["x"], r["y"], r["ux"], r["uy"], r["est_x"], r["status"])  # noqa: E731
                       for r in read_csv(d / "trajectory.csv")]
    assert flown(composed) == flown(out)


def test_commands_arrive_once_per_sample_period_stamped_with_no_gaps(run):
    out, _ = run
    _, messages = read(out / "recording.mcap")
    dt = load_scenario(SCENARIO).planner.dt
    final = decode(messages, ifc.MISSION)[-1]
    commands = decode(messages, ifc.COMMAND)
    stamps = [ifc.stamp_ns(c.header.stamp) for c in commands]
    assert stamps == [
        ifc.step_ns(k, dt) for k in range(final.step)
    ]  # t_0 .. t_{K-1}, each once, in order
    assert {c.header.frame_id for c in commands} == {ifc.FRAME}
    clock = {ifc.stamp_ns(c.clock) for c in decode(messages, ifc.CLOCK)}
    assert set(stamps) <= clock  # each command is stamped with a ROS time the simulator published


def test_recording_is_read_back_by_rosbags_and_mcap_ros2(run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = run[0] / "recording.mcap"
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        topics = {c.topic for c in reader.connections}
        enemies = [
            reader.deserialize(raw, c.msgtype)
            for c, _, raw in reader.messages()
            if c.topic == ifc.resolve(ifc.ENEMIES)
        ]
    assert TOPICS <= topics
    assert enemies[-1].enemies[0].id == "blocker"
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        decoded = {channel.topic for _, channel, _, _ in reader.iter_decoded_messages()}
    assert TOPICS <= decoded  # every stack topic has messages
    assert (
        len(mission_log(path).trajectory)
        == json.loads((run[0] / "summary.json").read_text())["steps"]
    )


def test_the_planner_runs_blas_on_one_thread(run):
    """Multi-threaded OpenBLAS took minmax's p95 from 7.6 to 176 ms on 2 cores: pinned to 1."""
    log = (run[0] / "logs" / "planner.log").read_text()
    line = next(line for line in log.splitlines() if "BLAS threads: " in line)
    threads = [int(part.split()[-1]) for part in line.split("BLAS threads: ")[1].split(", ")]
    assert threads and set(threads) == {1}, line


def test_the_record_directory_is_a_rosbag2_bag_that_rosbags_and_mcap_open(run):
    """metadata.yaml beside recording.mcap, as ros2 bag writes them: rosbags' rosbag2 Reader opens
    the directory and agrees with an mcap reader of the file, topic by topic."""
    from collections import Counter

    import yaml
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    out = run[0]
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert (
        info["relative_file_paths"] == ["recording.mcap"]
        and info["custom_data"]["mode"] == "nominal"
    )
    with open(out / "recording.mcap", "rb") as fh:
        in_file = Counter(channel.topic for _, channel, _ in make_reader(fh).iter_messages())
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(out) as bag:
        counts = {
            c.topic: c.msgcount for c in bag.connections if c.msgcount
        }  # a topic may stay empty
        read_back = Counter(c.topic for c, _, _ in bag.messages())
        odom = next(c for c in bag.connections if c.topic == ifc.resolve(ifc.ODOM))
        first = store.deserialize_cdr(
            next(raw for c, _, raw in bag.messages([odom])), odom.msgtype
        )
        assert bag.message_count == sum(in_file.values())
    assert counts == dict(in_file) == dict(read_back) and TOPICS <= set(counts)
    assert first.header.frame_id == ifc.FRAME
    assert odom.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
    assert odom.digest.startswith("RIHS01_")


def test_summary_reports_the_stacks_speed_and_fix_to_command_latency(run):
    out, _ = run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["realtime"] is False and summary["safe_command_steps"] == 0
    mission_s = (summary["steps"] - 1) * load_scenario(SCENARIO).planner.dt
    assert summary["real_time_factor"] == pytest.approx(mission_s / summary["wall_time_s"],
                                                        rel=1e-3)
    for key in ("fix_to_command_ms", "step_wall_ms"):
        q = summary[key]
        assert 0 < q["p50"] <= q["p99"] <= q["max"]
    # a command follows its fix: the latency is below the step's wall time at the median
    assert summary["fix_to_command_ms"]["p50"] < summary["step_wall_ms"]["p50"]
