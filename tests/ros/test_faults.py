"""Faults in the running stack, with real nodes in separate processes over DDS.

- A planner whose estimate or enemy picture goes stale publishes the library's fallback and a
  diagnostics error naming what is stale (a planner node fed step by step by the test).
- A NaN position fix published into a running stack from outside it is dropped at the door
  (uav_mpc_ros.guarded); fixes off the sample grid or repeated are dropped, and a missing fix is
  predicted through.
- The planner or the estimator killed mid-mission is started again by the launcher; the
  simulator flies on its safe command meanwhile and says so, and the mission reaches the target.
"""

import json
import math
import os
import signal

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, Point, PointStamped
from nav_msgs.msg import Odometry
from uav_mpc_msgs.msg import EnemyArray, EnemyState, MissionStatus, PlannerStatus

from uav_mpc.estimator import StateEstimator
from uav_mpc.initial import initial_state
from uav_mpc.model import NU, UPREV
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner
from uav_mpc.scenario import load_scenario
from uav_mpc_bringup.launcher import MAX_RESTARTS, start_node, stop_nodes
from uav_mpc_bringup.recording import HELD_STATUS, by_stamp, decode, mission_log, read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, descendants, flying

THESIS = SCENARIOS / "thesis-7.1.yaml"
FIRST_COMMAND_TIMEOUT_S = 60.0  # a planner process starts (imports, discovery) before answering
HISTORY_DEPTH = ifc.STACK_QOS.depth  # steps of latched history a restarted node receives


# --- stale inputs: one planner node, the test plays simulator, estimator and enemy node ---------


class FeedsThePlanner:
    """Publishes what the planner hears for step k, as the simulator, estimator and enemy would."""

    def __init__(self, probe, scenario):
        self.probe, self.s, self.dt = probe, scenario, scenario.planner.dt
        n = probe.node
        self.pub = {t: n.create_publisher(c, t, ifc.STACK_QOS) for t, c in (
            (ifc.MISSION, MissionStatus), (ifc.ESTIMATE, Odometry), (ifc.ENEMIES, EnemyArray),
            (ifc.APPLIED, AccelStamped))}
        self.commands: dict[int, np.ndarray] = {}
        self.statuses: dict[int, PlannerStatus] = {}
        self.errors: list[DiagnosticStatus] = []
        self.applied: dict[int, np.ndarray] = {}
        self.sent: dict[int, np.ndarray] = {}  # estimates published: stamp -> [x, y, vx, vy]
        n.create_subscription(
            AccelStamped,
            ifc.COMMAND,
            lambda m: self.commands.setdefault(
                ifc.stamp_ns(m.header.stamp), np.array([m.accel.linear.x, m.accel.linear.y])
            ),
            ifc.STACK_QOS,
        )
        n.create_subscription(
            PlannerStatus,
            ifc.PLANNER_STATUS,
            lambda m: self.statuses.setdefault(ifc.stamp_ns(m.header.stamp), m),
            ifc.STACK_QOS,
        )
        n.create_subscription(DiagnosticArray, ifc.DIAGNOSTICS, lambda m: self.errors.extend(
            d for d in m.status if d.level == DiagnosticStatus.ERROR), ifc.STACK_QOS)

    def t(self, k: int) -> int:
        return ifc.step_ns(k, self.dt)

    def announce(self, k: int, estimate: bool = True, enemies: bool = True) -> None:
        """Step k: command applied from k-1 (planner's, else zero), status, estimate, platforms."""
        t, h = self.t(k), ifc.header(self.t(k))
        if k > 0:
            u = self.commands.get(self.t(k - 1), np.zeros(NU))
            self.applied[self.t(k - 1)] = u
            a = AccelStamped(header=ifc.header(self.t(k - 1)))
            a.accel.linear.x, a.accel.linear.y = float(u[0]), float(u[1])
            self.pub[ifc.APPLIED].publish(a)
        self.pub[ifc.MISSION].publish(
            MissionStatus(header=h, state=MissionStatus.RUNNING, time_s=k * self.dt, step=k)
        )
        if enemies:
            self.pub[ifc.ENEMIES].publish(
                EnemyArray(
                    header=h,
                    enemies=[
                        EnemyState(
                            id=e.id,
                            position=Point(x=e.position[0], y=e.position[1]),
                            range=e.range,
                            buffer=e.buffer,
                            layer=e.layer,
                        )
                        for e in self.s.enemies
                    ],
                )
            )
        if estimate:
            x0 = initial_state(self.s)
            pv = np.concatenate([x0[:2] + k * self.dt * x0[2:4], x0[2:4]])  # flying straight on
            self.sent[t] = pv
            msg = Odometry(header=h, child_frame_id=ifc.FRAME)
            msg.pose.pose.position.x, msg.pose.pose.position.y = float(pv[0]), float(pv[1])
            msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(pv[2]), float(pv[3])
            self.pub[ifc.ESTIMATE].publish(msg)

    def command(self, k: int, timeout: float = 10.0) -> np.ndarray:
        self.probe.spin_until(
            lambda: self.t(k) in self.commands, timeout, f"the command for step {k}"
        )
        return self.commands[self.t(k)]

    def predicted(self, k_estimate: int, k: int, planner) -> np.ndarray:
        """The estimate of step k_estimate predicted to step k with the applied commands (A.1)."""
        x = np.concatenate(
            [self.sent[self.t(k_estimate)], self.applied.get(self.t(k_estimate - 1), np.zeros(NU))]
        )
        for j in range(k_estimate, k):
            u = self.applied[self.t(j)]
            x = planner.model.A @ x + planner.model.B @ (u - x[UPREV])
        return x


