"""The planner node ``/planner``: one uav_mpc planner step per sample period.

When it holds the state estimate (``/uav/estimate``) and the platforms (``/enemies``) of the
same stamp t_k, it plans from the estimate, with the previous input being the command the
simulator applied from t_{k-1} (``/uav/accel_applied``; without a simulator, its own last
command; zero at the start), and publishes, all stamped t_k: the acceleration command on
``/uav/accel_cmd``, ``/planner/status`` (uav_mpc_msgs/PlannerStatus, with the active mode), the
predicted path on ``/planner/path`` and as a line on ``/planner/markers`` (with the target; views:
at most about 5 Hz of wall time, uav_mpc_ros.interfaces.VIEW_PERIOD_S), and
``/diagnostics`` when the solver status or the mode changes, or at the first step without a safe
plan (its value ``no_safe_path`` turns ``true``: uav_mpc.verdict, from which the recording's
summary reports the mission's end reason). PlannerStatus carries the inputs the simulator
flies during an outage (``planned_inputs``): the plan's committed trajectory, its certified
prefix and then its escape until the escape's turn is over (its dash: zero acceleration on),
when the safety filter checked the step (uav_mpc MpcPlanner.committed_inputs), else the
plan's inputs u_0..u_{N-1} (``Plan.inputs``; empty for a planner without them). So a UAV
whose planner dies flies a trajectory certified against every platform's reachable disc.
The estimate's covariance
(Odometry pose and twist covariance, x-y blocks; a fleet UAV's the whole P of
``uav/estimate_covariance``, the estimate planned once both of its stamp are in) goes to
planners that take one (``plan(x, enemies, covariance=P)``, tightening by the estimation
error).
Once it hears ``/mission/status`` (a simulator is running the mission) it also waits for that
status for t_k, and for the command applied before t_k, and plans only while the status says
RUNNING, so the last step of a mission is never planned; without it (a replay, a real vehicle)
estimate and platforms suffice.

In lockstep (the node on ``/clock``) a step has no wall-clock time budget
(:func:`step_setup`): the simulator waits for its command, and the plan is the one the headless
planner makes from the same inputs, however loaded the machine; in real time the scenario's
budget holds (``planner.time_budget``, by default half a sample period).

Which step to plan, restart gating and staleness are the core's uav_mpc.scheduler.InputScheduler
(unit-tested without DDS); this node feeds it its messages and publishes what it plans.

Stale inputs: time here is the stamps' ROS time, and "now" is the newest step the simulator
announced (the newest estimate or platforms without a simulator). When the newest estimate or
enemy picture is more than two sample periods older than now, the planner publishes for now
the library's fallback (MpcPlanner.fallback: the last plan's tail, K_cl on the deviation) from
the newest estimate predicted to now with the commands applied since (A.1), status ``fallback``,
and a diagnostics ERROR naming what is stale; with no estimate at all it publishes only the error
(the simulator flies the step on its safe command). In lockstep ROS time stands still while
the simulator waits for a command, so a missing estimate first costs two steps flown on the
simulator's safe command (each after its step_timeout); the stale check then runs on a wall
timer of one sample period, so a stack on the fallback runs at the real-time rate, not faster,
until the inputs are fresh again. Steps announced before this process started (the latched
history a restarted planner receives) are never planned (but step 0, which the simulator
waits for) and never count as now: a restarted planner plans from the next step the simulator
announces, and waits two live periods before it falls back. In real time,
steps keep coming while DDS discovery completes (about a second after a start): an input whose
publisher is not matched by then counts as stale for those steps and is reported so.

A fleet's UAV (its planner in ``/<id>``): each step it plans through uav_mpc.fleet_pilot's
FleetPilot with the other UAVs' plans from their ``<id>/planner/fleet_plan``
(planner_pkg.fleet_link); its own (uav_mpc_msgs/FleetPlan: p_0..p_N, L_i, T*) goes out before
its command, and at its mission's end it publishes an empty plan and path (it has left the
mission).

Counters: ``step``, ``relaxed_steps`` and ``fallback_steps`` of PlannerStatus count what this
process planned; the recording's summary.json counts the whole mission across restarts.

Scenario: the simulator's (uav_mpc_ros.mission_scenario), or the read-only ``scenario``
parameter's (to plan without a simulator, e.g. on a replay; refused if a simulator flies
another). Runtime goals (``/goal_pose``, the ``fly_mission`` action) move the target
(planner_pkg.goals), checked against the newest platforms heard (before the mission starts:
the scenario's, where they start): the target is latched on ``/planner/target`` for the
simulator, and PlannerStatus.clearance is the distance from the estimate to the nearest true range.

Parameters ``mode``, ``horizon``, ``q``, ``r``, ``deflection_deg`` and ``disturbance_bound``
can be set at any time; an invalid value is rejected with the reason. An accepted
change takes effect at the start of the next control step, never during a solve: the planner is
rebuilt then (its deflection sides start afresh). The first planner is built at start-up, before
the node advertises its topics, so a mission started once they are heard (``uav-mpc launch``)
does not wait at step 0 for its construction. The numeric parameters default to the
scenario's values at start-up; ``mode`` defaults to nominal. A restarted planner starts from
these defaults and the arguments it is started with (``uav-mpc launch`` passes --mode again).

Bounded inputs: each input is a guarded subscription (uav_mpc_ros.guarded) that takes
only the messages of its node (``source_sim``, ``source_estimator``, ``source_enemy``), at most
``max_message_bytes`` each and ``max_input_rate`` per second; at most ``max_pending`` messages
per input wait in the scheduler (the one stamped farthest ahead is dropped); an enemy picture of
more than ``max_platforms`` keeps the nearest to the estimate. Every drop is counted and
reported as a diagnostics WARN naming the topic and the limit (at most once a second).

BLAS runs single-threaded in this process (``uav_mpc.threads.pin_blas``, whoever starts it), as
every planner's solves do anyway: multi-threaded OpenBLAS spikes the small solves of a step by
an order of magnitude on a shared machine. No garbage collection starts between the inputs of a
step and its last message (uav_mpc.collector): a full collection takes tens of milliseconds.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Any, Callable

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from threadpoolctl import threadpool_info
from uav_mpc_msgs.msg import (
    EnemyArray,
    EstimateCovariance,
    FleetPlan,
    MissionStatus,
    MissionTarget,
    PlannerStatus,
)
from visualization_msgs.msg import MarkerArray

from uav_mpc.assumptions import MAX_HORIZON, MAX_PLATFORMS
from uav_mpc.collector import collector_paused
from uav_mpc.gate import nearest
from uav_mpc.goals import clearance, goal_rejection
from uav_mpc.planners import EnemyObservation, MpcPlanner, Plan, PlannerSetup, make_planner
from uav_mpc.rules import MODE, MODES
from uav_mpc.scenario import Scenario
from uav_mpc.scheduler import InputScheduler
from uav_mpc.simulation import observed_at_start
from uav_mpc.threads import pin_blas
from uav_mpc.verdict import unsafe_step
from uav_mpc_ros import cdr, mission_scenario
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import Guard, guard_params
from uav_mpc_ros.mission_scenario import ScenarioSource
from uav_mpc_ros.spinning import run_node

from . import messages
from .fleet_link import FleetLink, fleet_plan
from .goals import GoalServer

TRUNCATED = "pictures truncated"  # drop reasons of the planner's own (beyond the guard's)
PENDING = "beyond the waiting limit"


def _field_check(name: str):
    """The check of a parameter that is the PlannerSetup field ``name``: the set-up's own rule."""
    return lambda v: PlannerSetup.problem(name, v)


