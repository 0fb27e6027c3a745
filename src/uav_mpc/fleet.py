"""A fleet on one mission, headless: every UAV's plant, estimator and planner, one defence system.

Each sample step k (t = k dt), as :mod:`uav_mpc.simulation` does for one UAV:

  1. record every UAV's true state at t; a UAV within its target's radius has arrived and
     leaves the mission (its record ends there, the others no longer keep separation from it);
  2. the fleet agrees its arrival time T* from the plans of step k - 1 (:mod:`.planners.pacing`;
     ``arrival: together``), and every flying UAV plans from its own estimate against the
     platforms and the other UAVs' plans of step k - 1 (:mod:`.planners.rows.separation`): the
     planners plan at the same time, as the ROS planners do, and none sees a plan of step k;
  3. the platforms move (each pursuer after its nearest UAV, a layer woken by the first UAV
     inside it), every plant flies its command plus its own disturbance, every estimator fuses
     its own position fix.

Each UAV's part of step 2 is its :class:`.fleet_pilot.FleetPilot` (the same call a ROS planner
of a fleet makes). UAV i flies the noise of seed + i. The mission ends when every UAV has
arrived, or at ``max_time``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from .clock import REACHED_TARGET, MissionClock
from .collector import long_lived_frozen
from .enemies import DefenceSystem
from .estimator import StateEstimator
from .fleet_pilot import FleetPilot
from .initial import initial_heading, initial_state
from .mission import MissionLog, TrajectoryRow, summarise
from .noise import NoiseSource
from .planners import PlannerSetup, make_planner
from .plant import make_plant
from .scenario import Scenario
from .simulation import enemy_rows, observe, state_fields, step_row
from .threads import blas_threads
from .verdict import end_reason, unsafe_step


@dataclass
class FleetLog:
    """The records of a fleet mission: one :class:`MissionLog` per UAV (by id), the platforms."""

    scenario: str
    mode: str
    seed: int
    dt: float
    separation_m: float
    arrival: str
    uavs: dict[str, MissionLog] = field(default_factory=dict)
    enemies: list[dict] = field(default_factory=list)
    agreed_arrival_s: float | None = None  # the last T* the fleet agreed (s), None: not paced


@dataclass
class FleetMember:
    """One UAV of a fleet mission: its own scenario, pilot (planner), plant, estimator."""

    scenario: Scenario
    pilot: FleetPilot
    index: int  # its rank in ``uavs``: the priority

    def __post_init__(self):
        s = self.scenario
        self.id = s.uav.id
        self.planner = self.pilot.planner
        self.clock = MissionClock.of(s)
        self.plant = make_plant(s, initial_heading(s))
        self.estimator = StateEstimator(self.clock.dt, initial_state(s), s.noise.process_std,
                                        s.noise.measurement_std)
        self.flying = True
        self.unsafe = False


def fleet_members(scenario: Scenario, mode: str, horizon: int | None = None,
                  **setup_overrides) -> list[FleetMember]:
    """The UAVs of ``scenario``, each with its planner and pilot (:mod:`.fleet_pilot`)."""
    members = []
    for i in range(len(scenario.members)):
        s = scenario.member(i)
        planner = make_planner(mode, PlannerSetup.from_scenario(s, horizon=horizon,
                                                                 **setup_overrides))
        members.append(FleetMember(s, FleetPilot(scenario, i, planner), i))
    return members


def simulate_fleet(scenario: Scenario, mode: str | None = None, horizon: int | None = None,
                   seed: int | None = None, **setup_overrides) -> FleetLog:
    """Fly a fleet mission headless and return its log.

    Parameters
    ----------
    scenario : a mission with ``uavs:`` and ``fleet:`` (:attr:`Scenario.is_fleet`).
    mode, horizon, seed : override the scenario's planner mode, horizon N and seed.
    setup_overrides : further :class:`PlannerSetup` fields (solver, route, ...).
    """
    f = scenario.fleet
    if f is None:
        raise ValueError(f"{scenario.path}: not a fleet scenario (uavs: and fleet: expected)")
    if scenario.plant.model != "unicycle":
        raise ValueError(f"{scenario.path}: plant.model: a fleet flies the unicycle plant, "
                         f"got {scenario.plant.model!r}")
    mode = mode or scenario.planner.mode
    seed = scenario.seed if seed is None else seed
    members = fleet_members(scenario, mode, horizon, **setup_overrides)
    mode = members[0].planner.name
    dt = members[0].clock.dt
    steps = max(m.clock.steps for m in members)
    defences = DefenceSystem(scenario.enemies, scenario.defence_layers, scenario.target.position)
    noises = [NoiseSource(m.scenario, seed + m.index) for m in members]
    log = FleetLog(scenario.name, mode, seed, dt, f.separation_m, f.arrival)
    budget_ms = 1e3 * members[0].planner.setup.budget_s
    for m in members:
        log.uavs[m.id] = MissionLog(scenario.name, mode, seed + m.index, dt,
                                    time_budget_ms=budget_ms, enemies=log.enemies)
    with blas_threads(members[0].planner.setup.blas_threads), long_lived_frozen():
        for k in range(steps + 1):
            t = members[0].clock.time(k)
            log.enemies.extend(enemy_rows(t, defences))
            for m in members:
                if m.flying:
                    _check_end(m, k, t, log.uavs[m.id], mode)
            flying = [m for m in members if m.flying]
            if not flying:
                break
            seen = observe(defences)
            plans = []
            told = [m.pilot.latest for m in flying]  # the plans of step k - 1
            for m in flying:  # every planner sees the plans of step k - 1 only
                x = m.estimator.x.copy()
                plan = m.pilot.plan(t, x, seen, m.estimator.P, told)
                m.planner.prepare()
                plans.append((m, x, plan))
            if f.arrival == "together":
                log.agreed_arrival_s = flying[0].pilot.agreed
            positions = np.array([m.plant.position for m in flying])
            defences.step(positions, dt)
            for (m, x, plan), noise in zip(plans, [noises[m.index] for m in flying]):
                _fly(m, t, x, plan, noise, log.uavs[m.id], mode)
    for m in members:
        mlog = log.uavs[m.id]
        mlog.time_s = mlog.trajectory[-1]["t"]
    return log


def _check_end(m: FleetMember, k: int, t: float, log: MissionLog, mode: str) -> None:
    """Close UAV m's record at step k if it arrived or its time is up."""
    end = m.clock.end(k, m.plant.position)
    if not end:
        return
    end = end_reason(end, m.unsafe)
    log.reached_target, log.end_reason = end == REACHED_TARGET, end
    state = state_fields(t, m.plant, m.estimator)
    log.trajectory.append(TrajectoryRow(**state, mode=mode).as_dict())
    m.flying = False


