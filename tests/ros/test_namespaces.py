"""Names that remap: a stack pushed into a namespace keeps every name of its own inside it.

A node started as ``ros2 run`` starts it (its installed executable) with
``--ros-args -r __ns:=/x`` publishes and serves under /x, /diagnostics staying global. Two
missions launched at once into namespaces ``a`` and ``b`` of one ROS domain (head-on-30 and
head-on-45, noiseless, lockstep on their own clocks /a/clock and /b/clock) each reach their
target along the path ``uav-mpc simulate`` flies, refuse no command, record only their own
stack's topics, and fly exactly as each flew alone in its namespace (lockstep: every column of
trajectory.csv but the measured solve time).
"""

import json
import subprocess

import numpy as np
import pytest

from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate
from uav_mpc_bringup.launcher import executable
from uav_mpc_bringup.recording import decode, read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, UAV_MPC, Launch, descendants

MISSIONS = {"a": "head-on-30", "b": "head-on-45"}
PATH_TOLERANCE_M = 3.0  # as tests/ros/test_mission.py: the stack flies the headless path
MEASURED = ("solve_ms",)  # the only column that differs between two flights of one mission
WAIT_S = 240.0


def test_namespace_helpers_resolve_and_invert_stack_names():
    assert ifc.namespace_of("uav1/") == ifc.namespace_of("/uav1") == "/uav1"
    assert ifc.namespace_of("") == "/"
    with pytest.raises(ValueError, match="namespace '1uav'"):
        ifc.namespace_of("1uav")
    assert ifc.resolve(ifc.ODOM, "/uav1") == "/uav1/uav/odom"
    assert ifc.resolve(ifc.CLOCK, "/uav1") == "/uav1/clock"
    assert ifc.resolve(ifc.DIAGNOSTICS, "/uav1") == "/diagnostics"
    assert ifc.resolve(ifc.ODOM) == "/uav/odom" and ifc.resolve(ifc.CLOCK) == "/clock"
    for name in (*ifc.TOPICS, ifc.SCENARIO, ifc.GOAL_POSE):
        assert ifc.stack_name(ifc.resolve(name, "/uav1"), "/uav1") == name
        assert ifc.stack_name(ifc.resolve(name)) == name
    assert ifc.stack_name("/uav2/uav/odom", "/uav1") is None
    assert ifc.namespace_arguments("/") == []
    assert ifc.namespace_arguments("uav1") == ["-r", "__ns:=/uav1", "-r", "/clock:=clock"]