def _blas_threads() -> str:
    """The BLAS libraries loaded and their thread counts, for the log."""
    return ", ".join(f"{i['internal_api']} {i['num_threads']}" for i in threadpool_info()
                     if i["user_api"] == "blas")


def planner_setup(s: Scenario, values: dict) -> PlannerSetup:
    """The planner set-up of scenario ``s`` with the parameter ``values`` (raises ValueError)."""
    return PlannerSetup.from_scenario(s, horizon=values["horizon"], q=values["q"], r=values["r"],
                                      deflection_deg=values["deflection_deg"],
                                      disturbance_bound=values["disturbance_bound"])


#: A lockstep step's time budget (s): none that binds. The simulator waits for the command (at
#: most its ``step_timeout``), so a budget of wall time would only make the plan depend on the
#: machine's load: a loaded machine cut re-linearisations and minmax iterations short that
#: the headless fleet, given the same inputs, completed, and the two flights parted.
LOCKSTEP_TIME_BUDGET_S = sys.float_info.max


def step_setup(setup: PlannerSetup, lockstep: bool) -> PlannerSetup:
    """``setup`` as the node plans with it: in ``lockstep`` (the node on ``/clock``) without a
    wall-clock budget (LOCKSTEP_TIME_BUDGET_S), so that a step plans what the headless planner
    plans from the same inputs whatever the load; in real time with the scenario's budget."""
    return replace(setup, time_budget=LOCKSTEP_TIME_BUDGET_S) if lockstep else setup


