"""A fleet through the stack: one simulator and enemy node, an estimator and a planner per UAV.

``uav-mpc launch`` of a three-UAV fleet file (tests/ros/data/fleet-converge.yaml: abreast 150 m
apart, one shared target past a static site, a pursuer; noise on) in lockstep: every node a
process of its own over DDS, the planners exchanging their paths. The fleet keeps its
separation (the same file flown headless with separation_m 1 m brings two UAVs within 22 m),
enters no range, reaches the target within the arrival window, and the launcher writes the
headless fleet's files, flying the headless fleet's trajectories until the first arrival (the
wire carries what headless hands the planners); every UAV's nodes and topics are in its
namespace. One UAV's planner
killed mid-mission is restarted, its UAV flies its safe command meanwhile, and the others keep
their distance from it. With ``--compose`` each UAV's estimator and planner share one process
and the fleet flies as well.
"""

import itertools
import json
import os
import signal

import numpy as np
import pytest
import yaml

from uav_mpc.fleet import simulate_fleet, summarise_fleet
from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc_bringup.recording import read
from uav_mpc_ros import interfaces as ifc

from .conftest import DATA, Launch, descendants, flying

FLEET = DATA / "fleet-converge.yaml"
IDS = ("uav1", "uav2", "uav3")
WAIT_S = 240.0


@pytest.fixture(scope="module")
def flown(module_ros_env, tmp_path_factory):
    """The fleet launched once in lockstep (nominal): its output directory and printout."""
    out = tmp_path_factory.mktemp("fleet") / "run"
    return out, launched(out)


def launched(out, *options: str) -> str:
    """The fleet flown to its end in lockstep (nominal) into ``out``; the launcher's printout."""
    run = Launch(str(FLEET), "--mode", "nominal", "--record", str(out), *options)
    try:
        code = run.wait(WAIT_S)
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()
    assert code == 0, run.output
    return run.output


def tracks(out) -> dict[str, dict[float, np.ndarray]]:
    """Each UAV's true position by sample time, from its trajectory.csv."""
    return {i: {round(r["t"], 6): np.array([r["x"], r["y"]])
                for r in read_csv(out / i / "trajectory.csv")} for i in IDS}


def test_the_launcher_writes_the_headless_fleet_outputs(flown, tmp_path):
    out, _ = flown
    headless = summarise_fleet(simulate_fleet(load_scenario(FLEET), mode="nominal"))
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == set(headless)
    assert [u["id"] for u in summary["uavs"]] == list(IDS)
    assert (out / "enemies.csv").stat().st_size > 0 and (out / "mission.png").stat().st_size > 0
    columns = (out / "uav1" / "trajectory.csv").read_text().splitlines()[0]
    for i in IDS:
        assert (out / i / "trajectory.csv").read_text().splitlines()[0] == columns
    enemies = read_csv(out / "enemies.csv")
    assert {e["id"] for e in enemies} == {"site", "chaser"}


def test_no_two_uavs_come_closer_than_the_separation_and_none_enters_a_range(flown):
    out, _ = flown
    summary = json.loads((out / "summary.json").read_text())
    separation = yaml.safe_load(FLEET.read_text())["fleet"]["separation_m"]
    closest = separation_kept(out)
    assert closest >= separation
    assert summary["min_separation_m"] == pytest.approx(closest, abs=1e-3)
    assert summary["separation_violations"] == 0
    assert summary["min_clearance_m"] > 0 and summary["violation_steps"] == 0


def test_every_uav_reaches_the_target_within_the_arrival_window(flown):
    out, _ = flown
    summary = json.loads((out / "summary.json").read_text())
    window = yaml.safe_load(FLEET.read_text())["fleet"]["arrival_window_s"]
    assert summary["all_reached"]
    assert summary["arrival_spread_s"] <= window
    arrivals = [u["time_s"] for u in summary["uavs"]]
    assert max(arrivals) - min(arrivals) == pytest.approx(summary["arrival_spread_s"])


def test_until_the_first_arrival_the_stack_flies_the_headless_fleet_to_the_millimetre(flown):
    """What the planners tell each other (uav_mpc_msgs/FleetPlan: p_0..p_N, L_j, T*) and the
    whole estimate covariance (uav_mpc_msgs/EstimateCovariance) are what the headless fleet
    hands its planners: same plans, same flight, sample for sample (trajectory.csv's 5 decimals)
    while every UAV flies. Past the first arrival the step at which the others drop the arrived
    UAV's plan may differ (its end status races their step: docs/fleet.md)."""
    out, _ = flown
    headless = simulate_fleet(load_scenario(FLEET), mode="nominal")
    first = min(u.time_s for u in headless.uavs.values())
    flown_tracks = tracks(out)
    for i in IDS:
        alone = {round(r["t"], 6): np.array([r["x"], r["y"]])
                 for r in headless.uavs[i].trajectory if r["t"] <= first}
        assert len(alone) > 10
        apart = max(np.hypot(*(flown_tracks[i][t] - p)) for t, p in alone.items())
        assert apart < 1e-3, (i, apart)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["agreed_arrival_s"] is not None and summary["agreed_arrival_s"] > 0


