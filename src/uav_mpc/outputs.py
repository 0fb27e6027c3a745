"""The files of a mission, written from its :class:`~uav_mpc.mission.MissionLog`.

- ``trajectory.csv``: one row per sample step, true plant state at ``t`` and the acceleration
  applied from ``t`` (``TRAJECTORY_COLUMNS``, the fields of ``TrajectoryRow``);
- ``enemies.csv``: one row per step per platform, true position and true range (``ENEMY_COLUMNS``);
- ``summary.json``: the keys of :func:`uav_mpc.mission.summarise`;
- ``mission.png``: track with ranges and target, clearance over time, inputs.

A fleet mission (:func:`write_fleet_outputs`) writes ``<id>/trajectory.csv`` per UAV, one
``enemies.csv``, ``summary.json`` (:func:`uav_mpc.fleet.summarise_fleet`) and ``mission.png``
with every track.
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
    return _write(out, {"trajectory.csv": log.trajectory}, log.enemies, summarise(log),
                  plot and (lambda path: _plotting().plot_mission(log, path, scenario)))


def write_fleet_outputs(log, out: str | Path, scenario=None, plot: bool = True) -> dict:
    """Write a fleet's ``<id>/trajectory.csv``, enemies.csv, summary.json and mission.png.

    ``log`` is a :class:`uav_mpc.fleet.FleetLog`; returns the summary (summary.json).
    """
    from .fleet import summarise_fleet

    tracks = {f"{uav_id}/trajectory.csv": m.trajectory for uav_id, m in log.uavs.items()}
    return _write(out, tracks, log.enemies, summarise_fleet(log),
                  plot and (lambda path: _plotting().plot_fleet(log, path, scenario)))


def _plotting():
    """The plotting module, imported only when a plot is drawn (matplotlib is slow to load)."""
    from . import plotting

    return plotting


def _write(out: str | Path, tracks: dict[str, list[dict]], enemies: list[dict], summary: dict,
           plot) -> dict:
    """The files of a mission: each track's CSV, enemies.csv, summary.json, mission.png (plot)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, rows in tracks.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        _write_csv(out / name, TRAJECTORY_COLUMNS, rows)
    _write_csv(out / "enemies.csv", ENEMY_COLUMNS, enemies)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if plot:
        plot(out / "mission.png")
    return summary
