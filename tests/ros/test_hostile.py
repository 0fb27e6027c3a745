"""Hostile and heavy inputs on the graph, against the real stack over DDS.

An intruder (``python -m uav_mpc_bringup.intruder``, its own process and DDS participant on the
test's domain) follows the mission on /mission/status and publishes, for the step being flown, what
the issue's measurements did: full-acceleration commands faster than the planner, junk enemy
pictures, end-of-mission statuses, fixes 1 km off. head-on-30 is noiseless and lockstep is
deterministic (tests/ros/test_determinism.py), so the flight without intruder is known exactly:
the same stack's files without it (``unattacked``, flown once for the module).
"""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from uav_mpc.gate import FOREIGN, MALFORMED, STALE
from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc_bringup.launcher import start_node, stop_nodes
from uav_mpc_bringup.recording import HELD_STATUS, decode, gaps, read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, Launch, descendants, launch, short_scenario
from .test_faults import FIRST_COMMAND_TIMEOUT_S, THESIS

SCENARIO = SCENARIOS / "head-on-30.yaml"
MEASURED = ("solve_ms",)  # the only columns that differ between two flights of the same mission
#: The intruder runs at the lowest CPU priority: on a vehicle it would sit on another computer, and
#: here its Python publishing loop would otherwise take a core of the two the stack runs on.
INTRUDER_NICE = 19
#: Lockstep: the simulator waits this long (wall) for a command, so that the flight is the same
#: however loaded the machine is (the real-time test measures timing).
STEP_TIMEOUT_S = "30"
MEMORY_GROWTH_MB = 50.0  # "bounded": a node's RSS under the flood, above its RSS before it
#: The command rate under the flood, relative to 1/dt. The lost steps once measured here (1.00 to
#: 1.69/s of 2) were reliable DDS waiting for Fast DDS's 3 s heartbeat to repair a sample the
#: flood pushed out of a transport queue (share/uav_mpc_ros/fastdds.xml); with the stack's
#: 50 ms heartbeat: 1.94-2.01/s, the intruders at normal priority, the test at nice 19.
FLOOD_RATE_TOLERANCE = 0.1
MALFORMED_STEPS = 5  # steps flown while the matched planner's statuses do not deserialise


