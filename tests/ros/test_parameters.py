"""Switching the planner from another process while a mission flies (rclpy AsyncParameterClient).

One stack (``uav-mpc launch`` on thesis-7.1, nominal, lockstep) serves the module; the probe
node of the test process watches /planner/status and sets /planner's parameters. The launcher
is interrupted at the end and must leave no process behind.
"""

import signal

import pytest
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from sim_pkg import interfaces as ifc
from uav_mpc_msgs.msg import PlannerStatus

from .conftest import SCENARIOS, Launch, Probe, descendants

TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def stack(module_ros_env, tmp_path_factory):
    run = Launch(str(SCENARIOS / "thesis-7.1.yaml"), "--mode", "nominal",
                 "--record", str(tmp_path_factory.mktemp("switch")))
    probe = Probe(int(module_ros_env["ROS_DOMAIN_ID"]))
    statuses: list[PlannerStatus] = []
    probe.node.create_subscription(PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS)
    client = AsyncParameterClient(probe.node, "planner")
    try:
        probe.spin_until(lambda: client.wait_for_services(timeout_sec=0.1), TIMEOUT_S, "/planner's parameter services")
        probe.spin_until(lambda: statuses, TIMEOUT_S, f"the first planner status\n{run.output}")
        yield run, probe, client, statuses
    finally:
        probe.close()
        run.popen.send_signal(signal.SIGINT)
        rc = run.wait(60)
        left = descendants(run.popen.pid)
        if left:
            run.kill()
        assert rc == 130 and not left, run.output


def set_parameter(probe, client, name, value):
    future = client.set_parameters([Parameter(name, value=value)])
    probe.spin_until(future.done, TIMEOUT_S, f"the answer to {name} = {value!r}")
    return future.result().results[0]


def get_parameter(probe, client, name):
    future = client.get_parameters([name])
    probe.spin_until(future.done, TIMEOUT_S, f"the value of {name}")
    return parameter_value_to_python(future.result().values[0])


def test_minmax_is_accepted_and_the_next_status_shows_it(stack):
    run, probe, client, statuses = stack
    assert statuses[-1].mode == "nominal"
    result = set_parameter(probe, client, "mode", "minmax")
    assert result.successful, result.reason
    seen = len(statuses)
    probe.spin_until(lambda: any(s.mode == "minmax" for s in statuses[seen:]), TIMEOUT_S, "a minmax status")
    after = [s.mode for s in statuses[seen:]]
    # At most one status planned before the change was still on its way when the answer arrived.
    assert after.index("minmax") <= 1
    probe.spin_until(lambda: len(statuses) >= seen + 4, TIMEOUT_S, "three more statuses")
    assert all(m == "minmax" for m in [s.mode for s in statuses[seen:]][after.index("minmax"):])


@pytest.mark.parametrize("name, value, words", [
    ("mode", "bogus", ("mode", "bogus", "nominal, closed_loop, minmax")),
    ("horizon", 0, ("horizon",)),
    ("q", -1.0, ("q",)),
    ("mode", 3, ("type",)),
])
def test_invalid_values_are_rejected_with_a_reason_and_nothing_changes(stack, name, value, words):
    run, probe, client, statuses = stack
    before = get_parameter(probe, client, name)
    result = set_parameter(probe, client, name, value)
    assert not result.successful
    assert all(w in result.reason for w in words), result.reason
    assert get_parameter(probe, client, name) == before
    seen = len(statuses)
    probe.spin_until(lambda: len(statuses) >= seen + 2, TIMEOUT_S, "two more statuses")
    assert statuses[-1].mode == get_parameter(probe, client, "mode")