#: The parameters declared before the scenario is known (it may come from the simulator).
FIRST_PARAMETERS = (
    ifc.scenario_param(owner=False),
    ifc.Param("mode", "nominal", f"planner: {' | '.join(MODES)}", MODE.reason),
)
#: The parameters that are PlannerSetup fields, checked by the set-up's own rule: name, the
#: scenario's value (the default), description, numeric range.
SETUP_PARAMETERS: tuple[tuple[str, Callable[[Scenario], Any], str, tuple[float, float]], ...] = (
    ("horizon", lambda s: s.planner.horizon, "prediction horizon N (steps)", (1, MAX_HORIZON)),
    ("q", lambda s: s.planner.q, "weight on the position error (> 0)", (1e-9, 1e9)),
    ("r", lambda s: s.planner.r, "weight on the input increments (> 0)", (1e-9, 1e9)),
    ("deflection_deg", lambda s: s.planner.deflection_deg,
     "head-on deflection angle (deg, 0 = off)", (0.0, 90.0)),
    ("disturbance_bound", lambda s: s.disturbance_bound,
     "per-axis disturbance bound minmax assumes (m/s^2)", (0.0, 1e3)),
)
#: The parameters declared after the set-up's: the picture's limit and the input guard's.
LAST_PARAMETERS = (
    ifc.Param("max_platforms", MAX_PLATFORMS, "most platforms planned against; a bigger "
              "picture keeps the nearest", range=(1, 2**31 - 1), read_only=True),
    *guard_params(("sim", "estimator", "enemy")),
)
#: The parameters a planner set-up is built from (``setup_check``).
PARAMETERS = tuple(p.name for p in FIRST_PARAMETERS) + tuple(row[0] for row in SETUP_PARAMETERS)


def scenario_parameters(s: Scenario) -> list[ifc.Param]:
    """The parameters declared once scenario ``s`` is known, the set-up's defaulting to its."""
    return [ifc.Param(name, default(s), text, _field_check(name), limits)
            for name, default, text, limits in SETUP_PARAMETERS] + list(LAST_PARAMETERS)