def separation_kept(out) -> float:
    """The least distance (m) of two UAVs at a sample both fly, from their trajectory.csv."""
    by_time = tracks(out)
    return min(np.hypot(*(by_time[a][t] - by_time[b][t]))
               for a, b in itertools.combinations(IDS, 2)
               for t in by_time[a].keys() & by_time[b].keys())


KILL_AT_STEP = 16  # 8 s into the mission: the UAVs are converging on the target


def test_a_killed_planner_of_one_uav_is_restarted_and_the_others_keep_their_distance(
        probe, tmp_path):
    out = tmp_path / "run"
    with flying(probe, FLEET, out, KILL_AT_STEP) as (run, steps):
        pid = next(int(line.split()[2]) for line in run.lines
                   if line.startswith("  /uav2/planner "))
        os.kill(pid, signal.SIGKILL)
        probe.spin_until(lambda: run.popen.poll() is not None, WAIT_S,
                         f"the end of the mission\n{run.output}")
        assert run.wait() == 0, run.output
    assert "/uav2/planner exited with code -9: restarted it (1 of at most" in run.output
    summary = json.loads((out / "summary.json").read_text())
    held = {i: sum(r["status"] == "held" for r in read_csv(out / i / "trajectory.csv"))
            for i in IDS}
    assert held["uav2"] > 0, held  # flown on its safe command while its planner restarted
    assert separation_kept(out) >= yaml.safe_load(FLEET.read_text())["fleet"]["separation_m"]
    assert summary["min_clearance_m"] > 0 and summary["all_reached"], summary


def test_each_uav_flies_its_own_nodes_in_its_namespace_on_the_worlds_clock(flown):
    out, printed = flown
    started = {line.split()[0] for line in printed.splitlines()
               if line.startswith("  /") and " pid " in line}
    assert started == {"/sim", "/enemy", *(f"/{i}/{n}" for i in IDS
                                           for n in ("estimator", "planner"))}
    _, messages = read(out / "recording.mcap")
    channels = {t for t, *_ in messages}
    for i in IDS:
        for topic in ifc.UAV_TOPICS:
            assert f"{i}/{topic}" in channels, (i, topic)
    assert {ifc.CLOCK, ifc.ENEMIES, ifc.MISSION} <= channels
    assert not {ifc.ODOM, ifc.COMMAND, ifc.PATH, "uav1/clock"} & channels


def test_a_composed_fleet_runs_the_world_and_each_uavs_nodes_in_a_process_and_flies_as_well(
        module_ros_env, tmp_path):
    out = tmp_path / "run"
    printed = launched(out, "--compose")
    started = {line.split()[0] for line in printed.splitlines()
               if line.startswith("  /") and " pid " in line}
    assert started == {"/world", *(f"/{i}/uav" for i in IDS)}
    for i in IDS:  # the recorder writes a topic's samples only from the node that owns it
        assert (out / "logs" / f"{i}.uav.log").exists()
        rows = read_csv(out / i / "trajectory.csv")
        assert rows and all(np.isfinite(r["est_x"]) and r["mode"] == "nominal" for r in rows)
    _, messages = read(out / "recording.mcap")
    channels = {t for t, *_ in messages}
    assert {f"{i}/{t}" for i in IDS for t in (ifc.ESTIMATE, ifc.PATH, ifc.COMMAND)} <= channels
    summary = json.loads((out / "summary.json").read_text())
    fleet = yaml.safe_load(FLEET.read_text())["fleet"]
    assert separation_kept(out) >= fleet["separation_m"]
    assert summary["min_clearance_m"] > 0 and summary["violation_steps"] == 0
    assert summary["all_reached"] and summary["arrival_spread_s"] <= fleet["arrival_window_s"]


@pytest.mark.parametrize("frame_ids", [("map", "map"), ("", "a"), ("odom_long_name", "")])
def test_a_planners_path_read_from_its_bytes_is_the_deserialised_one(frame_ids):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from rclpy.serialization import serialize_message

    msg = Path(header=ifc.header(12_345_678_901))
    msg.header.frame_id = frame_ids[0]
    for i in range(7):
        pose = PoseStamped(header=ifc.header(i * 500_000_000))
        pose.header.frame_id = frame_ids[i % 2]
        pose.pose.position.x, pose.pose.position.y = 1000.0 + 3.25 * i, -7.5 * i
        msg.poses.append(pose)
    data = serialize_message(msg)
    stamp, points = ifc.path_positions(data)
    assert stamp == 12_345_678_901
    assert points.tolist() == [[p.pose.position.x, p.pose.position.y] for p in msg.poses]
    assert ifc.path_positions(serialize_message(Path()))[1].shape == (0, 2)
    with pytest.raises(ValueError, match="too short"):
        ifc.path_positions(data[:-60])