def _fly(m: FleetMember, t: float, x: np.ndarray, plan, noise: NoiseSource, log: MissionLog,
         mode: str) -> None:
    """Record UAV m's step, fly its command for dt, fuse its fix."""
    dt = m.clock.dt
    m.unsafe = m.unsafe or unsafe_step(plan)
    w = m.clock.gate(noise.disturbance())
    log.trajectory.append(step_row(t, m.plant, m.estimator, mode, plan, w))
    m.plant.step(plan.u + w, dt)
    m.estimator.predict(plan.du)
    m.estimator.update(m.plant.position + noise.measurement(), t + dt)


def pair_distances(log: FleetLog) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    """Each pair's true distance at the samples both UAVs are recorded at: times (T,) s, (T,) m."""
    tracks = {i: {round(r["t"], 9): (r["x"], r["y"]) for r in mlog.trajectory}
              for i, mlog in log.uavs.items()}
    out = {}
    for a, b in itertools.combinations(tracks, 2):
        t = np.array(sorted(tracks[a].keys() & tracks[b].keys()), float)
        pa = np.array([tracks[a][s] for s in t], float).reshape(-1, 2)
        pb = np.array([tracks[b][s] for s in t], float).reshape(-1, 2)
        out[(a, b)] = t, np.hypot(*(pa - pb).T)
    return out


def summarise_fleet(log: FleetLog) -> dict:
    """The summary of a fleet mission (summary.json).

    ``uavs``: one :func:`~uav_mpc.mission.summarise` per UAV with its ``id`` first;
    ``min_separation_m``: the least true distance of two UAVs at a sample both fly (None for one
    UAV); ``arrival_spread_s``: latest minus earliest arrival of the UAVs that reached their
    target (None if none did); ``all_reached``: every UAV reached its target.
    """
    uavs = [{"id": i, **summarise(mlog)} for i, mlog in log.uavs.items()]
    pairs = {k: float(d.min()) if d.size else float("inf")
             for k, (_, d) in pair_distances(log).items()}
    arrivals = [u["time_s"] for u in uavs if u["reached_target"]]
    closest = min(pairs.values(), default=None)
    return {
        "scenario": log.scenario,
        "mode": log.mode,
        "seed": log.seed,
        "uavs": uavs,
        "min_separation_m": None if closest is None or not np.isfinite(closest) else closest,
        "arrival_spread_s": round(max(arrivals) - min(arrivals), 6) if arrivals else None,
        "all_reached": all(u["reached_target"] for u in uavs),
        "separation_m": log.separation_m,
        "separation_violations": sum(d < log.separation_m for d in pairs.values()),
        "arrival": log.arrival,
        "agreed_arrival_s": log.agreed_arrival_s,
        "min_clearance_m": min((u["min_clearance_m"] for u in uavs
                                if u["min_clearance_m"] is not None), default=None),
        "violation_steps": sum(u["violation_steps"] for u in uavs),
    }
