"""Stress runs: every planner on random solvable layouts nobody tuned it for.

``run_stress`` flies each layout of :mod:`uav_mpc.layouts` with each mode on its own noise seed
(the layout's ``seed``, so every mode meets the same noise), through the batch engine of
:mod:`uav_mpc.batch`. ``write_stress`` writes into DIR:

- ``stress.csv``: one row per (layout, mode) with ``STRESS_COLUMNS``, sorted by layout and mode;
- ``stress.png``: clearance per run and violation rate per kind and mode;
- ``layouts/<layout>.yaml`` (written first, by the command): every layout as a scenario file,
  so that ``uav-mpc simulate DIR/layouts/<layout>.yaml --mode M --seed SEED --out OUT``
  re-flies a row.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from .batch import AIRCRAFT_KEYS, TERMINAL_KEYS, run_batch, write_rows
from .campaign import mode_summary, plot_campaign
from .flight_envelope import aircraft_layout
from .layouts import abreast, draw_layouts, layout_kind
from .scenario import Scenario, with_planner

#: Columns of stress.csv; the first nine are an interface (README), more may follow.
STRESS_COLUMNS = ("layout", "mode", "reached_target", "min_clearance_m", "violation_steps",
                  "relaxed_steps", "fallback_steps", "end_reason", "solve_ms_p99",
                  "kind", "seed", "time_s", "steps", "solve_ms_median", "platforms", "pursuers",
                  "dt", "horizon", "process_std", "measurement_std", "error", "deadline_steps",
                  "late_steps", "escape_steps", *AIRCRAFT_KEYS, *TERMINAL_KEYS, "uavs",
                  "min_separation_m", "arrival_spread_s")


def stress_layouts(
    count: int, seed: int, kind: str, max_time: float | None = None,
    budget_fraction: float | None = None, terminal: str | None = None,
    fleet: int | None = None,
) -> list[Scenario]:
    """:func:`~uav_mpc.layouts.draw_layouts`, optionally cut, time-budgeted, flown by a fleet.

    Every mission is cut at ``max_time`` s if given and, with ``budget_fraction``, gets a
    planning time budget of that fraction of its dt; ``terminal`` sets planner.terminal. With
    ``fleet`` N it is flown by N UAVs abreast (:func:`~uav_mpc.layouts.abreast`).
    """
    layouts = draw_layouts(count, seed, kind)
    if fleet:
        layouts = [abreast(s, fleet) for s in layouts]
    if max_time:
        layouts = [replace(s, max_time=max_time) for s in layouts]
    if budget_fraction:
        layouts = [
            replace(s, planner=replace(s.planner, time_budget=budget_fraction * s.planner.dt))
            for s in layouts
        ]
    return [with_planner(s, terminal=terminal) for s in layouts]


def aircraft_layouts(layouts: Sequence[Scenario], aircraft: str,
                     wind: tuple[float, float] | None = None, turbulence: str = "none",
                     wind_max: float | None = None, seed: int = 0) -> list[Scenario]:
    """The layouts fitted to the JSBSim ``aircraft`` (:func:`.flight_envelope.aircraft_layout`).

    The wind is ``wind`` (speed m/s, from deg) for every layout, or, with ``wind_max``, drawn
    per layout from ``seed``: speed uniform in [0, wind_max], from a uniform direction.
    """
    rng = np.random.default_rng([seed, 22])
    out = []
    for s in layouts:
        w = wind or (0.0, 0.0)
        if wind_max is not None:
            w = (round(float(rng.uniform(0.0, wind_max)), 2), round(float(rng.uniform(0, 360)), 1))
        out.append(aircraft_layout(s, aircraft, w, turbulence))
    return out


def stress_row(layout: Scenario, row: dict) -> dict:
    """A batch row of ``layout`` with the layout's columns of stress.csv."""
    return {
        **row,
        "layout": layout.name,
        "kind": layout_kind(layout),
        "platforms": len(layout.enemies),
        "pursuers": sum(e.speed_max > 0 for e in layout.enemies),
        "dt": layout.planner.dt,
        "horizon": layout.planner.horizon,
        "process_std": layout.noise.process_std,
        "measurement_std": layout.noise.measurement_std,
    }


def run_stress(
    layouts: Sequence[Scenario],
    modes: Iterable[str],
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    on_row: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Fly every layout with every mode on the layout's seed; rows sorted by layout, then mode."""
    by_name = {s.name: s for s in layouts}
    if len(by_name) != len(layouts):
        raise ValueError("layouts: expected unique names (they name the scenario files)")
    modes = list(modes)
    runs = [(s, m, s.seed) for s in layouts for m in modes]
    rows = run_batch(
        runs,
        jobs,
        scheduler,
        progress,
        f"stress {len(layouts)} layouts",
        on_row and (lambda row: on_row(stress_row(by_name[row["scenario"]], row))),
    )
    return [stress_row(s, r) for (s, _, _), r in zip(runs, rows)]


def group(row: dict) -> str:
    """Rows are summarised and plotted per kind and mode."""
    return f"{row['kind']}\n{row['mode']}"


def write_stress(
    rows: list[dict], out: str | Path, title: str, plot: bool = True
) -> dict[str, dict]:
    """Write stress.csv (sorted rows) and stress.png into ``out``.

    Returns the summary per kind and mode (:func:`~uav_mpc.campaign.mode_summary`). The
    layouts are written before the runs, with :func:`~uav_mpc.layouts.write_layouts`, into
    ``out/layouts``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_rows(rows, out / "stress.csv", STRESS_COLUMNS)
    if plot:
        plot_campaign(rows, out / "stress.png", title, group)
    return mode_summary(rows, group)
