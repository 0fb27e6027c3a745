"""The nodes as ``ros2 run`` starts them (installed executables): one scenario, clean ends.

- The scenario is given to /sim alone; a node given another refuses, naming both (exit 2).
- A bad parameter at start-up: exit 2 with the project's reason, no traceback.
- ``exit_at_end``: the simulator exits 0 when the mission is over (what the launch file uses).
- SIGINT twice (``ros2 launch``'s and the terminal's): exit 0, no traceback.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, short_scenario

WAIT_S = 60.0


class Node:
    """One node through its installed executable, ``ros2 run PKG EXE --ros-args ARGS`` style."""

    def __init__(self, tmp: Path, package: str, exe: str, *ros_args: str):
        self.log = tmp / f"{exe}-{len(list(tmp.glob('*.log')))}.log"
        path = ifc.package_prefix(package) / "lib" / package / exe
        with open(self.log, "wb") as out:
            self.popen = subprocess.Popen(
                [str(path), "--ros-args", *ros_args],
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
            )

    @property
    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def wait(self, timeout: float = WAIT_S) -> int:
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop(signal.SIGKILL)
            raise AssertionError(f"still running after {timeout} s:\n{self.output}") from None

    def stop(self, sig=signal.SIGINT) -> None:
        if self.popen.poll() is None:
            os.killpg(self.popen.pid, sig)


def wait_for_line(node: Node, text: str, timeout: float = WAIT_S) -> None:
    deadline = time.monotonic() + timeout
    while text not in node.output:
        assert (
            time.monotonic() < deadline and node.popen.poll() is None
        ), f"no {text!r} in:\n{node.output}"
        time.sleep(0.1)


def test_a_node_given_another_scenario_than_the_simulator_refuses_naming_both(ros_env, tmp_path):
    sim = Node(tmp_path, "sim_pkg", "sim_node", "-p", f"scenario:={SCENARIOS / 'thesis-5.1.yaml'}")
    other = Node(
        tmp_path,
        "planner_pkg",
        "estimator_node",
        "-p",
        f"scenario:={SCENARIOS / 'thesis-7.1.yaml'}",
    )
    try:
        assert other.wait() == 2, other.output
    finally:
        sim.stop()
        sim.wait()
    assert (
        "was given the scenario thesis-7.1" in other.output
        and "the simulator flies thesis-5.1" in other.output
    )
    assert "Traceback" not in other.output


def test_nodes_without_a_scenario_take_the_simulators(ros_env, tmp_path):
    sim = Node(
        tmp_path,
        "sim_pkg",
        "sim_node",
        "-p",
        f"scenario:={SCENARIOS / 'thesis-5.1.yaml'}",
        "-p",
        "autostart:=false",
    )
    enemy = Node(tmp_path, "enemy_pkg", "enemy_node")
    try:
        wait_for_line(enemy, "scenario thesis-5.1:")
    finally:
        for n in (enemy, sim):
            n.stop()
            assert n.wait() == 0, n.output


def test_bad_start_up_parameters_exit_2_with_the_projects_reason(ros_env, tmp_path):
    cases = {
        (
            "mode:=bogus",
        ): "/planner: parameter mode: expected one of nominal, closed_loop, minmax, got 'bogus'",
        ("horizon:=0",): "/planner: parameter horizon: expected an integer in [1, ",
        (
            "deflection_deg:=95.0",
        ): "/planner: parameter deflection_deg: expected degrees in [0, 90), got 95.0",
    }
    scenario = ["-p", f"scenario:={SCENARIOS / 'thesis-7.1.yaml'}"]
    nodes = {
        args: Node(
            tmp_path,
            "planner_pkg",
            "planner_node",
            *scenario,
            *(a for p in args for a in ("-p", p)),
        )
        for args in cases
    }
    for args, reason in cases.items():
        node = nodes[args]
        assert node.wait() == 2, node.output
        assert f"error: {reason}" in node.output and "Traceback" not in node.output, node.output


def test_the_simulator_exits_0_after_the_mission_with_exit_at_end(ros_env, tmp_path):
    scenario = short_scenario(tmp_path, "head-on-30", 2.0)
    sim = Node(
        tmp_path, "sim_pkg", "sim_node", "-p", f"scenario:={scenario}", "-p", "exit_at_end:=true"
    )
    others = [
        Node(tmp_path, "enemy_pkg", "enemy_node"),
        Node(tmp_path, "planner_pkg", "estimator_node"),
        Node(tmp_path, "planner_pkg", "planner_node"),
    ]
    try:
        assert sim.wait(120) == 0, sim.output
    finally:
        for n in others:
            n.stop()
    assert (
        "mission ended at t = 2.0 s" in sim.output and "mission ended: head-on-30-2s" in sim.output
    )
    assert [n.wait() for n in others] == [0, 0, 0], [n.output for n in others]


def test_two_sigints_end_every_node_cleanly(ros_env, tmp_path):
    sim = Node(tmp_path, "sim_pkg", "sim_node", "-p", "autostart:=false")
    others = [
        Node(tmp_path, "enemy_pkg", "enemy_node"),
        Node(tmp_path, "planner_pkg", "estimator_node"),
        Node(tmp_path, "planner_pkg", "planner_node"),
    ]
    nodes = [sim, *others]
    wait_for_line(others[-1], "BLAS threads")
    for _ in range(2):
        for n in nodes:
            n.stop(signal.SIGINT)
        time.sleep(0.05)
    assert [n.wait() for n in nodes] == [0] * 4, [n.output for n in nodes]
    assert not any("Traceback" in n.output or "KeyboardInterrupt" in n.output for n in nodes)