def replay(feed, s, steps):
    """A library planner with the node's defaults that planned what the node did at ``steps``."""
    planner = make_planner("nominal", PlannerSetup.from_scenario(s))
    obs = [EnemyObservation(e.id, e.position, e.range + e.buffer) for e in s.enemies]
    for k in steps:
        prev = feed.applied.get(feed.t(k - 1), np.zeros(NU))
        planner.plan(np.concatenate([feed.sent[feed.t(k)], prev]), obs)
    return planner


def test_a_planner_without_fresh_inputs_falls_back_and_says_what_is_stale(probe, tmp_path):
    """Stale = more than two sample periods older than the newest step announced (ROS time):
    steps 2 and 3 without an estimate get no command (the simulator flies them on its safe
    command), step 4 gets the fallback (the tail of the step-1 plan, three steps on) from the
    step-1 estimate predicted to t_4;
    fresh inputs at step 5 give an optimal plan again; then the enemy picture goes stale."""
    s = load_scenario(THESIS)
    me = probe.node.get_name()  # the test plays the other nodes: it is their source
    planner = start_node("planner_pkg", "planner_node", "planner",
                         {"scenario": str(THESIS), "source_sim": me, "source_estimator": me,
                          "source_enemy": me}, tmp_path, {})
    feed = FeedsThePlanner(probe, s)
    library = make_planner("nominal", PlannerSetup.from_scenario(s))  # the node's defaults
    try:
        feed.announce(0)
        feed.command(0, FIRST_COMMAND_TIMEOUT_S)
        feed.announce(1)
        feed.command(1)
        for k in (2, 3):
            feed.announce(k, estimate=False)
            probe.spin_for(3 * feed.dt)  # three stale-check ticks of the planner
        feed.announce(4, estimate=False)
        u4 = feed.command(4)
        feed.announce(5)
        feed.command(5)
        for k in (6, 7):
            feed.announce(k, enemies=False)
            probe.spin_for(3 * feed.dt)
        feed.announce(8, enemies=False)
        u8 = feed.command(8)
        probe.spin_until(
            lambda: len(feed.errors) >= 2 and feed.t(8) in feed.statuses, 10, "the errors"
        )
    finally:
        stop_nodes([planner])
    assert sorted(feed.commands) == [feed.t(k) for k in (0, 1, 4, 5, 8)]
    u4_library = replay(feed, s, (0, 1)).fallback(feed.predicted(1, 4, library), 3).u
    np.testing.assert_allclose(u4, u4_library, rtol=0, atol=1e-9)
    u8_library = replay(feed, s, (0, 1, 5)).fallback(feed.predicted(8, 8, library), 3).u
    np.testing.assert_allclose(u8, u8_library, rtol=0, atol=1e-9)
    assert np.all(np.abs(np.array([u4, u8])) <= s.uav.accel_max)
    st = {k: feed.statuses[feed.t(k)] for k in (0, 1, 4, 5, 8)}
    assert [st[k].solver_status for k in st] == [
        "optimal",
        "optimal",
        "fallback",
        "optimal",
        "fallback",
    ]
    assert [st[k].fallback for k in st] == [False, False, True, False, True]
    assert not any(
        st[k].relaxed or st[k].infeasible for k in st
    )  # stale is neither relaxed nor infeasible
    assert [(st[k].fallback_steps, st[k].relaxed_steps) for k in st] == [
        (0, 0),
        (0, 0),
        (1, 0),
        (1, 0),
        (2, 0),
    ]
    assert [e.message for e in feed.errors] == [
        "no fresh estimate (newest t = 0.2 s) at t = 0.8 s: fallback (the last plan's tail)",
        "no fresh enemy picture (newest t = 1 s) at t = 1.6 s: fallback (the last plan's tail)"]
    log = planner.log.read_text()
    assert "[ERROR]" in log and "fresh again at t = 1 s" in log


