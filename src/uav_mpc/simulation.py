"""Headless mission simulation: plant, defences, estimator and planner in one loop.

Each sample step k (t = k dt):
  1. record the true state at t; stop if the UAV is within ``target.radius`` of the target;
  2. the planner plans from the Kalman estimate (never the true state) against the platforms'
     current positions (the planner predicts them over its horizon: planners/enemy_motion.py);
  3. the plant flies the command plus the clipped Gaussian disturbance for dt (the unicycle;
     a JSBSim aircraft flies the command alone, its autopilot's tracking error, the wind and the
     turbulence are its disturbance); the platforms move; the estimator predicts with the
     applied increment and fuses a noisy position fix.

The run ends at the target or when t reaches ``max_time``; :func:`.verdict.end_reason` then
reports ``no_safe_path`` instead of ``max_time`` if some step had no safe plan
(:func:`.verdict.unsafe_step`: relaxed, the safety filter's escape, or a route that fled).
"""

from __future__ import annotations

import numpy as np

from .clock import REACHED_TARGET, MissionClock
from .collector import long_lived_frozen
from .enemies import DefenceSystem
from .estimator import StateEstimator
from .flight_envelope import flown_scenario
from .initial import initial_state
from .mission import MissionLog, TrajectoryRow
from .model import NU
from .noise import NoiseSource
from .planners import EnemyObservation, MpcPlanner, Plan, PlannerSetup, make_planner
from .plant import Plant, mission_plant
from .scenario import Scenario
from .threads import blas_threads
from .verdict import NO_SAFE_PATH, end_reason, unsafe_step  # noqa: F401  (NO_SAFE_PATH: re-exported)


def observe(defences: DefenceSystem) -> list[EnemyObservation]:
    """What the planner is told about the platforms.

    Id, position, planning radius, reach speed, pursuit gain and top speed.
    """
    return [EnemyObservation(p.id, p.position.copy(), p.planning_radius, p.reach_speed,
                             p.config.pursuit_gain, p.config.speed_max)
            for p in defences.platforms]


def observed_at_start(scenario: Scenario) -> list[EnemyObservation]:
    """What the planner is told about the platforms at t = 0, where the scenario places them."""
    return observe(
        DefenceSystem(scenario.enemies, scenario.defence_layers, scenario.target.position))


def enemy_rows(t: float, defences: DefenceSystem) -> list[dict]:
    """The platforms' rows of enemies.csv at time t (s)."""
    return [dict(t=t, id=p.id, x=float(p.position[0]), y=float(p.position[1]), range=p.range,
                 buffer=p.config.buffer, vx=float(p.velocity[0]), vy=float(p.velocity[1]),
                 active=int(p.active))
            for p in defences.platforms]


def true_enemy_rows(scenario: Scenario, trajectory: list[dict]) -> list[dict]:
    """The platforms' true states along a flown ``trajectory`` (rows with t, x, y).

    Recomputed from the scenario: what the enemy node and :func:`simulate` produce, whatever
    anyone published.

    The platforms seen at step k moved with the UAV positions of steps 0..k-1 (Sec. 4.2-4.3).
    """
    defences = DefenceSystem(scenario.enemies, scenario.defence_layers, scenario.target.position)
    dt = scenario.planner.dt
    rows, prev = [], None
    for r in trajectory:
        if prev is not None:
            gap = r["t"] - prev["t"]
            defences.step(np.array([prev["x"], prev["y"]]), dt if abs(gap - dt) < 1e-6 else gap)
        rows.extend(enemy_rows(r["t"], defences))
        prev = r
    return rows


