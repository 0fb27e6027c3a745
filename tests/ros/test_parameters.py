"""Switching the planner from another process while a mission flies (rclpy AsyncParameterClient).

One stack (``uav-mpc launch`` on thesis-7.1, nominal, lockstep) serves the module; the probe
node of the test process watches /planner/status and sets /planner's parameters. The launcher
is interrupted at the end and must leave no process behind.
"""

import signal

import pytest
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import qos_profile_parameter_events
from uav_mpc_msgs.msg import PlannerStatus

from uav_mpc.scenario import load_scenario
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, Launch, Probe, descendants

SCENARIO = SCENARIOS / "thesis-7.1.yaml"
TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def stack(module_ros_env, tmp_path_factory):
    run = Launch(str(SCENARIO), "--mode", "nominal",
                 "--record", str(tmp_path_factory.mktemp("switch")))
    probe = Probe(int(module_ros_env["ROS_DOMAIN_ID"]))
    statuses: list[PlannerStatus] = []
    probe.node.create_subscription(
        PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS
    )
    client = AsyncParameterClient(probe.node, "planner")
    try:
        probe.spin_until(
            lambda: client.wait_for_services(timeout_sec=0.1),
            TIMEOUT_S,
            "/planner's parameter services",
        )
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
    """The planner's parameter event is stamped with its ROS time t_set (the /clock of the step it
    is at). Steps before t_set were planned before the change, nominal; every step after it, from
    the next one on (one step of slack for /clock arriving after that step's inputs), is minmax."""
    run, probe, client, statuses = stack
    events = []
    sub = probe.node.create_subscription(
        ParameterEvent,
        "/parameter_events",
        lambda e: events.append(e) if e.node == "/planner" else None,
        qos_profile_parameter_events,
    )

    def matched_with_planner() -> bool:  # the event topic is volatile: an unmatched event is lost
        others = [i for i in probe.node.get_publishers_info_by_topic("/parameter_events")
                  if i.node_name != probe.node.get_name()]
        return any(i.node_name == "planner" for i in others) and sub.get_publisher_count() >= len(
            others
        )

    probe.spin_until(
        matched_with_planner, TIMEOUT_S, "/parameter_events matched with /planner's publisher"
    )
    probe.spin_until(lambda: statuses[-1].step >= 5, TIMEOUT_S, "a few nominal steps")
    assert statuses[-1].mode == "nominal"
    result = set_parameter(probe, client, "mode", "minmax")
    assert result.successful, result.reason
    event = probe.spin_until(
        lambda: next(
            (e for e in events if any(p.name == "mode" for p in e.changed_parameters)), None
        ),
        TIMEOUT_S,
        "the parameter event of the change",
    )
    t_set, dt = ifc.stamp_ns(event.stamp), ifc.step_ns(1, load_scenario(SCENARIO).planner.dt)
    probe.spin_until(
        lambda: any(ifc.stamp_ns(s.header.stamp) > t_set + 3 * dt for s in statuses),
        TIMEOUT_S,
        "statuses after the change",
    )
    modes = {ifc.stamp_ns(s.header.stamp): s.mode for s in statuses}
    assert {m for t, m in modes.items() if t < t_set} == {"nominal"}
    assert {m for t, m in modes.items() if t > t_set + dt} == {"minmax"}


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


def test_in_lockstep_the_clock_wakes_only_the_planner_and_the_recorder(stack):
    """The enemy node and the estimator run on their inputs' stamps (uav_mpc_ros.stack.NODES):
    the simulator's /clock, first of every step, has no reader in their processes."""
    run, probe, client, statuses = stack

    def readers() -> set[str]:
        return {i.node_name for i in probe.node.get_subscriptions_info_by_topic(ifc.CLOCK)}

    probe.spin_until(lambda: {"planner", "recorder"} <= readers(), TIMEOUT_S,
                     "the planner and the recorder on /clock")
    probe.spin_for(1.0)  # every node of the stack is up (statuses flow): none joins later
    assert readers() == {"planner", "recorder"}