# --- a NaN fix into a running stack ----------------------------------------------------------

NAN_STEP = 60  # of head-on-30's 106: the fix for t = 30 s


def test_a_nan_fix_from_outside_the_stack_is_dropped_at_the_door_and_counted(probe, tmp_path):
    """The NaN fix, published (latched) by the test before the mission gets there, comes from a
    publisher that is not the simulator: the estimator drops it unread (counted, with a warning
    naming the topic), the recorder does not record it, and the mission flies as without it.
    (A non-finite fix from the simulator itself is skipped by the estimator, predict only:
    tests/test_estimator.py, tests/test_reliability.py.)"""
    scenario = SCENARIOS / "head-on-30.yaml"
    dt = load_scenario(scenario).planner.dt
    t_nan = ifc.step_ns(NAN_STEP, dt)
    fix = probe.node.create_publisher(PointStamped, ifc.POSITION, ifc.STACK_QOS)
    fix.publish(PointStamped(header=ifc.header(t_nan), point=Point(x=math.nan, y=math.nan)))
    out = tmp_path / "run"
    with flying(probe, scenario, out, 1) as (run, _):
        assert run.wait(120) == 0, run.output
    assert not descendants(run.popen.pid)
    summary = json.loads((out / "summary.json").read_text())
    assert (
        summary["reached_target"]
        and summary["violation_steps"] == 0
        and summary["fallback_steps"] == 0
    )
    assert summary["foreign_messages"].get(ifc.POSITION, 0) >= 1
    _, messages = read(out / "recording.mcap")
    fixes = [f for f in decode(messages, ifc.POSITION) if ifc.stamp_ns(f.header.stamp) == t_nan]
    assert len(fixes) == 1 and math.isfinite(fixes[0].point.x)  # the simulator's only
    estimates = by_stamp(decode(messages, ifc.ESTIMATE))
    assert all(
        math.isfinite(v)
        for e in estimates.values()
        for v in (e.pose.pose.position.x, e.twist.twist.linear.y)
    )
    log = (out / "logs" / "estimator.log").read_text()
    assert "/uav/position: dropped 1 foreign publisher (only /sim)" in log
    assert "is not finite" not in log