def simulate(scenario: Scenario, mode: str | None = None, horizon: int | None = None,
             seed: int | None = None, planner: MpcPlanner | None = None,
             **setup_overrides) -> MissionLog:
    """Fly one mission headless and return its log.

    Parameters
    ----------
    scenario : the mission.
    mode, horizon, seed : override the scenario's planner mode, horizon N and seed.
    planner : a ready planner to use instead of building one (its mode wins).
    setup_overrides : further :class:`PlannerSetup` fields (solver, propagation, ...).
    """
    mode = mode or scenario.planner.mode
    seed = scenario.seed if seed is None else seed
    scenario = flown_scenario(scenario)  # with the JSBSim plant: fitted to the aircraft
    if planner is None:
        planner = make_planner(
            mode, PlannerSetup.from_scenario(scenario, horizon=horizon, **setup_overrides))
    mode = planner.name
    clock = MissionClock.of(scenario)
    dt = clock.dt
    plant = mission_plant(scenario, seed)
    drawn = scenario.plant.model == "unicycle"  # an aircraft's disturbance is its own
    defences = DefenceSystem(scenario.enemies, scenario.defence_layers, scenario.target.position)
    x0 = initial_state(scenario)
    estimator = StateEstimator(dt, x0, scenario.noise.process_std, scenario.noise.measurement_std)
    noise = NoiseSource(scenario, seed)
    setup = getattr(planner, "setup", None)  # a wrapper (bench's recorder) may not say
    budget_ms = None if setup is None else 1e3 * setup.budget_s
    log = MissionLog(scenario.name, mode, seed, dt, time_budget_ms=budget_ms,
                     plant=plant_name(scenario),
                     disturbance_bound=0.0 if setup is None else setup.disturbance_bound,
                     terminal=None if setup is None else setup.terminal,
                     target=(float(scenario.target.position[0]),
                             float(scenario.target.position[1])))
    unsafe = False  # some step had no plan that kept out
    # The planner's BLAS limit held over the mission (each step then finds it set, threads.py),
    # and what exists before it out of the collector's reach (collector.long_lived_frozen).
    with blas_threads(None if setup is None else setup.blas_threads), long_lived_frozen():
        for k in range(clock.steps + 1):
            t = clock.time(k)
            p = plant.position
            log.enemies.extend(enemy_rows(t, defences))
            end = clock.end(k, p)
            if end:
                end = end_reason(end, unsafe)
                log.reached_target, log.end_reason = end == REACHED_TARGET, end
                log.trajectory.append(TrajectoryRow(
                    **state_fields(t, plant, estimator), mode=mode).as_dict())
                break
            plan = planner.plan(estimator.x, observe(defences), covariance=estimator.P)
            planner.prepare()  # the next step's preparation, once the command is out (route.py)
            unsafe = unsafe or unsafe_step(plan)
            w = clock.gate(noise.disturbance()) if drawn else np.zeros(NU)
            log.trajectory.append(step_row(t, plant, estimator, mode, plan, w))
            defences.step(p, dt)
            plant.step(plan.u + w, dt)
            estimator.predict(plan.du)
            estimator.update(plant.position + noise.measurement(), t + dt)
    log.time_s = log.trajectory[-1]["t"]
    return log


def plant_name(scenario: Scenario) -> str:
    """The true aircraft as summary.json names it: ``unicycle`` or ``jsbsim:<aircraft>``."""
    p = scenario.plant
    return "unicycle" if p.model == "unicycle" else f"{p.model}:{p.aircraft}"


def _terminal(plan) -> dict:
    """The terminal fields of a TrajectoryRow: the constraint's state and the set's centre."""
    centre = getattr(plan, "terminal_centre", None)
    if centre is None:
        return {}
    return dict(terminal=plan.terminal, terminal_x=float(centre[0]), terminal_y=float(centre[1]))


def step_row(t: float, plant: Plant, estimator: StateEstimator, mode: str, plan: Plan,
             w: np.ndarray) -> dict:
    """The trajectory row of step t: the state, the plan's command and report, disturbance w."""
    g = plan.v[:NU] if plan.v.size else np.zeros(2)
    return TrajectoryRow(
        **state_fields(t, plant, estimator), mode=mode, ux=float(plan.u[0]), uy=float(plan.u[1]),
        wx=float(w[0]), wy=float(w[1]), status=plan.status, solve_ms=float(plan.solve_ms),
        cost=float(plan.cost), slack=float(plan.slack), g_x=float(g[0]), g_y=float(g[1]),
        **_terminal(plan),
    ).as_dict()


def state_fields(t: float, plant: Plant, estimator: StateEstimator) -> dict:
    """The state fields of a TrajectoryRow: true state and estimate at t."""
    xh = estimator.x
    p, v = plant.position, plant.velocity
    return dict(t=t, x=float(p[0]), y=float(p[1]), vx=float(v[0]), vy=float(v[1]),
                heading=float(plant.heading), speed=float(plant.speed), est_x=float(xh[0]),
                est_y=float(xh[1]), est_vx=float(xh[2]), est_vy=float(xh[3]),
                roll_deg=float(plant.roll_deg), airspeed_mps=float(plant.airspeed_mps),
                altitude_m=float(plant.altitude_m))
