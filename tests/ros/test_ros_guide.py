"""Every command of the ROS 2 guide (docs/ros.md), run the way a user types it.

The real ``ros2`` command line is not on the package index, so each ``ros2`` verb is carried out
by what it runs: ``ros2 run PKG EXE ARGS`` starts the installed executable ``lib/PKG/EXE`` with
the same arguments (what ros2run does); ``ros2 param set NODE NAME VALUE`` is the same request
through rclpy's parameter client, VALUE read as YAML (as ros2param does); ``ros2 param load
NODE FILE`` is that client's ``load_parameter_file`` (what ros2param calls), and every parameter
must be set (no read-only one in FILE: the guide explains); ``ros2 topic pub``
publishes the YAML message; ``ros2 service call SERVICE TYPE [VALUES]`` sends the YAML request
(``{}`` if none) once the service is there and waits for the answer (a Trigger must answer
success); ``ros2 launch PKG FILE ARGS`` checks FILE in share/PKG/launch
declares every ARG and starts only installed executables (launch itself is not installable
here); ``rviz2 -d FILE`` checks FILE is installed. ``.venv/bin/uav-mpc`` lines run as written, in
order, in a folder where ``scenarios/`` and ``.venv`` are this checkout's. A command of any
other kind fails the coverage test: the guide may show only what is tested here.
"""

from __future__ import annotations

import ast
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from .conftest import Probe, descendants

REPO = Path(__file__).resolve().parents[2]
GUIDE = REPO / "docs" / "ros.md"
KINDS = (
    "ros2 run",
    "ros2 param set",
    "ros2 param load",
    "ros2 topic pub",
    "ros2 service call",
    "ros2 launch",
    "rviz2 -d",
    ".venv/bin/uav-mpc",
)
MISSION_TIMEOUT_S = 240.0


def section_commands() -> list[list[str]]:
    """The guide's ```sh blocks: each block's commands, comments dropped, $PWD expanded."""
    body = GUIDE.read_text()
    return [
        [
            re.sub(r"\s+#(\s.*)?$", "", line).strip().replace("$PWD", str(REPO))
            for line in block.splitlines()
            if line.strip() and not line.lstrip().startswith("#")
        ]
        for block in re.findall(r"```sh\n(.*?)```", body, re.S)
    ]


def kind(command: str) -> str | None:
    return next((k for k in KINDS if command.startswith(k + " ")), None)


ALL = [c for block in section_commands() for c in block]


def test_the_ros_section_shows_only_commands_this_file_runs():
    assert ALL, "no commands found in docs/ros.md"
    assert [c for c in ALL if kind(c) is None] == []


# --- ros2 run / ros2 param set / ros2 topic pub: one stack per block --------------------------


def installed(package: str, exe: str) -> Path:
    from uav_mpc_ros import interfaces as ifc

    path = ifc.package_prefix(package) / "lib" / package / exe
    assert os.access(path, os.X_OK), f"{path} is not installed"
    return path


def _fill(msg, values: dict):
    """Set a message's fields from a YAML mapping (what ros2 topic pub does with its argument)."""
    for key, value in values.items():
        if isinstance(value, dict):
            _fill(getattr(msg, key), value)
        else:
            setattr(msg, key, type(getattr(msg, key))(value))
    return msg


def _param_set(probe: Probe, node: str, name: str, value: str):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe.node, node.lstrip("/"))
    probe.spin_until(
        lambda: client.wait_for_services(timeout_sec=0.1), 60, f"{node}'s parameter services"
    )
    future = client.set_parameters([Parameter(name, value=yaml.safe_load(value))])
    result = probe.spin_until(
        lambda: future.done() and future.result(), 60, f"{node}: {name} = {value}"
    )
    return result.results[0]


def _param_load(probe: Probe, node: str, path: str) -> dict[str, str]:
    """``ros2 param load NODE FILE``: parameter name -> the refusal's reason, for those refused."""
    from rclpy.parameter import parameter_dict_from_yaml_file
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe.node, node.lstrip("/"))
    probe.spin_until(
        lambda: client.wait_for_services(timeout_sec=0.1), 60, f"{node}'s parameter services"
    )
    future = client.load_parameter_file(path)
    results = probe.spin_until(
        lambda: future.done() and future.result(), 60, f"{node}: load {path}"
    ).results
    names = list(parameter_dict_from_yaml_file(path))
    assert names and len(results) == len(names)
    return {n: r.reason for n, r in zip(names, results) if not r.successful}