def test_the_estimator_drops_off_grid_and_repeated_fixes_and_predicts_through_a_missing_one(
    probe, tmp_path
):
    """An estimator node fed by the test as the simulator: the estimates equal uav_mpc's
    StateEstimator on the good fixes, with two predictions where the fix of step 3 is missing."""
    s = load_scenario(THESIS)
    dt = s.planner.dt
    t = lambda k: ifc.step_ns(k, dt)  # noqa: E731
    estimator = start_node("planner_pkg", "estimator_node", "estimator",
                           {"scenario": str(THESIS), "source_sim": probe.node.get_name()},
                           tmp_path, {})
    n = probe.node
    pub_status = n.create_publisher(MissionStatus, ifc.MISSION, ifc.STACK_QOS)
    pub_fix = n.create_publisher(PointStamped, ifc.POSITION, ifc.STACK_QOS)
    pub_applied = n.create_publisher(AccelStamped, ifc.APPLIED, ifc.STACK_QOS)
    estimates = {}
    n.create_subscription(
        Odometry,
        ifc.ESTIMATE,
        lambda m: estimates.setdefault(ifc.stamp_ns(m.header.stamp), m),
        ifc.STACK_QOS,
    )
    x0 = initial_state(s)
    fixes = {k: x0[:2] + k * dt * x0[2:4] + [0.3 * k, -0.2 * k] for k in (1, 2, 4)}
    applied = {k: np.array([1.0 - k, 0.5 * k]) for k in range(4)}

    def fix(stamp, y):
        pub_fix.publish(
            PointStamped(header=ifc.header(stamp), point=Point(x=float(y[0]), y=float(y[1])))
        )

    def apply(k):
        a = AccelStamped(header=ifc.header(t(k)))
        a.accel.linear.x, a.accel.linear.y = applied[k]
        pub_applied.publish(a)

    try:
        pub_status.publish(
            MissionStatus(header=ifc.header(0), state=MissionStatus.RUNNING, step=0)
        )
        probe.spin_until(
            lambda: 0 in estimates, FIRST_COMMAND_TIMEOUT_S, f"the prior\n{estimator.tail()}"
        )
        apply(0)
        fix(t(1), fixes[1])
        probe.spin_until(lambda: t(1) in estimates, 10, "the estimate of step 1")
        fix(t(1), fixes[1] + 50.0)  # repeated: dropped
        fix(t(1) + t(1) // 2, fixes[2])  # between two samples: dropped
        for k in (1, 2, 3):
            apply(k)
        fix(t(2), fixes[2])
        fix(t(4), fixes[4])  # the fix of step 3 never comes
        probe.spin_until(
            lambda: t(4) in estimates, 10, f"the estimate of step 4\n{estimator.tail()}"
        )
        probe.spin_for(0.5)
    finally:
        stop_nodes([estimator])
    assert sorted(estimates) == [t(k) for k in (0, 1, 2, 4)]
    library = StateEstimator(dt, x0, s.noise.process_std, s.noise.measurement_std)
    u = np.zeros(NU)
    for k in (1, 2, 3, 4):
        library.predict(applied[k - 1] - u)
        u = applied[k - 1]
        if k in fixes:
            library.update(fixes[k])
        if k in (1, 2, 4):
            e = estimates[t(k)]
            got = [
                e.pose.pose.position.x,
                e.pose.pose.position.y,
                e.twist.twist.linear.x,
                e.twist.twist.linear.y,
            ]
            np.testing.assert_allclose(got, library.x[:4], rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                np.reshape(e.pose.covariance, (6, 6))[:2, :2], library.P[:2, :2], atol=1e-12
            )
    log = estimator.log.read_text()
    assert (
        "a second fix for t = 0.2 s: dropped" in log
        and "a fix stamped t = 0.3 s, off the sample grid" in log
    )


# --- killed and restarted mid-mission --------------------------------------------------------

KILL_AT_STEP = HISTORY_DEPTH + 20  # past the latched history: the estimator cannot replay from t_0


@pytest.mark.parametrize("node", ["planner", "estimator"])
def test_a_killed_planner_or_estimator_is_restarted_and_the_mission_reaches_the_target(
    probe, tmp_path, node
):
    """thesis-7.1, nominal. The steps the simulator reports flying on the safe command are
    flown with the command it reports (the recording shows it), all after the kill (and there
    is at least one with the planner gone: its restart never plans the step already waited for);
    the restarted node picks up (the estimator from the latched fixes) and the planner plans
    every later step. (A dead writer's last samples can be lost, so the recording may show a
    step before the restart as held that the planner did command.)"""
    out = tmp_path / "run"
    reports = []
    probe.node.create_subscription(
        DiagnosticArray,
        ifc.DIAGNOSTICS,
        lambda m: reports.extend(
            d for d in m.status if d.name == "sim: commands" and d.level != DiagnosticStatus.OK
        ),
        ifc.STACK_QOS,
    )
    with flying(probe, THESIS, out, KILL_AT_STEP) as (run, steps):
        os.kill(run.node_pids()[node], signal.SIGKILL)
        killed_at = steps[-1][1]
        probe.spin_until(
            lambda: run.popen.poll() is not None, 120, f"the end of the mission\n{run.output}"
        )
        assert run.wait() == 0, run.output
    assert not descendants(run.popen.pid)
    assert f"/{node} exited with code -9: restarted it (1 of at most {MAX_RESTARTS})" in run.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached_target"] and summary["end_reason"] == "reached_target", summary
    log = mission_log(out / "recording.mcap")
    dt = load_scenario(THESIS).planner.dt
    rows = log.trajectory[:-1]  # every step but the final state has the command it flew
    assert [round(r["t"] / dt) for r in rows] == list(range(len(rows)))  # no step missing
    said = {int(d.values[0].value): [float(v) for v in d.values[1].value.split()]
            for d in reports}  # step -> the safe command the simulator said it flew
    safe = set(said)
    assert all([rows[k]["ux"], rows[k]["uy"]] == u for k, u in said.items())  # and flew it
    held = {round(r["t"] / dt) for r in rows if r["status"] == HELD_STATUS}
    assert safe <= held and all(k >= killed_at for k in safe) and (safe or node == "estimator")
    after = [r["status"] for r in rows if round(r["t"] / dt) > max(held, default=killed_at)]
    assert after and set(after) <= {"optimal", "relaxed", "fallback"} and "optimal" in after
    restarted = (out / "logs" / f"{node}.1.log").read_text()
    if node == "estimator":
        assert "joined the mission at step" in restarted and "started from the fixes" in restarted
    print(
        f"{node} killed at step {killed_at}: {len(safe)} steps on the safe command, "
        f"{summary['fallback_steps']} fallback, min clearance {summary['min_clearance_m']:.1f} m, "
        f"{summary['violation_steps']} violation steps"
    )


# --- a silent planner: the simulator flies the tail of its last plan ------------------------

PLAN = np.array([[1.0, -0.5], [0.8, -0.4], [0.6, -0.3], [0.4, -0.2]])  # u_0..u_3, m/s^2
LAST_PLANNED = 3  # the planner answers steps 0..3, then falls silent


def test_a_silent_planners_last_plan_is_flown_to_its_end_then_zero_acceleration(probe, tmp_path):
    """A real simulator in lockstep; the test plays a planner that commands steps 0..3, publishes
    with step 3 the plan u_0..u_3 on /planner/status and then falls silent. The simulator flies
    steps 4, 5, 6 on that plan's u_1, u_2, u_3 (the steps after the plan's stamp), then zero
    acceleration, and reports each of them with the command it flew."""
    s = load_scenario(THESIS)
    sim = start_node("sim_pkg", "sim_node", "sim",
                     {"scenario": str(THESIS), "step_timeout": 0.2,
                      "source_planner": probe.node.get_name()}, tmp_path, {})
    dt, n = s.planner.dt, probe.node
    cmd = n.create_publisher(AccelStamped, ifc.COMMAND, ifc.STACK_QOS)
    plan = n.create_publisher(PlannerStatus, ifc.PLANNER_STATUS, ifc.STACK_QOS)
    applied: dict[int, list[float]] = {}
    said: dict[int, list[float]] = {}
    n.create_subscription(AccelStamped, ifc.APPLIED, lambda m: applied.setdefault(
        round(ifc.stamp_ns(m.header.stamp) * 1e-9 / dt), [m.accel.linear.x, m.accel.linear.y]),
        ifc.STACK_QOS)
    n.create_subscription(DiagnosticArray, ifc.DIAGNOSTICS, lambda m: said.update(
        (int(d.values[0].value), [float(v) for v in d.values[1].value.split()])
        for d in m.status if d.name == "sim: commands" and d.level != DiagnosticStatus.OK),
        ifc.STACK_QOS)

    def answer(m: MissionStatus) -> None:
        if m.step > LAST_PLANNED:
            return
        h = ifc.header(ifc.stamp_ns(m.header.stamp))
        if m.step == LAST_PLANNED:
            plan.publish(PlannerStatus(header=h, mode="test", solver_status="optimal",
                                       first_input=PLAN[0].tolist(),
                                       planned_inputs=PLAN.ravel().tolist()))
        a = AccelStamped(header=h)
        a.accel.linear.x, a.accel.linear.y = PLAN[0] if m.step == LAST_PLANNED else (0.0, 0.0)
        cmd.publish(a)

    n.create_subscription(MissionStatus, ifc.MISSION, answer, ifc.STACK_QOS)
    last = LAST_PLANNED + len(PLAN) + 1
    try:
        probe.spin_until(lambda: last in applied, FIRST_COMMAND_TIMEOUT_S, f"step {last}")
        probe.spin_for(0.2)
    finally:
        stop_nodes([sim])
    tail = {LAST_PLANNED + j: PLAN[j].tolist() for j in range(1, len(PLAN))}
    zero = {k: [0.0, 0.0] for k in range(LAST_PLANNED + len(PLAN), last + 1)}
    assert {k: applied[k] for k in range(LAST_PLANNED + 1, last + 1)} == tail | zero
    assert applied[LAST_PLANNED] == PLAN[0].tolist()  # the command it got for step 3
    assert {k: said[k] for k in tail | zero} == tail | zero  # reported as flown
    assert "the last plan's input (0.8, -0.4) m/s^2" in sim.log.read_text()
