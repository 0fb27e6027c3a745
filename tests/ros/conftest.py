"""Fixtures of the ROS tests: real nodes in separate processes over real DDS.

Each test (or module, for a shared mission) gets its own ROS_DOMAIN_ID (tests/ros/domains.py:
never one in use on this machine or used before in the run, locked for the test's lifetime, what
is left on it ended at the end), loopback-only discovery and a ROS_LOG_DIR under pytest's
tmp_path, so runs in parallel do not hear each other.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import pytest
import yaml

from uav_mpc.scenarios import scenario_dir
from uav_mpc_bringup.soak import processes_with
from uav_mpc_ros.stack import LAUNCHER_PID_ENV

from .domains import held_domain

SCENARIOS = scenario_dir()
DATA = Path(__file__).resolve().parent / "data"
UAV_MPC = Path(sys.prefix) / "bin" / "uav-mpc"


#: A ROS test that fails is run once more before it counts as failed: these tests fly real
#: stacks over DDS in real or lockstep time on 2 shared cores, where a late discovery or a
#: preempted process can fail a run that is right (pytest-rerunfailures; the first failure is
#: reported as "rerun" in the summary, so flakiness stays visible).
ROS_RERUNS = 1


def pytest_collection_modifyitems(items):
    here = Path(__file__).resolve().parent
    for item in items:
        if here in Path(item.fspath).resolve().parents:
            item.add_marker(pytest.mark.ros)
            item.add_marker(pytest.mark.flaky(reruns=ROS_RERUNS))


@contextmanager
def _ros_env(tmp: Path) -> Iterator[dict[str, str]]:
    """The ROS environment of a test on a domain of its own, set in this process's environment
    (children inherit it) for the ``with`` block."""
    with held_domain() as domain, pytest.MonkeyPatch.context() as mp:
        env = {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
               "ROS_LOG_DIR": str(tmp / "ros_log")}
        for k, v in env.items():
            mp.setenv(k, v)
        yield env


@pytest.fixture
def ros_env(tmp_path):
    """A fresh ROS domain for one test."""
    with _ros_env(tmp_path) as env:
        yield env


@pytest.fixture(scope="module")
def module_ros_env(tmp_path_factory):
    """The same for a module whose tests share one running stack."""
    with _ros_env(tmp_path_factory.mktemp("ros")) as env:
        yield env


def short_scenario(tmp: Path, base: str, max_time: float) -> Path:
    """A shipped scenario with a shorter ``max_time`` (s), written into ``tmp``."""
    data = yaml.safe_load((SCENARIOS / f"{base}.yaml").read_text())
    data["max_time"] = max_time
    data["name"] = f"{base}-{max_time:g}s"
    path = tmp / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# --- processes ------------------------------------------------------------------------------


def descendants(launcher_pid: int) -> list[int]:
    """Live processes started by the launcher ``launcher_pid`` (its pid is in their env)."""
    return list(processes_with(f"{LAUNCHER_PID_ENV}={launcher_pid}"))


class Launch:
    """``uav-mpc launch`` as a child in its own session, its output collected line by line."""

    def __init__(self, *args: str):
        self.popen = subprocess.Popen([str(UAV_MPC), "launch", *args], stdout=subprocess.PIPE,
                                      stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.lines: list[str] = []
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def node_pids(self, timeout: float = 60.0) -> dict[str, int]:
        """Pids of the four nodes, as the launcher prints them."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            pids = {line.split()[0].lstrip("/"): int(line.split()[2]) for line in self.lines
                    if line.startswith("  /") and " pid " in line}
            if len(pids) == 4:
                return pids
            time.sleep(0.1)
        raise AssertionError(f"the launcher did not start its nodes:\n{self.output}")

    def wait(self, timeout: float = 120.0) -> int:
        try:
            rc = self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(
                f"uav-mpc launch still running after {timeout} s:\n{self.output}"
            ) from None
        self.reader.join(timeout=5)
        return rc

    def kill(self) -> None:
        """Last resort after a failed test: the launcher and everything it started."""
        for pid in [self.popen.pid, *descendants(self.popen.pid)]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.popen.wait()


def launch(*args: str, timeout: float = 120.0) -> tuple[int, str]:
    """Run ``uav-mpc launch ARGS`` to its end; (exit status, output)."""
    run = Launch(*args)
    rc = run.wait(timeout)
    assert not descendants(run.popen.pid), f"processes left behind:\n{run.output}"
    return rc, run.output


# --- an rclpy node in the test process ------------------------------------------------------


class Probe:
    """An rclpy node of the test's own, in its own context on the test's domain."""

    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f"probe_{os.getpid()}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout: float, what: str):
        """Spin until ``done()`` is truthy; return its value, or fail naming ``what``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = done()
            if value:
                return value
            self.executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def spin_for(self, seconds: float) -> None:
        """Spin for a while: to give a node the chance to do what it must not."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def probe(ros_env):
    p = Probe(int(ros_env["ROS_DOMAIN_ID"]))
    yield p
    p.close()


@contextmanager
def flying(probe: Probe, scenario: Path, out: Path, step: int, mode: str = "nominal",
           *options: str):
    """``uav-mpc launch`` of ``scenario`` whose mission has reached ``step`` as the probe hears it.

    ``options`` go to the launcher. Yields the Launch and the (time.monotonic(), step) pairs
    heard on /mission/status so far
    (the list grows while the probe spins); kills whatever is left if the test fails.
    """
    from uav_mpc_msgs.msg import MissionStatus

    from uav_mpc_ros import interfaces as ifc

    run = Launch(str(scenario), "--mode", mode, *options, "--record", str(out))
    steps: list[tuple[float, int]] = []
    probe.node.create_subscription(
        MissionStatus,
        ifc.MISSION,
        lambda m: steps.append((time.monotonic(), m.step)),
        ifc.STACK_QOS,
    )
    try:
        probe.spin_until(lambda: steps and steps[-1][1] >= step, 90, f"step {step}\n{run.output}")
        yield run, steps
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()
