"""A flown mission as data: one typed row per sample step, the platforms' rows, the summary.

Both the headless simulator and the ROS launcher (from its recording) build
:class:`TrajectoryRow` rows into a :class:`MissionLog`; :mod:`uav_mpc.outputs` writes it as
the files users rely on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from .assumptions import VIOLATION_TOLERANCE_M

FINAL_STATUS = "done"  # status of the last row: the state at the end, no command planned
ENEMY_COLUMNS = ("t", "id", "x", "y", "range", "buffer", "vx", "vy", "active")


@dataclass(frozen=True, kw_only=True)
class TrajectoryRow:
    """One sample step of a mission; its fields are the columns of ``trajectory.csv``, in order.

    The true state at ``t``, the acceleration applied from ``t`` with its disturbance, the
    planner's report for the step and the estimate at ``t``. The command fields default to the
    last row's: no command (status ``done``, zero input, no cost).
    """

    t: float  # s, mission time t_k
    x: float  # m, true position
    y: float
    vx: float  # m/s, true velocity
    vy: float
    ux: float = 0.0  # m/s^2, command applied from t
    uy: float = 0.0
    mode: str  # planner mode
    status: str = FINAL_STATUS  # the planner's solver status for the step
    solve_ms: float = 0.0  # ms, planner step time
    heading: float  # rad, ENU from +x
    speed: float  # m/s, signed forward speed
    wx: float = 0.0  # m/s^2, disturbance flown with the command
    wy: float = 0.0
    est_x: float  # m, Kalman estimate of the position (nan: none)
    est_y: float
    est_vx: float  # m/s, Kalman estimate of the velocity
    est_vy: float
    cost: float = math.nan  # the planner's cost
    slack: float = 0.0  # the planner's constraint slack
    g_x: float = 0.0  # m/s^2, first decision of the plan (its v_0)
    g_y: float = 0.0
    roll_deg: float = 0.0  # deg, bank (> 0 right wing down); the unicycle's: atan(-a_n / g)
    airspeed_mps: float = math.nan  # m/s, true airspeed
    altitude_m: float = math.nan  # m above sea level
    terminal: str = ""  # the terminal constraint (planners/rows/terminal.py): met | dropped | ""
    terminal_x: float = math.nan  # m, the terminal set's centre when it was due (nan: not due)
    terminal_y: float = math.nan

    def as_dict(self) -> dict:
        """The row keyed by column name (what :attr:`MissionLog.trajectory` holds)."""
        return {name: getattr(self, name) for name in TRAJECTORY_COLUMNS}


#: Columns of trajectory.csv: the fields of TrajectoryRow.
TRAJECTORY_COLUMNS = tuple(f.name for f in fields(TrajectoryRow))


@dataclass
class MissionLog:
    """Rows of a mission. ``trajectory`` and ``enemies`` hold dicts keyed by the column names.

    ``trajectory`` rows are :meth:`TrajectoryRow.as_dict`; ``enemies`` rows have ENEMY_COLUMNS.
    """

    scenario: str
    mode: str
    seed: int
    dt: float
    trajectory: list[dict] = field(default_factory=list)
    enemies: list[dict] = field(default_factory=list)
    reached_target: bool = False
    time_s: float = 0.0
    end_reason: str = ""
    rejected_commands: dict[str, int] = field(default_factory=dict)  # by reason (ROS stack)
    foreign_messages: dict[str, int] = field(default_factory=dict)  # by topic (ROS stack)
    time_budget_ms: float | None = None  # the planner's budget per step, if known (late_steps)
    target: tuple[float, float] | None = None  # m, the scenario's target (terminal_target_moves)
    #: The planner's terminal setting (none | ellipsoid) when its steps report on it: headless.
    #: The ROS stack's PlannerStatus does not carry it, so None there: no terminal keys.
    terminal: str | None = None
    #: Keys a runner adds to the summary (the ROS launcher: its timing, uav_mpc_bringup).
    stack: dict = field(default_factory=dict)
    plant: str = "unicycle"  # the true aircraft: unicycle, or jsbsim:<aircraft>
    disturbance_bound: float = 0.0  # m/s^2, the per-axis box half-width the planner used

    def enemy_ids(self) -> list[str]:
        """Platform ids in order of first appearance."""
        return list(dict.fromkeys(r["id"] for r in self.enemies))

    def clearances(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (T,) and clearance (T, nE): distance to each platform minus its range (m)."""
        t = np.array([r["t"] for r in self.trajectory], float)
        ids = self.enemy_ids()
        if not ids or not len(t):
            return t, np.zeros((len(t), 0))
        pos = {round(r["t"], 9): (r["x"], r["y"]) for r in self.trajectory}
        c = np.full((len(t), len(ids)), np.inf)
        index = {round(tt, 9): i for i, tt in enumerate(t)}
        col = {e: j for j, e in enumerate(ids)}
        for r in self.enemies:
            key = round(r["t"], 9)
            if key in index:
                ux, uy = pos[key]
                c[index[key], col[r["id"]]] = np.hypot(ux - r["x"], uy - r["y"]) - r["range"]
        return t, c


