"""The files of a mission, written from its :class:`~uav_mpc.mission.MissionLog`.

- ``trajectory.csv``: one row per sample step, true plant state at ``t`` and the acceleration
  applied from ``t`` (``TRAJECTORY_COLUMNS``, the fields of ``TrajectoryRow``);
- ``enemies.csv``: one row per step per platform, true position and true range (``ENEMY_COLUMNS``);
- ``summary.json``: the keys of :func:`uav_mpc.mission.summarise`;
- ``mission.png``: track with ranges and target, clearance over time, inputs.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from .mission import ENEMY_COLUMNS, TRAJECTORY_COLUMNS, MissionLog, summarise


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
            row: dict[str, float | str] = {}
            for k, v in r.items():
                try:
                    row[k] = float(v)
                except (TypeError, ValueError):
                    row[k] = v
            out.append(row)
    return out


def write_outputs(log: MissionLog, out: str | Path, scenario=None, plot: bool = True) -> dict:
    """Write trajectory.csv, enemies.csv, summary.json and (optionally) mission.png into ``out``.

    Returns the summary (the content of summary.json).
    """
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
