"""The planner node ``/planner``: one uav_mpc planner step per sample period.

When it holds the state estimate (``/uav/estimate``) and the platforms (``/enemies``) of the
same stamp t_k, it plans from the estimate, with the previous input being the last command it
sent (zero before the first), and publishes, all stamped t_k: the acceleration command on
``/uav/accel_cmd``, ``/planner/status`` (uav_mpc_msgs/PlannerStatus, with the active mode), the
predicted path on ``/planner/path`` and as a line on ``/planner/markers`` (with the target), and
``/diagnostics`` when the solver status or the mode changes. Once it hears ``/mission/status``
(a simulator is running the mission) it also waits for that status for t_k and plans only while
it says RUNNING, so the last step of a mission is never planned; without it (a replay, a real
vehicle) estimate and platforms suffice.

Parameters ``mode``, ``horizon``, ``q``, ``r``, ``deflection_deg``, ``disturbance_bound`` and
``scenario`` can be set at any time; an invalid value is rejected with the reason. An accepted
change takes effect at the start of the next control step, never during a solve: the planner is
rebuilt then (its deflection sides start afresh). The numeric parameters default to the
scenario's values at start-up; ``mode`` defaults to nominal.
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Point, PoseStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.node import Node
from sim_pkg import interfaces as ifc
from uav_mpc.model import NU
from uav_mpc.planners import EnemyObservation, MpcPlanner, Plan, PlannerSetup, make_planner
from uav_mpc.scenario import MODES, Scenario, ScenarioError, load_scenario
from uav_mpc_msgs.msg import EnemyArray, MissionStatus, PlannerStatus
from visualization_msgs.msg import Marker, MarkerArray

PARAMETERS = ("scenario", "mode", "horizon", "q", "r", "deflection_deg", "disturbance_bound")
MAX_HORIZON = 200  # steps; a longer horizon is rejected (the QP grows as N^2)
LEVEL = {"optimal": DiagnosticStatus.OK, "relaxed": DiagnosticStatus.WARN}  # anything else: ERROR


def _mode_check(v: str) -> str | None:
    return None if v in MODES else f"expected one of {', '.join(MODES)}, got {v!r}"


def _deflection_check(v: float) -> str | None:
    return None if math.isfinite(v) and 0 <= v < 90 else f"expected degrees in [0, 90), got {v!r}"


def _bound_check(v: float) -> str | None:
    return None if math.isfinite(v) and v >= 0 else f"expected a finite number >= 0 (m/s^2), got {v!r}"


def _horizon_check(v: int) -> str | None:
    return None if 1 <= v <= MAX_HORIZON else f"expected an integer in [1, {MAX_HORIZON}], got {v!r}"


def planner_setup(values: dict) -> tuple[Scenario, PlannerSetup]:
    """The scenario and planner set-up that the parameter ``values`` describe (raises ValueError)."""
    s = load_scenario(values["scenario"])
    setup = PlannerSetup.from_scenario(s, horizon=values["horizon"], q=values["q"], r=values["r"],
                                       deflection_deg=values["deflection_deg"],
                                       disturbance_bound=values["disturbance_bound"])
    return s, setup


def _setup_check(values: dict) -> str | None:
    if len(values) < len(PARAMETERS):
        return None  # still declaring
    try:
        planner_setup(values)
    except (ScenarioError, ValueError) as exc:
        return str(exc)
    return None


class PlannerNode(Node):
    def __init__(self):
        super().__init__("planner")
        self.params = ifc.Parameters(self, extra_check=_setup_check)
        self.params.declare(ifc.scenario_param(read_only=False))
        s = load_scenario(self.get_parameter("scenario").value)
        p = s.planner
        self.params.declare(
            ifc.Param("mode", "nominal", f"planner: {' | '.join(MODES)}", _mode_check),
            ifc.Param("horizon", p.horizon, "prediction horizon N (steps)", _horizon_check, (1, MAX_HORIZON)),
            ifc.Param("q", p.q, "weight on the position error (> 0)", ifc.positive, (1e-9, 1e9)),
            ifc.Param("r", p.r, "weight on the input increments (> 0)", ifc.positive, (1e-9, 1e9)),
            ifc.Param("deflection_deg", p.deflection_deg, "head-on deflection angle (deg, 0 = off)",
                      _deflection_check, (0.0, 90.0)),
            ifc.Param("disturbance_bound", s.disturbance_bound, "per-axis disturbance bound minmax assumes (m/s^2)",
                      _bound_check, (0.0, 1e3)),
        )
        self.add_post_set_parameters_callback(self.on_parameters_set)
        self.planner: MpcPlanner | None = None
        self.scenario = s
        self.rebuild = True  # build the planner at the next control step
        self.u_prev = np.zeros(NU)
        self.last_stamp = -1
        self.running: set[int] | None = None  # stamps /mission/status said RUNNING (None: no status heard)
        self.steps = self.relaxed_steps = self.fallback_steps = 0
        self.reported: tuple[str, str] | None = None
        self.estimates: dict[int, np.ndarray] = {}  # stamp -> [x, y, vx, vy]
        self.enemies: dict[int, list[EnemyObservation]] = {}
        pub = lambda typ, topic: self.create_publisher(typ, topic, ifc.STACK_QOS)  # noqa: E731
        self.pub_cmd = pub(AccelStamped, ifc.COMMAND)
        self.pub_status = pub(PlannerStatus, ifc.PLANNER_STATUS)
        self.pub_path = pub(PathMsg, ifc.PATH)
        self.pub_markers = pub(MarkerArray, ifc.PLANNER_MARKERS)
        self.pub_diag = pub(DiagnosticArray, ifc.DIAGNOSTICS)
        self.create_subscription(Odometry, ifc.ESTIMATE, self.on_estimate, ifc.STACK_QOS)
        self.create_subscription(EnemyArray, ifc.ENEMIES, self.on_enemies, ifc.STACK_QOS)
        self.create_subscription(MissionStatus, ifc.MISSION, self.on_mission, ifc.STACK_QOS)

    def on_parameters_set(self, params) -> None:
        self.rebuild = True
        self.get_logger().info("accepted " + ", ".join(f"{p.name} = {p.value}" for p in params)
                               + ": applied at the next control step")

    # --- inputs ---------------------------------------------------------------------------

    def on_estimate(self, msg: Odometry) -> None:
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        self.estimates[ifc.stamp_ns(msg.header.stamp)] = np.array([p.x, p.y, v.x, v.y])
        self.step()

    def on_enemies(self, msg: EnemyArray) -> None:
        self.enemies[ifc.stamp_ns(msg.header.stamp)] = [
            EnemyObservation(e.id, np.array([e.position.x, e.position.y]), e.range + e.buffer, e.reach_speed)
            for e in msg.enemies]
        self.step()

    def on_mission(self, msg: MissionStatus) -> None:
        self.running = self.running or set()
        if msg.state == MissionStatus.RUNNING:
            self.running.add(ifc.stamp_ns(msg.header.stamp))
            self.step()

    # --- the control step -----------------------------------------------------------------

    def step(self) -> None:
        """Plan for the newest stamp that has an estimate, the platforms (and a RUNNING status); drop older inputs."""
        ready = [t for t in self.estimates if t in self.enemies and t > self.last_stamp
                 and (self.running is None or t in self.running)]
        if not ready:
            return
        stamp = max(ready)
        x = np.concatenate([self.estimates[stamp], self.u_prev])
        enemies = self.enemies[stamp]
        self.estimates = {t: v for t, v in self.estimates.items() if t > stamp}
        self.enemies = {t: v for t, v in self.enemies.items() if t > stamp}
        if self.running is not None:
            self.running = {t for t in self.running if t > stamp}
        self.last_stamp = stamp
        if self.rebuild:
            self.build()
        plan = self.planner.plan(x, enemies)
        self.u_prev = plan.u
        self.publish(stamp, plan)

    def build(self) -> None:
        """Rebuild the planner from the current parameters (keeping the old one if that fails)."""
        self.rebuild = False
        values = self.params.values()
        try:
            self.scenario, setup = planner_setup(values)
            self.planner = make_planner(values["mode"], setup)
        except (ScenarioError, ValueError) as exc:
            if self.planner is None:
                raise
            self.get_logger().error(f"cannot rebuild the planner ({exc}); keeping {self.planner.name}")
            return
        self.get_logger().info(f"planner {values['mode']}: N = {setup.horizon}, q = {setup.q}, r = {setup.r}, "
                               f"deflection {setup.deflection_deg} deg, disturbance bound {setup.disturbance_bound}")

    def publish(self, stamp: int, plan: Plan) -> None:
        h = ifc.header(stamp)
        cmd = AccelStamped(header=h)
        cmd.accel.linear.x, cmd.accel.linear.y = float(plan.u[0]), float(plan.u[1])
        self.pub_cmd.publish(cmd)
        self.relaxed_steps += plan.status == "relaxed"
        self.fallback_steps += plan.status == "fallback"
        mode = self.planner.name
        g = plan.v[:NU] if plan.v.size else np.zeros(NU)
        self.pub_status.publish(PlannerStatus(
            header=h, mode=mode, solver_status=plan.status, solve_time_ms=float(plan.solve_ms), cost=float(plan.cost),
            relaxed=plan.status == "relaxed", infeasible=plan.status in ("relaxed", "fallback"),
            fallback=plan.status == "fallback", step=self.steps, relaxed_steps=self.relaxed_steps,
            fallback_steps=self.fallback_steps, first_input=[float(u) for u in plan.u], slack=float(plan.slack),
            first_decision=[float(v) for v in g]))
        self.steps += 1
        dt = self.planner.setup.dt
        poses = [PoseStamped(header=ifc.header(stamp + ifc.step_ns(i + 1, dt)), pose=_pose(p))
                 for i, p in enumerate(plan.path)]
        self.pub_path.publish(PathMsg(header=h, poses=poses))
        self.pub_markers.publish(MarkerArray(markers=self.markers(stamp, plan)))
        if (mode, plan.status) != self.reported:
            self.reported = (mode, plan.status)
            level = LEVEL.get(plan.status, DiagnosticStatus.ERROR)
            status = DiagnosticStatus(level=level, name="planner", hardware_id="planner",
                                      message=f"{mode}: {plan.status} from step {self.steps - 1}",
                                      values=[KeyValue(key="solve_ms", value=f"{plan.solve_ms:.3f}")])
            self.pub_diag.publish(DiagnosticArray(header=h, status=[status]))

    def markers(self, stamp: int, plan: Plan) -> list[Marker]:
        line = Marker(header=ifc.header(stamp), ns="path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD,
                      points=[Point(x=float(p[0]), y=float(p[1])) for p in plan.path])
        line.pose.orientation.w = 1.0
        line.scale.x = 8.0
        line.color.g = line.color.a = 1.0
        t = self.scenario.target
        target = Marker(header=ifc.header(stamp), ns="target", id=0, type=Marker.CYLINDER, action=Marker.ADD)
        target.pose = _pose(t.position)
        target.scale.x = target.scale.y = 2 * t.radius
        target.scale.z = 1.0
        target.color.b = target.color.a = 1.0
        return [line, target]


def _pose(p):
    from geometry_msgs.msg import Pose

    pose = Pose()
    pose.position = Point(x=float(p[0]), y=float(p[1]))
    pose.orientation.w = 1.0
    return pose


def main() -> None:
    raise SystemExit(ifc.run_node(PlannerNode))


if __name__ == "__main__":
    main()