def _expand(word: str) -> str:
    """``$(ros2 pkg prefix PKG)`` as ros2pkg prints it (the package's install prefix)."""
    from uav_mpc_ros import interfaces as ifc

    return re.sub(
        r"\$\(ros2 pkg prefix (\w+)\)", lambda m: str(ifc.package_prefix(m.group(1))), word
    )


def _topic_pub(probe: Probe, topic: str, typename: str, text: str) -> None:
    from uav_mpc_bringup.recorder import message_class

    cls = message_class(typename)
    pub = probe.node.create_publisher(cls, topic, 10)
    probe.spin_until(lambda: pub.get_subscription_count() > 0, 60, f"a subscriber of {topic}")
    pub.publish(_fill(cls(), yaml.safe_load(text)))
    probe.spin_for(0.5)


def _service_call(probe: Probe, service: str, typename: str, text: str = "{}"):
    from uav_mpc_bringup.recorder import message_class

    cls = message_class(typename)
    client = probe.node.create_client(cls, service)
    probe.spin_until(lambda: client.service_is_ready(), 60, f"the service {service}")
    future = client.call_async(_fill(cls.Request(), yaml.safe_load(text) or {}))
    return probe.spin_until(lambda: future.done() and future.result(), 60, f"{service}'s answer")


RUN_BLOCKS = [b for b in section_commands() if any(kind(c) == "ros2 run" for c in b)]


@pytest.mark.parametrize("block", RUN_BLOCKS, ids=[f"block{i}" for i in range(len(RUN_BLOCKS))])
def test_ros2_run_blocks_fly_the_mission_and_every_other_command_is_accepted(
    block, ros_env, tmp_path
):
    from uav_mpc_msgs.msg import MissionStatus, MissionTarget, PlannerStatus

    from uav_mpc_ros import interfaces as ifc
    from uav_mpc_ros import mission_scenario

    probe = Probe(int(ros_env["ROS_DOMAIN_ID"]))
    ended, statuses = [], []
    probe.node.create_subscription(
        MissionStatus,
        ifc.MISSION,
        lambda m: m.state != m.RUNNING and ended.append(m),
        ifc.STACK_QOS,
    )
    probe.node.create_subscription(
        PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS
    )
    targets = []
    probe.node.create_subscription(MissionTarget, ifc.TARGET, targets.append, mission_scenario.QOS)
    nodes: list[tuple[str, subprocess.Popen, Path]] = []
    try:
        for i, command in enumerate(block):
            words = shlex.split(_expand(command))
            if kind(command) == "ros2 run":
                log = tmp_path / f"{i}-{words[3]}.log"
                with open(log, "wb") as out:
                    nodes.append(
                        (
                            command,
                            subprocess.Popen(
                                [str(installed(words[2], words[3])), *words[4:]],
                                stdout=out,
                                stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL,
                                start_new_session=True,
                            ),
                            log,
                        )
                    )
                continue
            if kind(command) == "ros2 param set":
                result = _param_set(probe, *words[3:6])
                assert result.successful, f"{command}: {result.reason}"
            elif kind(command) == "ros2 param load":
                assert _param_load(probe, words[3], words[4]) == {}, command
            elif kind(command) == "ros2 topic pub":
                _topic_pub(probe, *[w for w in words[3:] if not w.startswith("--")])
            elif kind(command) == "ros2 service call":
                answer = _service_call(probe, *words[3:])
                assert getattr(answer, "success", True), f"{command}: {answer}"
        probe.spin_until(
            lambda: ended, MISSION_TIMEOUT_S, "the end of the mission\n" + _tails(nodes)
        )
        assert ended[0].state == MissionStatus.REACHED_TARGET, _tails(nodes)
    finally:
        for _, popen, _ in nodes:
            if popen.poll() is None:
                os.killpg(popen.pid, signal.SIGINT)
        codes = [_wait(popen) for _, popen, _ in nodes]
        probe.close()
    assert codes == [0] * len(nodes), _tails(nodes)
    assert not any("Traceback" in log.read_text() for _, _, log in nodes), _tails(nodes)
    for command in block:
        if kind(command) == "ros2 param set":
            name, value = shlex.split(command)[4:6]
            if name == "mode":
                assert statuses[-1].mode == value
        if kind(command) == "ros2 topic pub" and " /goal_pose " in command:  # the goal was taken
            position = yaml.safe_load(shlex.split(command)[-1])["pose"]["position"]
            assert targets, f"{command}: no target on {ifc.TARGET}\n" + _tails(nodes)
            taken = targets[-1].position
            assert (taken.x, taken.y) == (position["x"], position["y"])