class PlannerNode(Node):
    def __init__(self):
        super().__init__("planner")
        self.params = ifc.Parameters(self, extra_check=self.setup_check)
        self.params.declare(*FIRST_PARAMETERS)
        # The scenario: the given one, or the simulator's (waits for it).
        self.source = ScenarioSource(self, self.get_parameter("scenario").value)
        s, _ = self.source.scenario()
        self.scenario = s  # the mission's; a runtime goal moves the target of the set-up
        self.params.declare(*scenario_parameters(s))
        self.add_post_set_parameters_callback(self.on_parameters_set)
        self.planner: MpcPlanner | None = None
        self.goal: np.ndarray | None = None  # target (2,) m of the last accepted runtime goal
        self.goal_radius = s.target.radius
        #: stamp -> platform centres (n, 2) m and true ranges (n,) m, for the clearance
        self.ranges: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.newest_platforms: list[EnemyObservation] | None = None
        self.rebuild = False  # build the planner at the next control step (a change)
        # messages published before this (wall time) are the mission's past
        self.started_ns = time.time_ns()
        self.inputs = InputScheduler(s.planner.dt, self.get_parameter("max_pending").value)
        self.max_platforms = self.get_parameter("max_platforms").value
        self.planned: int | None = None  # stamp of the last plan() (the fallback flies its tail)
        self.steps = self.relaxed_steps = self.fallback_steps = 0
        self.reported: tuple[str, str, bool] | None = None
        self.unsafe = False  # some step of this process had no safe plan (uav_mpc.verdict)
        self.stale: list[str] = []  # what was stale at the last step
        # Built before the topics are advertised (compiled code loaded, numba's escape turns
        # warmed: 1-2 s): a launcher starts the mission once every topic has its publisher,
        # so step 0 waits for a plan, not for the planner's construction.
        self.build()
        self.open_topics()
        self.fleet = (None if self.source.fleet is None else FleetLink(
            self, self.guard, self.source.fleet, self.source.index, self.inputs.mission_time))
        if self.fleet is not None:
            self.pub_fleet_plan = self.create_publisher(FleetPlan, ifc.FLEET_PLAN, ifc.STACK_QOS)
            #: stamp -> a fleet UAV's estimate (state, live) and its whole covariance (6, 6),
            #: each kept until the other of its stamp is in (:meth:`pair`)
            self.estimates: dict[int, tuple[list[float], bool]] = {}
            self.covariances: dict[int, np.ndarray] = {}
            self.subs[ifc.ESTIMATE_COVARIANCE] = self.guard.subscribe(
                EstimateCovariance, ifc.ESTIMATE_COVARIANCE, self.on_covariance,
                read=cdr.estimate_covariance)
        self.create_timer(s.planner.dt, self.check_stale,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"BLAS threads: {_blas_threads() or 'none'}")

    def open_topics(self) -> None:
        """The publishers (path and markers reused), the goal server, the guarded inputs."""
        pub = lambda typ, topic: self.create_publisher(typ, topic, ifc.STACK_QOS)  # noqa: E731
        self.pub_cmd = pub(AccelStamped, ifc.COMMAND)
        self.pub_status = pub(PlannerStatus, ifc.PLANNER_STATUS)
        self.pub_path = pub(PathMsg, ifc.PATH)
        self.path = PathMsg()  # reused from step to step (messages.path)
        self.pub_markers = pub(MarkerArray, ifc.PLANNER_MARKERS)
        self.marker_array = messages.marker_array()  # reused (messages.path_markers)
        self.views = ifc.ViewThrottle()
        self.pub_diag = pub(DiagnosticArray, ifc.DIAGNOSTICS)
        self.pub_target = self.create_publisher(MissionTarget, ifc.TARGET, mission_scenario.QOS)
        self.goals = GoalServer(self, self.goal_check, self.set_goal, self.scenario.target.radius)
        self.guard = Guard(self, self.pub_diag, "planner")
        # the per-step inputs read from their bytes (uav_mpc_ros.cdr), not deserialised
        self.subs = {t: self.guard.subscribe(c, t, cb, read=read) for t, c, cb, read in (
            (ifc.ESTIMATE, Odometry, self.on_estimate, cdr.odometry),
            (ifc.ENEMIES, EnemyArray, self.on_enemies, cdr.enemy_array),
            (ifc.MISSION, MissionStatus, self.on_mission, cdr.mission_status),
            (ifc.APPLIED, AccelStamped, self.on_applied, cdr.accel))}
        self.subs[ifc.ENEMIES].limit_texts[TRUNCATED] = (
            f"limit {self.max_platforms} platforms, the nearest kept")
        for sub in self.subs.values():
            sub.limit_texts[PENDING] = f"limit {self.inputs.max_pending} waiting"

    def setup_check(self, values: dict) -> str | None:
        """Why parameter ``values`` give no valid planner set-up, or None."""
        if len(values) < len(PARAMETERS):
            return None  # still declaring
        try:
            planner_setup(self.scenario, values)
        except ValueError as exc:
            return str(exc)
        return None

    def goal_check(self, target: np.ndarray, radius: float) -> str | None:
        """Why a runtime goal is refused (uav_mpc.goals), against the newest platforms heard,
        or before any (a mission not started yet), the scenario's where they start."""
        platforms = self.newest_platforms
        if platforms is None:
            platforms = observed_at_start(self.scenario)
        return goal_rejection(target, radius, platforms)

    def set_goal(self, target: np.ndarray, radius: float) -> None:
        """Fly to ``target`` from the next control step; the mission ends within ``radius``."""
        self.goal, self.goal_radius = target, radius
        self.rebuild = True
        self.pub_target.publish(messages.target(max(self.ranges, default=0), target, radius))

    def on_parameters_set(self, params) -> None:
        self.rebuild = True
        self.get_logger().info("accepted " + ", ".join(f"{p.name} = {p.value}" for p in params)
                               + ": applied at the next control step")

    # --- inputs: into the scheduler -------------------------------------------------------

    def live(self, info) -> bool:
        """Whether a message was published while this process listens (not the latched past)."""
        return info["source_timestamp"] >= self.started_ns

    def held(self, topic: str, kept: bool) -> None:
        """Count an input the scheduler dropped (max_pending)."""
        if not kept:
            self.subs[topic].drop(PENDING)

    def on_estimate(self, estimate: tuple[int, np.ndarray], info) -> None:
        """An estimate: its stamp and Odometry doubles (uav_mpc_ros.cdr.odometry)."""
        (stamp, odom), live = estimate, self.live(info)
        if self.fleet is not None:  # with its whole covariance, as the headless fleet plans
            self.estimates[stamp] = (messages.estimate_state(odom), live)
            self.pair(stamp)
            return
        self.held(ifc.ESTIMATE, self.inputs.estimate(
            stamp, messages.estimate_state(odom), live, messages.covariance(odom)))
        self.step()

    def on_covariance(self, covariance: tuple[int, np.ndarray], info) -> None:
        """A fleet UAV's whole covariance: its stamp and (6, 6) (uav_mpc_ros.cdr)."""
        stamp, P = covariance
        self.covariances[stamp] = P
        self.pair(stamp)

    def pair(self, stamp: int) -> None:
        """A fleet UAV's estimate of ``stamp`` into the scheduler once its whole covariance is
        in too (its estimator publishes it just before; the Odometry has only the position and
        velocity blocks). Older unpaired ones are dropped, at most max_pending kept each."""
        if stamp in self.estimates and stamp in self.covariances:
            (state, live), P = self.estimates.pop(stamp), self.covariances.pop(stamp)
            for kept in (self.estimates, self.covariances):
                for old in [t for t in kept if t < stamp]:
                    del kept[old]
            self.held(ifc.ESTIMATE, self.inputs.estimate(stamp, state, live, P))
            self.step()
            return
        for kept in (self.estimates, self.covariances):
            while len(kept) > self.inputs.max_pending:
                del kept[min(kept)]

    def on_enemies(self, picture: tuple[int, list[cdr.Platform]], info) -> None:
        """A picture: its stamp and platforms (uav_mpc_ros.cdr.enemy_array)."""
        stamp, platforms = picture
        enemies, ranges = self.truncated(
            stamp, *messages.observations(platforms, self.scenario.enemies))
        if stamp >= max(self.ranges, default=-1):
            self.newest_platforms = enemies
        self.ranges[stamp] = (
            np.array([e.position for e in enemies]).reshape(-1, 2), np.array(ranges))
        self.held(ifc.ENEMIES, self.inputs.platforms(stamp, enemies, self.live(info)))
        self.step()

    def truncated(self, stamp: int, enemies: list[EnemyObservation], ranges: list[float]
                  ) -> tuple[list[EnemyObservation], list[float]]:
        """The ``max_platforms`` platforms nearest the estimate at ``stamp`` (the picture's)."""
        if len(enemies) <= self.max_platforms:
            return enemies, ranges
        at = self.inputs.position_near(stamp)
        at = self.scenario.uav.position if at is None else at
        keep = nearest(np.array([e.position for e in enemies]), at, self.max_platforms)
        self.subs[ifc.ENEMIES].drop(TRUNCATED)
        return [enemies[i] for i in keep], [ranges[i] for i in keep]

    def on_mission(self, status: cdr.Status, info) -> None:
        """A mission status (uav_mpc_ros.cdr.mission_status)."""
        running, stamp = status.state == MissionStatus.RUNNING, status.stamp
        if not running:
            self.goals.end(status.message, reached=status.state == MissionStatus.REACHED_TARGET)
            if self.fleet is not None:  # an empty path: this UAV has left the fleet's mission
                self.pub_fleet_plan.publish(fleet_plan(stamp, None))
                self.pub_path.publish(PathMsg(header=ifc.header(stamp)))
        self.held(ifc.MISSION, self.inputs.status(stamp, status.step, running, self.live(info)))
        if running:
            self.step()

    def on_applied(self, applied: tuple[int, np.ndarray], info) -> None:
        """The command applied: its stamp and linear acceleration (uav_mpc_ros.cdr.accel)."""
        stamp, linear = applied
        self.held(ifc.APPLIED, self.inputs.command_applied(stamp, messages.acceleration(linear)))
        self.step()

    # --- the control step -----------------------------------------------------------------

    def time(self, stamp: int) -> str:
        """Mission time of a stamp (s), for messages."""
        return f"{self.inputs.mission_time(stamp):.9g}"

    def step(self) -> None:
        """Plan the scheduler's next step, if any."""
        step = self.inputs.next_step()
        if step is None:
            return
        stamp, x, enemies = step
        if self.fleet is not None and not self.fleet.told_before(stamp):
            return  # the others' plans of the step before first (planner_pkg.fleet_link)
        self.take(stamp)
        if self.stale:
            self.get_logger().info(
                f"estimate and platforms fresh again at t = {self.time(stamp)} s: planning"
            )
            self.stale, self.reported = [], None
        self.planned = stamp
        with collector_paused():  # a collection due meanwhile runs after the messages went out
            covariance = self.inputs.covariances.get(stamp)
            plan = (self.planner.plan(x, enemies, covariance=covariance) if self.fleet is None
                    else self.fleet.plan(self.planner, stamp, x, enemies, covariance))
            self.publish(stamp, plan, x[:2])
            self.planner.prepare()  # the next step's route goal, after the command went out

    def check_stale(self) -> None:
        """Wall tick: the fallback for "now" if an input is stale (module docstring)."""
        stale = self.inputs.stale()
        if stale is None:
            return
        t, newest = stale.t, stale.newest
        self.take(t)
        x = self.inputs.predicted(t, self.planner.model)
        text = self.stale_text(t, stale.names, newest, x is not None)
        if stale.names != self.stale:
            self.get_logger().error(text)
        self.stale = stale.names
        if x is not None:
            dt_ns = ifc.step_ns(1, self.scenario.planner.dt)
            since = None if self.planned is None else round((t - self.planned) / dt_ns)
            self.publish(t, self.planner.fallback(x, since), x[:2], stale=True)
        self.pub_diag.publish(messages.stale_report(
            ifc.header(t), self.get_fully_qualified_name(), text, stale.names))

    def stale_text(self, t: int, names: list[str], newest: dict[str, int],
                   fallback: bool) -> str:
        """What is stale at stamp t (``names``, each newest stamp or -1) and what is flown."""
        what = " and ".join(
            f"{name} (newest "
            + (f"t = {self.time(newest[name])} s)" if newest[name] >= 0 else "none)")
            for name in names
        )
        return f"no fresh {what} at t = {self.time(t)} s: " + (
            "fallback (the last plan's tail)"
            if fallback
            else "no estimate to fall back from"
        )

    def take(self, stamp: int) -> None:
        """Make stamp the step being planned (older inputs are dropped); rebuild if due."""
        self.inputs.take(stamp)
        newest = max((t for t in self.ranges if t <= stamp), default=None)
        self.ranges = {t: v for t, v in self.ranges.items() if newest is None or t >= newest}
        if self.rebuild:
            self.build()

    def build(self) -> None:
        """Rebuild the planner from the current parameters (keeping the old one if that fails)."""
        self.rebuild = False
        values = self.params.values()
        try:
            setup = step_setup(planner_setup(self.scenario, values),
                               self.get_parameter("use_sim_time").value)
            if self.goal is not None:
                setup = replace(setup, target=self.goal)
            self.planner = make_planner(values["mode"], setup)
            self.inputs.dt = setup.dt
        except ValueError as exc:
            if self.planner is None:
                raise
            self.get_logger().error(
                f"cannot rebuild the planner ({exc}); keeping {self.planner.name}"
            )
            return
        self.get_logger().info(
            f"planner {values['mode']}: N = {setup.horizon}, q = {setup.q}, r = {setup.r}, "
            f"deflection {setup.deflection_deg} deg, disturbance bound {setup.disturbance_bound}"
        )

    def publish(self, stamp: int, plan: Plan, position: np.ndarray, stale: bool = False) -> None:
        """Command, status, path and markers of a plan for stamp made from the estimated
        ``position`` (2,) m; diagnostics on a status change; the action's feedback.

        ``stale``: the fallback for stale inputs (no problem was posed: not ``infeasible``).
        """
        h = ifc.header(stamp)
        if self.fleet is not None and self.fleet.pilot is not None:
            # first: the other planners take it for their next step (fleet_link)
            self.pub_fleet_plan.publish(fleet_plan(stamp, self.fleet.pilot))
            self.fleet.told = stamp
        # the command before the rest: the simulator's step waits for it, not for the others
        self.pub_cmd.publish(messages.command(stamp, plan.u))
        self.inputs.command_sent(stamp, plan.u)  # the simulator's /uav/accel_applied overrides it
        self.relaxed_steps += plan.status == "relaxed"
        self.fallback_steps += plan.status == "fallback"
        mode = self.planner.name
        clear = self.clearance_at(stamp, position)
        counts = (self.steps, self.relaxed_steps, self.fallback_steps)
        flown = replace(plan, inputs=self.planner.committed_inputs(plan))  # the outage's tail
        self.pub_status.publish(messages.status(stamp, mode, flown, counts, clear, stale))
        distance = float(np.linalg.norm(position - self.planner.setup.target))
        self.goals.feedback(distance, clear, mode, plan.status)
        self.steps += 1
        if self.views.due():  # views: at most about 5 Hz of wall time (ifc.VIEW_PERIOD_S)
            self.pub_path.publish(messages.path(self.path, h, plan.path, self.planner.setup.dt))
            self.pub_markers.publish(messages.path_markers(
                self.marker_array, stamp, plan.path, self.planner.setup.target, self.goal_radius))
        self.unsafe = self.unsafe or unsafe_step(plan)
        if (mode, plan.status, self.unsafe) != self.reported and not stale:
            self.reported = (mode, plan.status, self.unsafe)
            self.pub_diag.publish(messages.plan_report(
                h, self.get_fully_qualified_name(), mode, plan, self.steps - 1, self.unsafe))

    def clearance_at(self, stamp: int, position: np.ndarray) -> float:
        """Distance (m) from ``position`` (2,) m to the nearest true range heard by ``stamp``."""
        newest = max((t for t in self.ranges if t <= stamp), default=None)
        return clearance(position, *self.ranges[newest]) if newest is not None else float("inf")


def main() -> None:
    pin_blas(1)  # module docstring
    raise SystemExit(run_node(PlannerNode))


if __name__ == "__main__":
    main()
