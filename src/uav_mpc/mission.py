"""A flown mission as data: per-step rows, the summary, and the files users rely on.

Both the headless simulator and the ROS launcher (from its recording) produce a
:class:`MissionLog` and write it with :func:`write_outputs`:

- ``trajectory.csv``: one row per sample step, true plant state at ``t`` and the acceleration
  applied from ``t`` (``TRAJECTORY_COLUMNS``);
- ``enemies.csv``: one row per step per platform, true position and true range (``ENEMY_COLUMNS``);
- ``summary.json``: the keys of :func:`summarise`;
- ``mission.png``: track with ranges and target, clearance over time, inputs.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .assumptions import VIOLATION_TOLERANCE_M

TRAJECTORY_COLUMNS = ("t", "x", "y", "vx", "vy", "ux", "uy", "mode", "status", "solve_ms",
                      "heading", "speed", "wx", "wy", "est_x", "est_y", "est_vx", "est_vy", "cost",
                      "slack", "g_x", "g_y")
FINAL_STATUS = "done"  # status of the last row: the state at the end, no command planned
ENEMY_COLUMNS = ("t", "id", "x", "y", "range", "buffer", "vx", "vy", "active")


@dataclass
class MissionLog:
    """Rows of a mission. ``trajectory`` and ``enemies`` hold dicts keyed by the column names."""

    scenario: str
    mode: str
    seed: int
    dt: float
    trajectory: list[dict] = field(default_factory=list)
    enemies: list[dict] = field(default_factory=list)
    reached_target: bool = False
    time_s: float = 0.0
    end_reason: str = ""
    notes: list[str] = field(default_factory=list)
    time_budget_ms: float | None = None  # the planner's budget per step, if known (late_steps)

    def enemy_ids(self) -> list[str]:
        return list(dict.fromkeys(r["id"] for r in self.enemies))

    def clearances(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (T,) and clearance (T, nE) = distance to each platform minus its true range (m)."""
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


def summarise(log: MissionLog) -> dict:
    """The summary of a mission (summary.json).

    ``min_clearance_m`` is the minimum over steps and platforms of distance minus true range;
    ``violation_steps`` counts steps deeper than VIOLATION_TOLERANCE_M inside any range;
    ``infeasible_steps`` counts steps whose hard problem had no solution (relaxed + fallback);
    ``deadline_steps`` those where minmax returned its best valid bound at the time budget;
    ``late_steps`` those whose step took longer than the budget (None if the budget is unknown).
    """
    _, c = log.clearances()
    per_step = c.min(axis=1) if c.size else np.full(len(log.trajectory), np.inf)
    status = [r["status"] for r in log.trajectory]
    ms = np.array([r["solve_ms"] for r in log.trajectory if r["status"] != FINAL_STATUS], float)
    relaxed, fallback = status.count("relaxed"), status.count("fallback")
    return {
        "scenario": log.scenario,
        "mode": log.mode,
        "seed": log.seed,
        "reached_target": bool(log.reached_target),
        "time_s": round(float(log.time_s), 6),
        "steps": len(log.trajectory),
        "min_clearance_m": float(per_step.min()) if per_step.size and np.isfinite(per_step.min()) else None,
        "violation_steps": int(np.count_nonzero(per_step < -VIOLATION_TOLERANCE_M)),
        "infeasible_steps": relaxed + fallback,
        "relaxed_steps": relaxed,
        "fallback_steps": fallback,
        "deadline_steps": status.count("deadline"),
        "late_steps": (int(np.count_nonzero(ms > log.time_budget_ms)) if log.time_budget_ms is not None
                       else None),
        "solve_ms": {
            "median": float(np.median(ms)) if ms.size else None,
            "p95": float(np.percentile(ms, 95)) if ms.size else None,
            "max": float(ms.max()) if ms.size else None,
        },
        "end_reason": log.end_reason,
        "violation_tolerance_m": VIOLATION_TOLERANCE_M,
    }


def _write_csv(path: Path, columns: tuple[str, ...], rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.9g}" if isinstance(v, float) else v) for k, v in r.items()})


def read_csv(path: Path) -> list[dict]:
    """Read a trajectory/enemies CSV back, numbers as floats."""
    out = []
    with Path(path).open() as fh:
        for r in csv.DictReader(fh):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v)
                except (TypeError, ValueError):
                    row[k] = v
            out.append(row)
    return out


def write_outputs(log: MissionLog, out: str | Path, scenario=None, plot: bool = True) -> dict:
    """Write trajectory.csv, enemies.csv, summary.json and (optionally) mission.png into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _write_csv(out / "trajectory.csv", TRAJECTORY_COLUMNS, log.trajectory)
    _write_csv(out / "enemies.csv", ENEMY_COLUMNS, log.enemies)
    summary = summarise(log)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if plot:
        from .plotting import plot_mission
        plot_mission(log, out / "mission.png", scenario)
    return summary
