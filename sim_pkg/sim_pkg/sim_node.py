"""The simulator node ``/sim``: the true UAV (uav_mpc.plant) and the noise, sample by sample.

Each sample step k (mission time t_k = k dt, stamp t_k on every message of the step) it
publishes, in this order, ``/clock`` (lockstep mode), ``/mission/status`` (RUNNING, or
REACHED_TARGET / TIMEOUT when the mission ends at t_k), the true state on ``/uav/odom`` and the
noisy position fix on ``/uav/position`` (from k = 1: the fix taken after the step, as in
uav_mpc.simulation). Then it waits for the acceleration command stamped t_k on
``/uav/accel_cmd`` and advances: it flies command + disturbance for dt, publishes the applied
command on ``/uav/accel_applied``, draws the next fix and publishes step k + 1, then the drawn
disturbance on ``/sim/disturbance`` (no node of the lockstep chain waits for it). A fleet's
statuses all go out before any UAV's state: the enemy picture of a step, which the planners
wait for, needs every UAV's state, so a UAV's end status is with the planners before it. The
step rules (t_k, the end of the mission, the disturbance gate) are the core's
uav_mpc.clock.MissionClock, the same the headless uav_mpc.simulation.simulate uses.

Time modes (parameter ``realtime``):
- lockstep (default): the sim advances as soon as the command for the current step arrives,
  faster than real time and deterministic as long as every command comes within
  ``step_timeout`` (default 1 s of wall time, some 100 times the slowest planner step measured,
  11 ms for minmax); the planner runs on ``/clock`` (use_sim_time), the enemy node and the
  estimator on their inputs' stamps. Without a command by then it flies the step on the safe
  command.
- real time: it advances every dt of wall time with the command for the current step, or on the
  safe command if that command is late.
In both modes step 0 waits for the first command, however long the nodes take to start.

Safe command: the tail of the last plan the planner published, then zero acceleration. Each
``/planner/status`` carries the planned accelerations u_0..u_{N-1} from its stamp t_p
(``planned_inputs``); a step t_k without a command flies u_j, j = (t_k - t_p)/dt, of the
newest plan heard, while j < N: the manoeuvre the planner chose around the ranges it saw at t_p
(it respects the acceleration box and the speed polygon as planned, and the ranges as far as
the picture at t_p held). Past the plan's end, or with no plan heard (step 0), or when the
newest plan has no usable inputs (a planner that publishes none), it is zero acceleration:
the UAV keeps its velocity, which respects every limit by construction and flies a straight
line the operator can predict. Holding the last
command instead keeps accelerating (past speed_max within seconds); the clamped K_cl feedback
steers straight at the target, through the defences. Neither the tail nor zero acceleration
knows of threats that moved since t_p, so a long outage is not safe: the sim reports every
step flown on the safe command, as a warning on ``/diagnostics`` and in its log, and as an
error from the third in a row (the planner has been silent for more than two sample periods).
While the planner or estimator restarts (2-3 s of wall time), lockstep flies a few such steps.

The scenario is this node's (parameter ``scenario``): it publishes it once on its latched
``~/scenario`` (uav_mpc_msgs/MissionScenario), where the other nodes take it from
(uav_mpc_ros.mission_scenario). A runtime goal the planner accepts arrives on ``planner/target``
(uav_mpc_msgs/MissionTarget): from then on the mission ends within that target's radius.

With ``exit_at_end`` (the mission launch file sets it) the node exits with status 0 two seconds
after the mission ends, and the launch file shuts the stack down.

The mission starts at once, or, with ``autostart`` false, when ``/sim/start`` (std_srvs/Trigger)
is called: the launcher does that once its recorder is connected.

A fleet file (``uavs:``) flies every UAV (uav_mpc.fleet's step, through the stack): one plant,
clock, noise stream (seed + i for UAV i) and safe command per UAV, each UAV's topics in its
namespace ``<id>/`` (``<id>/uav/odom``, ``<id>/uav/position``, ``<id>/mission/status``,
``<id>/uav/accel_applied``, ``<id>/sim/disturbance``; commands on ``<id>/uav/accel_cmd`` from
node ``<id>/planner`` only, its plans on ``<id>/planner/status``, its runtime target on
``<id>/planner/target``), one ``/clock``, and the fleet's ``mission/status`` (RUNNING while any
UAV flies; then REACHED_TARGET if every UAV reached its target, else TIMEOUT). A UAV within its
target's radius has arrived: its last status says so and it is published no more. Lockstep
advances once every flying UAV's command for the step is in; at step_timeout the UAVs without
one fly the step on their own safe command (the others their commands), so a late or dead
planner holds the fleet one step_timeout per step, no longer.

Only the planner steers: commands are taken through a guarded subscription
(uav_mpc_ros.guarded) that drops, unread, those of any publisher other than the one of node
``source_planner`` (default ``planner``) matched for this mission; of the planner's, a command
for a past or a future step, non-finite, or outside the acceleration box (uav_mpc.gate) is
refused too. Every refusal is counted by reason and reported with the next step (at most once a
second, and at the end) on ``/diagnostics`` (WARN "sim: rejected commands", one value per
reason and ``total``; the recording's summary.json reads the last one as ``rejected_commands``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, PointStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger
from uav_mpc_msgs.msg import MissionScenario, MissionStatus, MissionTarget, PlannerStatus

from uav_mpc.clock import MAX_TIME, REACHED_TARGET, MissionClock
from uav_mpc.flight_envelope import flown_scenario
from uav_mpc.gate import Rejections, command_rejection
from uav_mpc.noise import NoiseSource
from uav_mpc.plant import mission_plant
from uav_mpc.scenario import PLANT_MODELS, Scenario, load_scenario, with_plant
from uav_mpc_ros import cdr, mission_scenario, spinning
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import REPORT_PERIOD_S, Guard, guard_params

from . import messages

ZERO_ACCEL = np.zeros(2)  # m/s^2: keep the velocity (module docstring)
EXIT_GRACE_S = 2.0  # exit_at_end: time for the other nodes and a recorder to take the last step
SILENT_STEPS_ERROR = 3  # consecutive steps on the safe command from which the report is an error
#: /mission/status state for the core's end reason ("" while the mission goes on).
END_STATES = {"": MissionStatus.RUNNING, REACHED_TARGET: MissionStatus.REACHED_TARGET,
              MAX_TIME: MissionStatus.TIMEOUT}


def _plant_check(v: str) -> str | None:
    return None if v in ("", *PLANT_MODELS) else (
        f"expected one of {', '.join(PLANT_MODELS)} or empty (the scenario's), got {v!r}")


def _seed_check(v: int) -> str | None:
    return None if v >= -1 else f"expected -1 (the scenario's seed) or a seed >= 0, got {v}"


#: The node's parameters, declared in this order: name, default (its type is the parameter's),
#: description, check, numeric range, read-only. The docs' parameter reference is read from the
#: running node's parameter services, so these are what ``ros2 param describe`` shows.
PARAMETERS = (
    ifc.scenario_param(owner=True),
    ifc.Param("seed", -1, "noise seed; -1: the scenario's", _seed_check, (-1, 2**31 - 1), True),
    ifc.Param("realtime", False,
              "advance on the wall clock at the scenario's sample rate instead of "
              "in lockstep with the planner (and publish no /clock)", read_only=True),
    ifc.Param("step_timeout", 1.0,
              "lockstep: seconds of wall time to wait for a step's command before "
              "flying the step on the safe command (zero acceleration)",
              ifc.positive, (0.001, 3600.0), True),
    ifc.Param("autostart", True,
              "start the mission at once; false: wait for a call to /sim/start", read_only=True),
    ifc.Param("exit_at_end", False,
              f"exit (status 0) {EXIT_GRACE_S:g} s of wall time after the mission ends "
              "(a launch file then shuts the stack down)", read_only=True),
    ifc.Param("plant", "",
              f"the true aircraft, one of {', '.join(PLANT_MODELS)}; empty: the scenario's "
              "plant.model (the other nodes take it from ~/scenario)",
              _plant_check, read_only=True),
    ifc.Param("aircraft", "",
              "the JSBSim aircraft by name (J3Cub, c172x, ...); empty: the scenario's "
              "plant.aircraft", read_only=True),
    *guard_params(("planner",)),
)


class Vehicle:
    """One UAV the simulator flies: its true aircraft, clock, noise, topics and safe command.

    ``prefix``: its topics' namespace within the node's (``""`` for a single UAV: the stack's
    names as they are; ``"<id>/"`` for a fleet's UAV); ``seed``: its noise stream.
    """

    def __init__(self, node: "SimNode", s: Scenario, seed: int, prefix: str):
        flown = flown_scenario(s)  # with the JSBSim plant: fitted to the aircraft (measured)
        self.node, self.id, self.prefix = node, s.uav.id, prefix
        self.accel_max = flown.uav.accel_max  # m/s^2 per axis: the box commands must be in
        self.clock = MissionClock.of(flown)
        self.plant = mission_plant(flown, seed)
        self.wind = flown.wind.velocity  # (2,) m/s: the odometry's airspeed is relative to it
        self.drawn = flown.plant.model == "unicycle"  # an aircraft's disturbance is its own
        self.noise = NoiseSource(flown, seed)
        self.flying = True
        self.end_text = ""  # why its mission ended (the core's end reason), once it has
        self.pending: np.ndarray | None = None  # the command for the current step
        self.silent = 0  # consecutive steps flown on the safe command
        self.plan: tuple[int, np.ndarray] | None = None  # newest plan: stamp, inputs (N, 2) m/s^2
        pub = lambda typ, topic: node.create_publisher(  # noqa: E731
            typ, prefix + topic, ifc.qos_of(topic))
        self.pub_odom = pub(Odometry, ifc.ODOM)
        self.pub_fix = pub(PointStamped, ifc.POSITION)
        self.pub_applied = pub(AccelStamped, ifc.APPLIED)
        self.pub_disturbance = pub(AccelStamped, ifc.DISTURBANCE)
        self.pub_mission = pub(MissionStatus, ifc.MISSION)
        self.disturbance: bytes | None = None  # the step's, published after the next step's
        sources = None if not prefix else (prefix + "planner",)
        node.guard.subscribe(AccelStamped, prefix + ifc.COMMAND, self.on_command,
                             rejections=node.rejected, sources=sources, contract=ifc.COMMAND,
                             read=cdr.accel)  # read from its bytes, not deserialised
        node.guard.subscribe(PlannerStatus, prefix + ifc.PLANNER_STATUS, self.on_plan,
                             sources=sources, contract=ifc.PLANNER_STATUS, read=cdr.planner_status)
        node.create_subscription(MissionTarget, prefix + ifc.TARGET, self.on_target,
                                 mission_scenario.QOS)

    def name(self, text: str) -> str:
        """``text`` about this UAV, for a fleet's log: prefixed by its id."""
        return f"{self.id}: {text}" if self.prefix else text

    def on_target(self, msg: MissionTarget) -> None:
        """A runtime goal the planner accepted: the mission now ends within its radius."""
        target = np.array([msg.position.x, msg.position.y])
        self.clock = replace(self.clock, target=target, radius=msg.radius)
        self.node.get_logger().info(self.name(
            f"target moved to ({target[0]:.1f}, {target[1]:.1f}) m, radius {msg.radius:g} m"))

    def on_command(self, command: tuple[int, np.ndarray], info) -> None:
        """A command of the matched planner (the guard dropped everyone else's): its stamp and
        linear acceleration (uav_mpc_ros.cdr.accel)."""
        node = self.node
        if not node.started or node.ended or not self.flying:
            return  # before the start, or after the end: nothing to steer
        stamp, linear = command
        u = messages.acceleration(linear)
        reason = command_rejection(True, stamp, node.stamp(), u, self.accel_max)
        if reason:
            node.rejected.add(reason)
            return
        self.pending = u
        node.commanded()

    def on_plan(self, plan: tuple[int, np.ndarray], info) -> None:
        """Keep the newest plan's inputs (the safe command's tail, module docstring), read from
        its bytes (uav_mpc_ros.cdr.planner_status: bytes of another layout are dropped by the
        guard, named in its WARN).

        Only the matched planner's (guarded like the commands). A newer plan without usable
        inputs (none, an odd count, NaN/inf, outside the acceleration box) ends the older tail:
        the UAV no longer flies that plan.
        """
        stamp, u = plan
        if self.plan is not None and stamp <= self.plan[0]:
            return
        usable = (u.size % 2 == 0 and bool(np.all(np.isfinite(u)))
                  and bool(np.all(np.abs(u) <= self.accel_max)))
        self.plan = (stamp, u.reshape(-1, 2) if usable else np.zeros((0, 2)))

    def safe_command(self) -> np.ndarray:
        """The command (2,) m/s^2 for the current step without one: the plan's tail, else zero."""
        if self.plan is None:
            return ZERO_ACCEL
        inputs = self.plan[1]
        j = round((self.node.stamp() - self.plan[0]) / ifc.step_ns(1, self.node.dt))
        return inputs[j] if 0 <= j < len(inputs) else ZERO_ACCEL

    def fly(self, stamp: int, dt: float) -> None:
        """Fly this step with its command (or the safe command if none came) plus disturbance,
        then publish the command applied: with the next step's messages, in one burst that wakes
        each reader once (the step's readers wait for its state anyway). The disturbance, which
        no node of the chain reads, goes out after them (:meth:`publish_disturbance`)."""
        u, self.pending = self.pending, None
        late = u is None
        u = self.safe_command() if late else u
        w = self.clock.gate(self.noise.disturbance()) if self.drawn else ZERO_ACCEL
        self.plant.step(u + w, dt)
        self.pub_applied.publish(messages.accel(stamp, u))
        self.disturbance = messages.accel(stamp, w)
        if late or self.silent:
            self.report(late, u)

    def publish_disturbance(self) -> None:
        """The disturbance drawn for the step flown last (:meth:`fly`), once."""
        if self.disturbance is not None:
            self.pub_disturbance.publish(self.disturbance)
            self.disturbance = None

    def publish_status(self, k: int, stamp: int) -> None:
        """Its mission status at step k (its end, if it ends there)."""
        self.end_text = self.clock.end(k, self.plant.position) or ""
        self.pub_mission.publish(messages.mission_status(
            stamp, END_STATES[self.end_text], self.clock.time(k), k, self.end_text))
        self.flying = not self.end_text

    def publish_state(self, stamp: int, fix: bool) -> None:
        """Its true state at ``stamp`` and the fix drawn after the step flown to it."""
        still_air = self.drawn and not np.any(self.wind)  # the unicycle: along its heading
        self.pub_odom.publish(messages.odometry(stamp, self.plant, still_air))
        if fix:
            self.pub_fix.publish(messages.fix(
                stamp, self.plant.position + self.noise.measurement()))

    def report(self, late: bool, u: np.ndarray) -> None:
        """Log and diagnose each step flown on the safe command u, and the first in time again."""
        node = self.node
        level, text = self.late(u) if late else self.in_time()
        node.pub_diag.publish(messages.commands_report(
            node.stamp(), node.get_fully_qualified_name(), level, text, node.k, u))

    def late(self, u: np.ndarray) -> tuple[bytes, str]:
        """Log a step flown on the safe command u: a warning, an error from the third in a row."""
        self.silent += 1
        k = self.node.k
        what = ("zero acceleration" if not np.any(u)
                else f"the last plan's input ({u[0]:.3g}, {u[1]:.3g}) m/s^2")
        text = self.name(
            f"no command for step {k} (t = {self.clock.time(k)} s) in time: "
            f"flying it on the safe command, {what} "
            f"({self.silent} step{'s' * (self.silent > 1)} in a row)"
        )
        # one logging call site per severity (rclpy requires it)
        if self.silent < SILENT_STEPS_ERROR:
            self.node.get_logger().warning(text)
            return DiagnosticStatus.WARN, text
        self.node.get_logger().error(text)
        return DiagnosticStatus.ERROR, text

    def in_time(self) -> tuple[bytes, str]:
        """Log the first step commanded in time after steps on the safe command."""
        text = self.name(f"commands arriving in time again from step {self.node.k}")
        self.node.get_logger().info(
            f"{text} after {self.silent} step{'s' * (self.silent > 1)} on the safe command"
        )
        self.silent = 0
        return DiagnosticStatus.OK, text


class SimNode(Node):
    def __init__(self):
        super().__init__("sim")
        ifc.Parameters(self).declare(*PARAMETERS)
        value = lambda name: self.get_parameter(name).value  # noqa: E731
        given = load_scenario(value("scenario"))
        s = with_plant(given, value("plant") or None, value("aircraft") or None)
        if ifc.fleet_refusal(s, value("scenario")):
            raise ifc.StartupError(ifc.fleet_refusal(s, value("scenario")))
        seed = s.seed if value("seed") < 0 else value("seed")
        self.scenario_name = s.name
        self.realtime = value("realtime")
        self.step_timeout = value("step_timeout")
        self.exit_at_end = value("exit_at_end")
        self.k = 0
        self.t0_ns = 0
        self.started = self.ended = False
        self.rejected = Rejections()  # commands refused, by reason (module docstring)
        self.rejections_reported = -math.inf  # when (monotonic s)
        self.open_topics()
        self.vehicles = ([Vehicle(self, s.member(i), seed + i, f"{u.id}/")
                          for i, u in enumerate(s.members)] if s.is_fleet
                         else [Vehicle(self, s, seed, "")])
        self.dt = self.vehicles[0].clock.dt
        self.pub_scenario.publish(mission_scenario.message(
            value("scenario"), seed, None if s.plant == given.plant else s))
        self.open_timers()
        self.get_logger().info(
            f"scenario {s.name} ({value('scenario')}), dt {self.dt} s, "
            + (f"a fleet of {len(self.vehicles)}, " if s.is_fleet else "")
            + ("real time" if self.realtime else "lockstep"))
        if value("autostart"):
            self.start()

    def open_topics(self) -> None:
        """The node's publishers (the UAVs': :class:`Vehicle`), the input guard, ~/start."""
        pub = lambda typ, topic: self.create_publisher(typ, topic, ifc.qos_of(topic))  # noqa: E731
        self.pub_clock = pub(ClockMsg, ifc.CLOCK)
        self.pub_diag = pub(DiagnosticArray, ifc.DIAGNOSTICS)
        self.pub_fleet = None  # a fleet's own mission/status (set by open_timers for a fleet)
        self.pub_scenario = self.create_publisher(
            MissionScenario, "~/scenario", mission_scenario.QOS
        )
        self.guard = Guard(self, self.pub_diag, "sim", stamp=self.stamp)
        self.create_service(Trigger, "~/start", self.on_start)

    def open_timers(self) -> None:
        """Real time: the sample tick (started with the first command). Lockstep: the watchdog.

        The watchdog fires step_timeout after the newest step was published (reset with each
        step), so the step's command is waited for without polling. A fleet also publishes its
        own mission/status.
        """
        if self.vehicles[0].prefix:
            self.pub_fleet = self.create_publisher(MissionStatus, ifc.MISSION,
                                                   ifc.qos_of(ifc.MISSION))
        self.wall = Clock(clock_type=ClockType.SYSTEM_TIME)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.ticker = (
            None
            if not self.realtime
            else self.create_timer(self.dt, self.on_tick, clock=steady, autostart=False)
        )
        self.watchdog = (
            None
            if self.realtime
            else self.create_timer(self.step_timeout, self.on_watchdog, clock=steady)
        )

    # --- events ---------------------------------------------------------------------------

    def on_start(self, request, response):
        response.success = not self.started
        response.message = (
            "mission started" if response.success else "the mission has already started"
        )
        self.start()
        return response

    def start(self) -> None:
        if self.started:
            return
        self.started = True
        self.t0_ns = self.wall.now().nanoseconds if self.realtime else 0
        self.publish_step(fix=False)

    def flying(self) -> list[Vehicle]:
        return [v for v in self.vehicles if v.flying]

    def commanded(self) -> None:
        """A UAV's command for the current step came: lockstep advances once every flying UAV's
        has; real time starts its clock with the first."""
        if not self.realtime:
            if all(v.pending is not None for v in self.flying()):
                self.advance()
        elif self.ticker.is_canceled():
            self.ticker.reset()  # the mission clock starts with the first command

    def on_tick(self) -> None:
        if self.ended:
            self.ticker.cancel()
            return
        self.advance()

    def on_watchdog(self) -> None:
        """Lockstep: some command for step k not in within step_timeout of its publication."""
        if self.started and not self.ended and self.k > 0:
            self.advance()

    # --- the step -------------------------------------------------------------------------

    def stamp(self, k: int | None = None) -> int:
        return self.t0_ns + ifc.step_ns(self.k if k is None else k, self.dt)

    def advance(self) -> None:
        """Fly step k -> k + 1: every flying UAV its command (or its safe command) plus its
        disturbance; publish step k + 1."""
        stamp = self.stamp()
        flown = self.flying()
        for v in flown:
            v.fly(stamp, self.dt)
        self.k += 1
        self.publish_step(fix=True)
        for v in flown:
            v.publish_disturbance()

    def publish_step(self, fix: bool) -> None:
        stamp = self.stamp()
        if not self.realtime:
            self.pub_clock.publish(messages.clock(stamp))
        flying = self.flying()
        for v in flying:  # first: an end is in before a picture of the step can be
            v.publish_status(self.k, stamp)
        for v in flying:
            v.publish_state(stamp, fix)
        if self.pub_fleet is not None:
            self.publish_fleet_status(stamp)
        if not self.flying():
            self.end(self.vehicles[0].clock.time(self.k),
                     flying[-1].end_text if self.pub_fleet is None else self.fleet_end())
        due = time.monotonic() - self.rejections_reported > REPORT_PERIOD_S or self.ended
        if due and self.rejected.changed():
            self.rejections_reported = time.monotonic()
            self.report_rejections()
        if self.watchdog is not None:
            self.watchdog.reset()

    def fleet_end(self) -> str:
        """A fleet's end: reached_target if every UAV reached its target, else max_time."""
        reached = all(v.end_text == REACHED_TARGET for v in self.vehicles)
        return REACHED_TARGET if reached else MAX_TIME

    def publish_fleet_status(self, stamp: int) -> None:
        """The fleet's mission/status: RUNNING while any UAV flies, then how it ended."""
        text = "" if self.flying() else self.fleet_end()
        self.pub_fleet.publish(messages.mission_status(
            stamp, END_STATES[text], self.vehicles[0].clock.time(self.k), self.k, text))

    def end(self, t: float, text: str) -> None:
        """The mission ended at t s, for the reason ``text``: log it, exit soon (exit_at_end)."""
        self.ended = True
        self.get_logger().info(f"mission ended at t = {t} s (step {self.k}): {text}")
        if self.exit_at_end:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(EXIT_GRACE_S, self.finish, clock=steady)

    def finish(self) -> None:
        """End the node after the mission (``exit_at_end``)."""
        spinning.finish(self, f"mission ended: {self.scenario_name}")

    def report_rejections(self) -> None:
        """The commands refused so far, by reason (a WARN on /diagnostics and in the log)."""
        text = f"commands rejected up to step {self.k}: {self.rejected.text()}"
        self.get_logger().warning(text)
        self.pub_diag.publish(messages.rejections_report(
            self.stamp(), self.get_fully_qualified_name(), text, self.rejected))


def main() -> None:
    raise SystemExit(spinning.run_node(SimNode))


if __name__ == "__main__":
    main()
