"""Headless mission simulation: plant, defences, estimator and planner in one loop.

Each sample step k (t = k dt):
  1. record the true state at t; stop if the UAV is within ``target.radius`` of the target;
  2. the planner plans from the Kalman estimate (never the true state) against the platforms'
     current positions (the planner predicts them over its horizon: planners/enemy_motion.py);
  3. the plant flies the command plus the clipped Gaussian disturbance for dt; the platforms
     move; the estimator predicts with the applied increment and fuses a noisy position fix.
The run ends at the target or when t reaches ``max_time``; ``end_reason`` is then
``no_safe_path`` if some step's hard problem had no solution (the planner flew the least-exposed
plan instead of pushing through, issue 9), else ``max_time``.
"""

from __future__ import annotations

import numpy as np

from .enemies import DefenceSystem
from .estimator import StateEstimator
from .mission import FINAL_STATUS, MissionLog
from .model import NU, NX
from .planners import EnemyObservation, MpcPlanner, PlannerSetup, make_planner
from .plant import UnicyclePlant
from .scenario import Scenario

NO_SAFE_PATH = "no_safe_path"


class NoiseSource:
    """Process disturbance (m/s^2, clipped to +/- bound unless bound = 0) and measurement noise (m).

    Two independent streams spawned from ``seed`` so that changing one noise level leaves the
    other realisation unchanged.
    """

    def __init__(self, scenario: Scenario, seed: int):
        self.noise = scenario.noise
        proc, meas = np.random.SeedSequence(seed).spawn(2)
        self._proc, self._meas = np.random.default_rng(proc), np.random.default_rng(meas)

    def disturbance(self) -> np.ndarray:
        w = self._proc.standard_normal(NU) * self.noise.process_std
        b = self.noise.process_bound
        return np.clip(w, -b, b) if b > 0 else w

    def measurement(self) -> np.ndarray:
        return self._meas.standard_normal(2) * self.noise.measurement_std


def initial_state(scenario: Scenario) -> np.ndarray:
    """The extended state (6,) at t = 0: position, velocity, zero previous input."""
    return np.concatenate([scenario.uav.position, scenario.uav.velocity, np.zeros(NX - 4)])


def initial_heading(scenario: Scenario) -> float:
    """Heading (rad) of a UAV that starts at rest: towards the target."""
    d = scenario.target.position - scenario.uav.position
    return float(np.arctan2(d[1], d[0]))


def observe(defences: DefenceSystem) -> list[EnemyObservation]:
    """What the planner is told about the platforms: id, position, planning radius, reach speed,
    pursuit gain and top speed."""
    return [EnemyObservation(p.id, p.position.copy(), p.planning_radius, p.reach_speed, p.config.pursuit_gain,
                             p.config.speed_max) for p in defences.platforms]


def enemy_rows(t: float, defences: DefenceSystem) -> list[dict]:
    return [dict(t=t, id=p.id, x=float(p.position[0]), y=float(p.position[1]), range=p.range,
                 buffer=p.config.buffer, vx=float(p.velocity[0]), vy=float(p.velocity[1]), active=int(p.active))
            for p in defences.platforms]


def simulate(scenario: Scenario, mode: str | None = None, horizon: int | None = None, seed: int | None = None,
             planner: MpcPlanner | None = None, **setup_overrides) -> MissionLog:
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
    if planner is None:
        planner = make_planner(mode, PlannerSetup.from_scenario(scenario, horizon=horizon, **setup_overrides))
    mode = planner.name
    dt = scenario.planner.dt
    plant = UnicyclePlant(scenario.uav.position, scenario.uav.velocity, initial_heading(scenario))
    defences = DefenceSystem(scenario.enemies, scenario.defence_layers, scenario.target.position)
    x0 = initial_state(scenario)
    estimator = StateEstimator(dt, x0, scenario.noise.process_std, scenario.noise.measurement_std)
    noise = NoiseSource(scenario, seed)
    log = MissionLog(scenario.name, mode, seed, dt)
    steps = int(np.floor(scenario.max_time / dt + 1e-9))
    unsafe = False  # some step had no plan that kept out
    for k in range(steps + 1):
        t = round(k * dt, 9)
        p = plant.position
        log.enemies.extend(enemy_rows(t, defences))
        if np.linalg.norm(p - scenario.target.position) <= scenario.target.radius:
            log.reached_target, log.end_reason = True, "reached_target"
            log.trajectory.append(_row(t, plant, np.zeros(2), np.zeros(2), estimator, mode, FINAL_STATUS, 0.0, np.nan, 0.0,
                                       np.zeros(2)))
            break
        if k == steps:
            log.end_reason = NO_SAFE_PATH if unsafe else "max_time"
            log.trajectory.append(_row(t, plant, np.zeros(2), np.zeros(2), estimator, mode, FINAL_STATUS, 0.0, np.nan, 0.0,
                                       np.zeros(2)))
            break
        plan = planner.plan(estimator.x, observe(defences), covariance=estimator.P)
        unsafe = unsafe or plan.status == "relaxed"
        w = noise.disturbance() * (scenario.noise.process_std > 0)
        log.trajectory.append(_row(t, plant, plan.u, w, estimator, mode, plan.status, plan.solve_ms, plan.cost,
                                   plan.slack, plan.v[:NU] if plan.v.size else np.zeros(2)))
        defences.step(p, dt)
        plant.step(plan.u + w, dt)
        estimator.predict(plan.du)
        estimator.update(plant.position + noise.measurement(), t + dt)
    log.time_s = log.trajectory[-1]["t"]
    return log


def _row(t, plant, u, w, estimator, mode, status, solve_ms, cost, slack, g) -> dict:
    xh = estimator.x
    v = plant.velocity
    return dict(t=t, x=float(plant.s[0]), y=float(plant.s[1]), vx=float(v[0]), vy=float(v[1]),
                ux=float(u[0]), uy=float(u[1]), mode=mode, status=status, solve_ms=float(solve_ms),
                heading=float(plant.s[2]), speed=float(plant.s[3]), wx=float(w[0]), wy=float(w[1]),
                est_x=float(xh[0]), est_y=float(xh[1]), est_vx=float(xh[2]), est_vy=float(xh[3]),
                cost=float(cost), slack=float(slack), g_x=float(g[0]), g_y=float(g[1]))