@pytest.mark.parametrize("args, reason", [
    (("--namespace", "1uav"), "namespace '1uav': expected names of letters, digits and _"),
    (("--namespace", "a", "--secure", "keys"),
     "--secure with --namespace /a: the SROS2 policy (docker/sros2_policy.xml) grants the root"),
])
def test_launch_refuses_a_bad_namespace_or_secure_with_one_before_anything_starts(
        args, reason, tmp_path):
    done = subprocess.run([str(UAV_MPC), "launch", str(SCENARIOS / "head-on-30.yaml"), *args,
                           "--record", str(tmp_path / "run")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and reason in done.stderr, done.stderr
    assert not (tmp_path / "run").exists()


def test_ros_args_ns_puts_a_nodes_names_under_the_namespace(probe, ros_env):
    """``sim_node --ros-args -r __ns:=/x`` and ``planner_node`` alike, as ``ros2 run`` starts
    them: their topics, the planner's goal topic and action, and the simulator's start service
    are under /x; /diagnostics is global; nothing is published under the root's stack names."""
    procs = [
        subprocess.Popen(
            [str(executable(pkg, exe)), "--ros-args", "-r", "__ns:=/x", *params],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        for pkg, exe, params in (
            ("sim_pkg", "sim_node", ["-p", "autostart:=false"]),
            ("planner_pkg", "planner_node", []),
        )
    ]
    wanted = {ifc.resolve(t, "/x") for t in (
        ifc.ODOM, ifc.POSITION, ifc.MISSION, ifc.SCENARIO, ifc.GOAL_POSE, ifc.COMMAND,
        ifc.PLANNER_STATUS, f"{ifc.FLY_MISSION}/_action/feedback")} | {ifc.DIAGNOSTICS}

    def topics():
        names = {n for n, _ in probe.node.get_topic_names_and_types()}
        return names if wanted <= names else None

    try:
        names = probe.spin_until(topics, 60, f"the topics {sorted(wanted)} on the graph")
        services = {"/x/sim/start", "/x/fly_mission/_action/send_goal"}
        probe.spin_until(
            lambda: services <= {n for n, _ in probe.node.get_service_names_and_types()},
            30, f"the services {sorted(services)}")
        probe.spin_until(  # node names come with discovery, later than topics at times
            lambda: {("sim", "/x"), ("planner", "/x")} <= set(
                probe.node.get_node_names_and_namespaces()), 30, "the nodes /x/sim, /x/planner")
    finally:
        for p in procs:
            p.terminate()
        outputs = [p.communicate(timeout=30)[0].decode(errors="replace") for p in procs]
    stack = {n for n in names if n not in ifc.SHARED and n != ifc.CLOCK}  # no -r /clock:=clock
    assert all(n.startswith("/x/") for n in stack), (sorted(stack), outputs)


def fly(namespaces, out) -> dict:
    """The missions of ``namespaces`` launched at once in this domain; ns -> (dir, output)."""
    runs = {ns: Launch(str(SCENARIOS / f"{MISSIONS[ns]}.yaml"), "--mode", "nominal",
                       "--namespace", ns, "--record", str(out / ns)) for ns in namespaces}
    try:
        codes = {ns: run.wait(WAIT_S) for ns, run in runs.items()}
    finally:
        for run in runs.values():
            if run.popen.poll() is None or descendants(run.popen.pid):
                run.kill()
    for ns, run in runs.items():
        assert codes[ns] == 0, run.output
    return {ns: (out / ns, run.output) for ns, run in runs.items()}


@pytest.fixture(scope="module")
def side_by_side(module_ros_env, tmp_path_factory):
    """The two missions launched at once into /a and /b of one domain."""
    return fly(MISSIONS, tmp_path_factory.mktemp("namespaces"))


@pytest.fixture(scope="module")
def alone(side_by_side, tmp_path_factory):
    """Each mission flown by itself in its namespace, after the two (same domain)."""
    out = tmp_path_factory.mktemp("alone")
    return {ns: fly([ns], out)[ns] for ns in MISSIONS}


@pytest.mark.parametrize("ns", MISSIONS)
def test_two_namespaced_missions_each_reach_their_target_as_flown_alone(side_by_side, ns):
    out, output = side_by_side[ns]
    summary = json.loads((out / "summary.json").read_text())
    alone = simulate(load_scenario(SCENARIOS / f"{MISSIONS[ns]}.yaml"), mode="nominal")
    assert summary["scenario"] == MISSIONS[ns] and summary["reached_target"], output
    assert summary["steps"] == len(alone.trajectory) and summary["time_s"] == alone.time_s
    stack = np.array([[r["x"], r["y"]] for r in read_csv(out / "trajectory.csv")])
    path = np.array([[r["x"], r["y"]] for r in alone.trajectory])
    assert np.max(np.linalg.norm(stack - path, axis=1)) < PATH_TOLERANCE_M
    # neither stack took a message of the other's
    assert summary["rejected_commands"] == 0 and summary["foreign_messages"] == {}, output
    assert f"lockstep on /{ns}/clock, namespace /{ns}" in output


@pytest.mark.parametrize("ns", MISSIONS)
def test_side_by_side_each_mission_flies_exactly_as_it_flew_alone(side_by_side, alone, ns):
    together = read_csv(side_by_side[ns][0] / "trajectory.csv")
    by_itself = read_csv(alone[ns][0] / "trajectory.csv")
    assert len(together) == len(by_itself)
    for i, (a, b) in enumerate(zip(together, by_itself)):
        diff = {k: (a[k], b[k]) for k in b if k not in MEASURED and a[k] != b[k]
                and not (isinstance(b[k], float) and np.isnan(b[k]) and np.isnan(a[k]))}
        assert not diff, f"{MISSIONS[ns]} row {i}: {diff}"


@pytest.mark.parametrize("ns", MISSIONS)
def test_each_recording_holds_its_own_stack_alone_and_complete(side_by_side, ns):
    from rosbags.rosbag2 import Reader

    out, _ = side_by_side[ns]
    with Reader(out) as bag:
        recorded = {c.topic for c in bag.connections if c.msgcount}
    own = {ifc.resolve(t, f"/{ns}") for t in ifc.TOPICS}
    assert own <= recorded  # every stack topic, under the namespace, with messages
    assert all(t.startswith(f"/{ns}/") or t == ifc.DIAGNOSTICS for t in recorded), recorded
    meta, messages = read(out / "recording.mcap")
    assert meta["namespace"] == f"/{ns}"
    assert set(ifc.TOPICS) <= {t for t, _, _, _ in messages}  # read back under stack names
    # the global /diagnostics: only this stack's nodes' statuses (hardware_id: the node's name)
    sources = {s.hardware_id for a in decode(messages, ifc.DIAGNOSTICS) for s in a.status}
    assert sources and all(s.startswith(f"/{ns}/") for s in sources), sources