def tracking_errors(log: MissionLog) -> np.ndarray:
    """Per-step tracking error |w_k|_inf (K,) m/s^2, w_k = (v_{k+1} - v_k) / dt - u_k.

    What the plant did beyond the command of each step flown (consecutive rows one dt apart,
    true ground velocities): the disturbance the robust planner's box must cover.
    """
    rows = log.trajectory
    out = []
    for a, b in zip(rows, rows[1:]):
        if a["status"] == FINAL_STATUS or abs(b["t"] - a["t"] - log.dt) > 1e-6:
            continue
        out.append(max(abs((b["vx"] - a["vx"]) / log.dt - a["ux"]),
                       abs((b["vy"] - a["vy"]) / log.dt - a["uy"])))
    return np.array(out, float)


def terminal_summary(log: MissionLog) -> dict:
    """The terminal constraint's keys of summary.json (docs/terminal-set.md).

    ``terminal_steps``: steps whose plan ended in the terminal set; ``terminal_dropped_steps``:
    steps at which it was due but no plan met it (flown without); ``terminal_first_met_s``: the
    first step that met it (None: never); ``terminal_target_moves``: each change of the set's
    centre, ``{"t", "x", "y", "distance_m", "restored"}`` (distance_m from the real target,
    restored: back at it), the first due step's centre counting when it is not the target.
    None of these keys when the log does not know (``log.terminal`` None: the ROS stack's).
    """
    if log.terminal is None:
        return {}
    rows = [r for r in log.trajectory if r.get("terminal")]
    met = [r["t"] for r in rows if r["terminal"] == "met"]
    moves: list[dict] = []
    last = log.target
    for r in rows:
        centre = (r["terminal_x"], r["terminal_y"])
        if centre != last:
            distance = (math.nan if log.target is None else
                        math.hypot(centre[0] - log.target[0], centre[1] - log.target[1]))
            moves.append({"t": r["t"], "x": centre[0], "y": centre[1], "distance_m": distance,
                          "restored": distance == 0.0})
        last = centre
    return {"terminal": log.terminal, "terminal_steps": len(met),
            "terminal_dropped_steps": sum(r["terminal"] == "dropped" for r in rows),
            "terminal_first_met_s": met[0] if met else None,
            "terminal_target_moves": moves}


def summarise(log: MissionLog) -> dict:
    """The summary of a mission (summary.json).

    ``min_clearance_m`` is the minimum over steps and platforms of distance minus true range;
    ``violation_steps`` counts steps deeper than VIOLATION_TOLERANCE_M inside any range;
    ``infeasible_steps`` counts steps whose hard problem had no solution (relaxed + fallback);
    ``escape_steps`` those where the safety filter flew its escape (planners/safety.py);
    ``deadline_steps`` those where minmax returned its best valid bound at the time budget;
    ``late_steps`` those whose step took longer than the budget (None if the budget is unknown).
    ``plant`` names the true aircraft, ``disturbance_bound_mps2`` the box half-width the planner
    used, ``tracking_error_p99_mps2`` and ``tracking_error_max_mps2`` the 99th percentile and
    the largest per-step tracking error (:func:`tracking_errors`).
    ``rejected_commands`` counts the commands the simulator refused (``rejected_command_reasons``
    by reason), ``foreign_messages`` the messages on stack topics from outside the stack, by
    topic: both are zero for a headless mission.
    """
    _, c = log.clearances()
    per_step = c.min(axis=1) if c.size else np.full(len(log.trajectory), np.inf)
    status = [r["status"] for r in log.trajectory]
    ms = np.array([r["solve_ms"] for r in log.trajectory if r["status"] != FINAL_STATUS], float)
    relaxed, fallback = status.count("relaxed"), status.count("fallback")
    w = tracking_errors(log)
    return {
        "scenario": log.scenario,
        "mode": log.mode,
        "seed": log.seed,
        "reached_target": bool(log.reached_target),
        "time_s": round(float(log.time_s), 6),
        "steps": len(log.trajectory),
        "min_clearance_m": float(per_step.min())
        if per_step.size and np.isfinite(per_step.min())
        else None,
        "violation_steps": int(np.count_nonzero(per_step < -VIOLATION_TOLERANCE_M)),
        "infeasible_steps": relaxed + fallback,
        "relaxed_steps": relaxed,
        "fallback_steps": fallback,
        "deadline_steps": status.count("deadline"),
        "escape_steps": status.count("escape"),
        "late_steps": (None if log.time_budget_ms is None
                       else int(np.count_nonzero(ms > log.time_budget_ms))),
        "solve_ms": {
            "median": float(np.median(ms)) if ms.size else None,
            "p95": float(np.percentile(ms, 95)) if ms.size else None,
            "p99": float(np.percentile(ms, 99)) if ms.size else None,
            "max": float(ms.max()) if ms.size else None,
        },
        "end_reason": log.end_reason,
        **terminal_summary(log),
        "violation_tolerance_m": VIOLATION_TOLERANCE_M,
        "rejected_commands": sum(log.rejected_commands.values()),
        "rejected_command_reasons": dict(log.rejected_commands),
        "foreign_messages": dict(log.foreign_messages),
        "plant": log.plant,
        "disturbance_bound_mps2": float(log.disturbance_bound),
        "tracking_error_p99_mps2": float(np.percentile(w, 99)) if w.size else None,
        "tracking_error_max_mps2": float(w.max()) if w.size else None,
        **log.stack,
    }
