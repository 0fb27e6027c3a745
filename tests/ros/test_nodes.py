"""Single nodes against the test's probe: the sim's step timeout, bad start-up parameters."""

import subprocess

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped
from uav_mpc_msgs.msg import MissionStatus

from uav_mpc_bringup.launcher import executable, start_node, stop_nodes
from uav_mpc_ros import interfaces as ifc

from .conftest import short_scenario

STEP_TIMEOUT_S = 0.2


def test_without_commands_the_sim_flies_on_the_safe_command_says_so_and_ends_the_mission(
    probe, tmp_path
):
    """Zero acceleration from the first step without a command; a warning each, error from 3rd."""
    scenario = short_scenario(tmp_path, "head-on-30", 3.0)  # dt 0.5 s: steps 0..6
    sim = start_node(
        "sim_pkg",
        "sim_node",
        "sim",
        {"scenario": str(scenario), "step_timeout": STEP_TIMEOUT_S,
         "source_planner": probe.node.get_name()},
        tmp_path,
        {},
    )
    mission, applied, reports = [], [], []
    n = probe.node
    n.create_subscription(MissionStatus, ifc.MISSION, mission.append, ifc.STACK_QOS)
    n.create_subscription(AccelStamped, ifc.APPLIED, applied.append, ifc.STACK_QOS)
    n.create_subscription(
        DiagnosticArray, ifc.DIAGNOSTICS, lambda m: reports.extend(m.status), ifc.STACK_QOS
    )
    command = n.create_publisher(AccelStamped, ifc.COMMAND, ifc.STACK_QOS)
    try:
        probe.spin_until(lambda: mission, 60, f"step 0 from the sim\n{sim.tail()}")
        u = AccelStamped(header=ifc.header(0))
        u.accel.linear.x, u.accel.linear.y = 1.0, 2.0
        command.publish(u)  # the only command: for step 0
        probe.spin_until(
            lambda: mission[-1].state != MissionStatus.RUNNING, 30, f"the end\n{sim.tail()}"
        )
        probe.spin_until(lambda: len(reports) >= 5, 5, "the diagnostics")
        # its own topic: the last command flown may arrive after the final status
        probe.spin_until(lambda: len(applied) >= 6, 5, "the commands flown")
    finally:
        stop_nodes([sim])
    assert mission[-1].state == MissionStatus.TIMEOUT and mission[-1].step == 6
    assert [ifc.stamp_ns(a.header.stamp) for a in applied] == [
        ifc.step_ns(k, 0.5) for k in range(6)
    ]
    assert [(a.accel.linear.x, a.accel.linear.y) for a in applied] == [(1.0, 2.0)] + [
        (0.0, 0.0)
    ] * 5
    assert len(reports) == 5 and all(
        "flying it on the safe command, zero acceleration" in r.message for r in reports
    )
    assert [r.message.split()[4] for r in reports] == [
        "1",
        "2",
        "3",
        "4",
        "5",
    ]  # "no command for step k ..."
    W, E = DiagnosticStatus.WARN, DiagnosticStatus.ERROR
    assert [r.level for r in reports] == [W, W, E, E, E]
    log = sim.log.read_text()
    assert "[WARN]" in log and "[ERROR]" in log and "no command for step 5 (t = 2.5 s)" in log


@pytest.mark.parametrize("package, exe, arg, words", [
    ("sim_pkg", "sim_node", "step_timeout:=-1.0",
     ("error: /sim: parameter step_timeout: expected a finite number > 0, got -1.0",)),
    ("planner_pkg", "planner_node", "mode:=bogus",
     ("error: /planner: parameter mode: expected one of nominal, closed_loop, minmax, "
      "got 'bogus'",)),
    ("enemy_pkg", "enemy_node", "scenario:=/no/such.yaml", ("/no/such.yaml", "cannot read file")),
])
def test_a_bad_parameter_at_start_up_exits_with_the_reason(ros_env, package, exe, arg, words):
    done = subprocess.run(
        [str(executable(package, exe)), "--ros-args", "-p", arg],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert all(w in done.stderr for w in words), done.stderr


def test_the_planner_reads_the_estimators_covariance_blocks_into_its_state_covariance():
    """/uav/estimate's pose and twist covariance (x-y corners) are the Kalman P's position and
    velocity blocks; the planner's (6, 6) state covariance has them on its diagonal blocks."""
    import numpy as np

    from planner_pkg.messages import covariance as _covariance
    from planner_pkg.messages import estimate as _estimate
    from uav_mpc_ros import cdr

    P = np.arange(36.0).reshape(6, 6)
    expected = np.zeros((6, 6))
    expected[0:2, 0:2], expected[2:4, 2:4] = P[0:2, 0:2], P[2:4, 2:4]
    _, odom = cdr.odometry(_estimate(0, np.arange(6.0), P))  # as the planner takes it
    assert np.array_equal(_covariance(odom), expected)


def test_a_lockstep_planner_step_is_never_cut_by_the_wall_clock():
    """With a time budget no step can meet (1 ns), minmax stops at its first bound (status
    ``deadline``) in real time; the same set-up in lockstep plans what an unbudgeted step plans,
    status and command, so a lockstep flight does not depend on the machine's load."""
    from dataclasses import replace

    import numpy as np

    from planner_pkg.planner_node import step_setup
    from uav_mpc.planners import PlannerSetup, make_planner
    from uav_mpc.scenario import load_scenario
    from uav_mpc.scenarios import scenario_file
    from uav_mpc.simulation import initial_state, observed_at_start

    s = load_scenario(scenario_file())  # thesis-7.1: minmax iterates from the start
    x, enemies = initial_state(s), observed_at_start(s)
    tight = replace(PlannerSetup.from_scenario(s), time_budget=1e-9)

    def first_steps(setup):
        planner = make_planner("minmax", setup)
        return [planner.plan(x, enemies) for _ in range(3)]

    real_time = first_steps(step_setup(tight, lockstep=False))
    lockstep = first_steps(step_setup(tight, lockstep=True))
    unbudgeted = first_steps(replace(tight, time_budget=10.0))
    assert [p.status for p in real_time] == ["deadline"] * 3
    assert [p.status for p in lockstep] == [p.status for p in unbudgeted] == ["optimal"] * 3
    for a, b in zip(lockstep, unbudgeted):
        assert np.array_equal(a.u, b.u) and np.array_equal(a.path, b.path)