class Intruder:
    """``python -m uav_mpc_bringup.intruder ATTACK ...`` in its own session; ``stop()``: report."""

    def __init__(self, attack: str, *args: str, scenario=SCENARIO, preexec=lambda: None):
        def start():
            os.nice(INTRUDER_NICE)
            preexec()

        self.popen = subprocess.Popen(
            [sys.executable, "-m", "uav_mpc_bringup.intruder", attack, "--scenario", str(scenario),
             *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            preexec_fn=start,
        )

    def stop(self) -> dict:
        self.popen.send_signal(signal.SIGINT)
        try:
            out, _ = self.popen.communicate(timeout=30)
        except subprocess.TimeoutExpired:  # never leave a flood running behind the test
            os.killpg(self.popen.pid, signal.SIGKILL)
            out, _ = self.popen.communicate()
            raise AssertionError(f"the intruder did not stop on SIGINT:\n{out}") from None
        finally:
            if self.popen.poll() is None:
                os.killpg(self.popen.pid, signal.SIGKILL)
        try:
            report = json.loads(out.strip().splitlines()[-1])
        except (ValueError, IndexError):
            raise AssertionError(f"the intruder did not report:\n{out}") from None
        assert self.popen.returncode == 0, out
        return report


def fly(out, *options: str) -> str:
    """head-on-30 through the stack in lockstep into ``out``; the launcher's output."""
    rc, output = launch(str(SCENARIO), "--mode", "nominal", "--step-timeout", STEP_TIMEOUT_S,
                        "--record", str(out), *options)
    assert rc == 0, output
    return output


@pytest.fixture(scope="module")
def unattacked(module_ros_env, tmp_path_factory):
    """The mission through the same stack without any intruder: its files."""
    out = tmp_path_factory.mktemp("unattacked")
    fly(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached_target"] and not summary["foreign_messages"], summary
    return out


def same_files(out, reference, name: str) -> None:
    flown, expected = read_csv(out / name), read_csv(reference / name)
    assert len(flown) == len(expected)
    for i, (a, b) in enumerate(zip(flown, expected)):
        diff = {
            k: (a[k], b[k])
            for k in b
            if k not in MEASURED
            and a[k] != b[k]
            and not (isinstance(b[k], float) and np.isnan(b[k]) and np.isnan(a[k]))
        }
        assert not diff, f"{name} row {i}: {diff}"


def fly_with(tmp_path, attack: str, *args: str) -> tuple[dict, dict, str]:
    """head-on-30 through the stack with an intruder running: (summary, its report, output)."""
    intruder = Intruder(attack, *args)
    try:
        output = fly(tmp_path / "run")
    finally:
        report = intruder.stop()
    return json.loads((tmp_path / "run" / "summary.json").read_text()), report, output


def test_a_rogue_commander_faster_than_the_planner_changes_nothing_and_is_counted(
    ros_env, tmp_path, unattacked
):
    summary, intruder, _ = fly_with(tmp_path, "commands", "--rate", "2000")
    same_files(tmp_path / "run", unattacked, "trajectory.csv")
    assert (
        intruder["published"] > 10 * summary["steps"]
    ), intruder  # far more commands than the planner's
    assert summary["rejected_command_reasons"].get(FOREIGN, 0) > 0
    assert summary["rejected_commands"] == sum(summary["rejected_command_reasons"].values())
    assert (
        summary["foreign_messages"].get(ifc.COMMAND, 0) > 0
    )  # seen by the recorder, not recorded


def test_a_rogue_posing_as_the_planner_after_it_matched_is_refused(ros_env, tmp_path, unattacked):
    """A second node named ``planner`` joins at step 5: the simulator keeps the one it matched."""
    summary, intruder, _ = fly_with(
        tmp_path, "commands", "--rate", "2000", "--name", "planner", "--join-at-step", "5"
    )
    same_files(tmp_path / "run", unattacked, "trajectory.csv")
    assert intruder["published"] > summary["steps"], intruder
    assert summary["rejected_command_reasons"].get(FOREIGN, 0) > 0


@pytest.mark.parametrize("attack, topic", [("enemies", ifc.ENEMIES), ("status", ifc.MISSION)])
def test_rogue_enemy_pictures_or_mission_statuses_change_nothing_and_are_counted(
    ros_env, tmp_path, unattacked, attack, topic
):
    summary, intruder, _ = fly_with(tmp_path, attack, "--rate", "1000")
    same_files(tmp_path / "run", unattacked, "trajectory.csv")
    same_files(tmp_path / "run", unattacked, "enemies.csv")  # the true platforms, not the junk
    assert summary["reached_target"] and summary["end_reason"] == "reached_target"
    assert intruder["published"] > summary["steps"]
    assert summary["foreign_messages"].get(topic, 0) > 0


def test_an_intruder_started_with_sigint_ignored_still_stops_on_sigint_and_reports(probe):
    """``make test`` started in the background of a non-interactive shell gives every process
    SIGINT ignored. Python then installs no KeyboardInterrupt handler, and rclpy's own handler
    only shut the intruder's context down: it died with RCLError after its report, which the
    first tests of this module then missed (their failure in full test runs)."""
    intruder = Intruder("commands", preexec=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    probe.spin_until(lambda: "intruder" in probe.node.get_node_names(), 60, "the intruder's node")
    report = intruder.stop()
    assert report["attack"] == "commands" and report["published"] == 0, report


def rss_mb(pid: int) -> float:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def test_a_flood_on_every_stack_topic_leaves_the_command_rate_at_one_per_period_and_memory_bounded(
    probe, tmp_path
):
    """Real time (dt 0.5 s) under junk on every stack topic and a flood of fixes from step 6 on:
    the planner sends commands at 1/dt, at most one per sample period, stamped t_k, every one of
    them is in the recording, and no node's memory grows by more than a bound from what it was
    at step 4."""
    from uav_mpc_msgs.msg import MissionStatus

    scenario = short_scenario(tmp_path, "head-on-30", 15.0)
    dt = load_scenario(scenario).planner.dt
    out = tmp_path / "run"
    intruders = [
        Intruder(a, "--rate", "1e6", "--join-at-step", "6", scenario=scenario)
        for a in ("junk", "fixes")
    ]
    run = Launch(str(scenario), "--mode", "nominal", "--realtime", "--record", str(out))
    steps = []
    probe.node.create_subscription(
        MissionStatus, ifc.MISSION, lambda m: steps.append(m.step), ifc.STACK_QOS
    )
    peak, start = {}, {}
    try:
        pids = run.node_pids()
        while run.popen.poll() is None:
            probe.spin_for(0.25)
            if not steps or steps[-1] < 4:
                continue
            for n, p in pids.items():
                try:
                    rss = rss_mb(p)
                except OSError:
                    continue
                start.setdefault(n, rss)
                peak[n] = max(peak.get(n, 0.0), rss)
        rc = run.wait(60)
    finally:
        try:
            reports = [i.stop() for i in intruders]
        finally:  # every one is ended, even if an earlier one fails to report
            for i in intruders:
                if i.popen.poll() is None:
                    os.killpg(i.popen.pid, signal.SIGKILL)
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()
    assert rc == 0, run.output
    summary = json.loads((out / "summary.json").read_text())
    assert sum(summary["foreign_messages"].values()) > 0
    _, messages = read(out / "recording.mcap")
    sent = sorted(
        (lt, ifc.stamp_ns(c.header.stamp))
        for (t, _, lt, _), c in zip(
            [m for m in messages if m[0] == ifc.COMMAND], decode(messages, ifc.COMMAND)
        )
    )
    steps = summary["steps"] - 1
    t0 = sent[0][1]  # real time: stamps are wall times t_0 + k dt
    flown = [s - t0 for _, s in sent]
    grid = [ifc.step_ns(k, dt) for k in range(steps)]
    unanswered = [round(t / ifc.step_ns(1, dt)) for t in sorted(set(grid) - set(flown))]
    # Every command the planner sent is in the recording (no gap in its publication sequence
    # numbers), each for a step of the mission, in order, one per step. A step it did not answer
    # (its estimate came too late: the estimator starved on a loaded machine) is counted below.
    assert not gaps(out / "recording.mcap"), "commands that never reached the recorder"
    assert flown == sorted(set(flown)) and set(flown) <= set(grid), flown
    rate = (len(sent) - 1) / ((sent[-1][0] - sent[0][0]) * 1e-9)
    warns = [
        s
        for a in decode(messages, ifc.DIAGNOSTICS)
        for s in a.status
        if s.name == "planner: inputs" and s.level == DiagnosticStatus.WARN
    ]
    assert any(ifc.ENEMIES in w.message and "only /enemy" in w.message for w in warns), [
        w.message for w in warns
    ]
    growth = {n: round(peak[n] - start[n], 1) for n in start}
    held = [r["status"] for r in read_csv(out / "trajectory.csv")].count(HELD_STATUS)
    print(
        f"flood {sum(r['rate_hz'] for r in reports):.0f} msg/s: commands at {rate:.2f}/s "
        f"(1/dt = {1 / dt:g}), "
        f"{held} of {steps} steps held, {summary['rejected_command_reasons'].get(STALE, 0)} late, "
        f"{len(unanswered)} unanswered {unanswered}; "
        f"RSS growth {growth} MB"
    )
    assert rate == pytest.approx(1 / dt, rel=FLOOD_RATE_TOLERANCE)
    assert max(growth.values()) < MEMORY_GROWTH_MB, growth


def test_planner_statuses_that_do_not_deserialise_are_counted_and_the_simulator_flies_on(
    probe, tmp_path
):
    """A real simulator in lockstep whose matched planner is the test's node: with every command
    it also publishes, under PlannerStatus's type name, bytes of another layout. The simulator
    drops each one unread by its callback, names the topic and the type in a diagnostics WARN,
    and flies every step on the commands."""
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from uav_mpc_msgs.msg import MissionStatus, PlannerStatus

    sim = start_node("sim_pkg", "sim_node", "sim",
                     {"scenario": str(THESIS), "source_planner": probe.node.get_name()},
                     tmp_path, {})
    n = probe.node
    cmd = n.create_publisher(AccelStamped, ifc.COMMAND, ifc.STACK_QOS)
    plan = n.create_publisher(PlannerStatus, ifc.PLANNER_STATUS, ifc.STACK_QOS)
    foreign_layout = serialize_message(String(data="not a plan"))
    applied, warns = [], []
    n.create_subscription(AccelStamped, ifc.APPLIED, applied.append, ifc.STACK_QOS)
    n.create_subscription(DiagnosticArray, ifc.DIAGNOSTICS, lambda m: warns.extend(
        d.message for d in m.status
        if d.name == "sim: inputs" and d.level == DiagnosticStatus.WARN), ifc.STACK_QOS)

    def answer(m: MissionStatus) -> None:
        plan.publish(foreign_layout)
        cmd.publish(AccelStamped(header=ifc.header(ifc.stamp_ns(m.header.stamp))))

    n.create_subscription(MissionStatus, ifc.MISSION, answer, ifc.STACK_QOS)
    try:
        probe.spin_until(lambda: len(applied) >= MALFORMED_STEPS and warns,
                         FIRST_COMMAND_TIMEOUT_S, f"{MALFORMED_STEPS} steps and a WARN\n"
                         f"{sim.log.read_text()}")
        alive = sim.popen.poll() is None
    finally:
        stop_nodes([sim])
    assert alive and sim.popen.returncode == 0, sim.log.read_text()
    assert f"{ifc.PLANNER_STATUS}: dropped" in warns[-1]
    assert f"{MALFORMED} (not a uav_mpc_msgs/PlannerStatus)" in warns[-1], warns
    assert "Traceback" not in sim.log.read_text()