def _wait(popen: subprocess.Popen) -> int:
    try:
        return popen.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(popen.pid, signal.SIGKILL)
        return popen.wait()


def _tails(nodes) -> str:
    return "\n".join(
        f"--- {c}\n" + "\n".join(log.read_text(errors="replace").splitlines()[-10:])
        for c, _, log in nodes
        if log.exists()
    )


# --- ros2 launch / rviz2 ------------------------------------------------------------------------


def launch_arguments(path: Path) -> tuple[set[str], list[tuple[str, str]]]:
    """The arguments a launch file declares and the (package, executable) of its Node actions.

    Read from the file's syntax (the ``launch`` packages are not among the wheels): a Node whose
    package and executable are attributes of a loop over the contract's ``NODES`` (imported
    from ``uav_mpc_ros.stack``) starts every node of that table.
    """
    from uav_mpc_ros.stack import NODES

    tree = ast.parse(path.read_text())
    from_contract = any(isinstance(n, ast.ImportFrom) and n.module == "uav_mpc_ros.stack"
                        and any(a.name == "NODES" for a in n.names) for n in ast.walk(tree))
    declared, nodes = set(), []
    for call in (n for n in ast.walk(tree) if isinstance(n, ast.Call)):
        name = getattr(call.func, "id", getattr(call.func, "attr", ""))
        if name == "DeclareLaunchArgument":
            declared.add(ast.literal_eval(call.args[0]))
        elif name == "Node":
            kw = {k.arg: k.value for k in call.keywords}
            if all(isinstance(kw[k], ast.Constant) for k in ("package", "executable")):
                nodes.append((ast.literal_eval(kw["package"]), ast.literal_eval(kw["executable"])))
            else:
                assert from_contract, f"{path}: a Node's package is neither literal nor NODES'"
                assert [ast.unparse(kw[k]) for k in ("package", "executable")] == [
                    "n.package", "n.executable"], ast.unparse(call)
                nodes += [(n.package, n.executable) for n in NODES]
    return declared, nodes


LAUNCHES = [c for c in ALL if kind(c) == "ros2 launch"]


@pytest.mark.parametrize("command", LAUNCHES)
def test_ros2_launch_lines_name_an_installed_file_and_its_declared_arguments(command):
    from uav_mpc_ros import interfaces as ifc

    words = shlex.split(command)
    path = ifc.package_share(words[2]) / "launch" / words[3]
    declared, nodes = launch_arguments(path)
    given = dict(w.split(":=", 1) for w in words[4:])
    assert set(given) <= declared, f"{path} does not declare {set(given) - declared}"
    assert nodes and all(installed(p, e) for p, e in nodes)


@pytest.mark.parametrize("command", [c for c in ALL if kind(c) == "rviz2 -d"])
def test_rviz2_lines_open_an_installed_config(command):
    path = _expand(command[len("rviz2 -d ") :])
    assert Path(path).is_file(), path


# --- .venv/bin/uav-mpc -------------------------------------------------------------------------


UAV_MPC_BLOCKS = [[c for c in b if kind(c) == ".venv/bin/uav-mpc"] for b in section_commands()]


@pytest.mark.parametrize("block", [b for b in UAV_MPC_BLOCKS if b], ids=lambda b: b[0].split()[1])
def test_uav_mpc_lines_run_as_written(block, ros_env, tmp_path):
    (tmp_path / "scenarios").symlink_to(REPO / "scenarios")
    (tmp_path / ".venv").symlink_to(sys.prefix)
    for command in block:
        run = subprocess.Popen(
            shlex.split(command),
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        try:
            output = run.communicate(timeout=MISSION_TIMEOUT_S)[0]
        finally:
            if run.poll() is None:
                os.killpg(run.pid, signal.SIGKILL)
        assert run.returncode == 0, f"{command}\n{output}"
        assert not descendants(run.pid), f"{command} left processes behind"
        time.sleep(0.1)
