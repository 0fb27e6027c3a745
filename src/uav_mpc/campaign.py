"""Monte-Carlo campaign: one scenario, several planners, many noise realisations.

The runs go in parallel on Dask (:mod:`uav_mpc.batch`).

Seeds: with ``first_seed`` s0 and K seeds, the runs of every mode use the noise seeds
s0, s0 + 1, ..., s0 + K - 1 (:func:`campaign_seeds`). Every mode therefore flies the same K
noise realisations (common random numbers, so the modes are compared under identical noise),
and any row of ``campaign.csv`` is reproduced alone by ``uav-mpc simulate SCENARIO --mode M
--seed S``. A run depends only on (scenario, mode, seed, setup overrides), never on the number
of worker processes or the order in which they finish.

Outputs (:func:`write_campaign`): ``campaign.csv``, one row per run with ``CAMPAIGN_COLUMNS``
(rows are appended as runs finish, so an interrupted campaign keeps what it flew, and sorted by
mode and seed at the end), and ``campaign.png``, the distribution of the minimum clearance and
the violation rate per mode.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .assumptions import VIOLATION_TOLERANCE_M
from .batch import AIRCRAFT_KEYS, run_batch, write_rows
from .scenario import Scenario

#: Columns of campaign.csv; the first eight are an interface (README). ``error`` is empty
#: unless the run raised (then the numeric columns are empty and the campaign goes on).
CAMPAIGN_COLUMNS = ("mode", "seed", "reached_target", "min_clearance_m", "violation_steps",
                    "relaxed_steps", "fallback_steps", "solve_ms_median", "time_s", "steps",
                    "end_reason", "error", *AIRCRAFT_KEYS, "uavs",
                    "min_separation_m", "arrival_spread_s")


def campaign_seeds(count: int, first: int = 0) -> list[int]:
    """The noise seeds of a campaign: first, first + 1, ..., first + count - 1 (for every mode)."""
    if count < 1 or first < 0:
        raise ValueError("seeds: expected count >= 1 and first >= 0, "
                         f"got count={count}, first={first}")
    return list(range(first, first + count))


def run_campaign(scenario: Scenario, modes: Iterable[str], seeds: Iterable[int], jobs: int = 1,
                 progress: bool = True, on_row: Callable[[dict], None] | None = None,
                 scheduler: str | None = None, **overrides) -> list[dict]:
    """Fly every (mode, seed) pair.

    Returns the rows (``CAMPAIGN_COLUMNS``) sorted by mode (in the given order) and seed.

    Parameters
    ----------
    scenario : the mission; its ``seed`` is ignored (each run gets its own).
    modes, seeds : planners (nominal | closed_loop | minmax) and noise seeds.
    jobs : Dask worker processes of the embedded cluster (1: in this process); see :mod:`.batch`.
    progress : show a tqdm progress bar on stderr.
    on_row : called with each row as soon as its run finishes (in completion order).
    scheduler : address of an existing Dask scheduler to run on instead.
    overrides : :class:`PlannerSetup` fields for every run (horizon, solver, minmax_method, ...).
    """
    seeds = list(seeds)
    runs = [(scenario, m, s) for m in modes for s in seeds]

    def campaign_row(row: dict) -> dict:
        return {k: row[k] for k in CAMPAIGN_COLUMNS}

    rows = run_batch(runs, jobs, scheduler, progress, f"campaign {scenario.name}",
                     on_row and (lambda row: on_row(campaign_row(row))), overrides)
    return [campaign_row(r) for r in rows]


def read_campaign(path: str | Path) -> list[dict]:
    """campaign.csv back as rows: numbers as int/float, reached_target as bool, blanks as None."""
    rows = []
    with Path(path).open() as fh:
        for r in csv.DictReader(fh):
            row: dict[str, Any] = {k: (None if v == "" else v) for k, v in r.items()}
            row["seed"] = int(row["seed"])
            row["reached_target"] = row["reached_target"] == "True"
            for k in ("violation_steps", "relaxed_steps", "fallback_steps", "steps"):
                row[k] = None if row[k] is None else int(row[k])
            for k in ("min_clearance_m", "solve_ms_median", "time_s", "min_separation_m",
                      "arrival_spread_s"):
                row[k] = None if row.get(k) is None else float(row[k])
            rows.append(row)
    return rows


def mode_summary(rows: list[dict],
                 group: Callable[[dict], str] = lambda r: r["mode"]) -> dict[str, dict]:
    """Per mode (or per ``group`` of a row): the campaign's statistics.

    Runs, failed runs, target reach rate, runs with a violation and their steps, clearance
    statistics (m), relaxed and fallback steps, median solve time (ms).
    """
    out = {}
    for mode in dict.fromkeys(group(r) for r in rows):
        mine = [r for r in rows if group(r) == mode]
        ok = [r for r in mine if not r["error"]]
        clear = np.array([r["min_clearance_m"] for r in ok
                          if r["min_clearance_m"] is not None], float)
        out[mode] = {
            "runs": len(mine),
            "failed_runs": len(mine) - len(ok),
            "reached_target": sum(bool(r["reached_target"]) for r in ok),
            "runs_with_violation": sum(r["violation_steps"] > 0 for r in ok),
            "violation_steps": sum(r["violation_steps"] for r in ok),
            "min_clearance_m": float(clear.min()) if clear.size else None,
            "median_min_clearance_m": float(np.median(clear)) if clear.size else None,
            "relaxed_steps": sum(r["relaxed_steps"] for r in ok),
            "fallback_steps": sum(r["fallback_steps"] for r in ok),
            "solve_ms_median": (float(np.median([r["solve_ms_median"] for r in ok]))
                                if ok else None),
        }
        fleet = [r for r in ok if r.get("uavs")]
        if fleet:  # fleet missions (--fleet N): separation and arrival spread
            sep = [r["min_separation_m"] for r in fleet if r["min_separation_m"] is not None]
            spread = [r["arrival_spread_s"] for r in fleet if r["arrival_spread_s"] is not None]
            out[mode].update(min_separation_m=min(sep, default=None),
                             max_arrival_spread_s=max(spread, default=None))
    return out


def plot_campaign(rows: list[dict], path: Path, title: str,
                  group: Callable[[dict], str] = lambda r: r["mode"]) -> None:
    """Plot the campaign.

    Left: minimum clearance of every run per mode or ``group`` (box and points); right:
    violation rate.
    """
    from .plotting import plt

    summary = mode_summary(rows, group)
    modes = list(summary)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True,
                                 gridspec_kw=dict(width_ratios=[1.6, 1]))
    data = [np.array([r["min_clearance_m"] for r in rows
                      if group(r) == m and r["min_clearance_m"] is not None], float)
            for m in modes]
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(modes) + 1), modes)
    jitter = np.random.default_rng(0)  # fixed: the same rows give the same figure
    for i, d in enumerate(data, start=1):
        ax.plot(i + jitter.uniform(-0.18, 0.18, d.size), d, ".", ms=4, alpha=0.6)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axhline(-VIOLATION_TOLERANCE_M, color="tab:red", lw=0.8, ls="--",
               label=f"violation (-{VIOLATION_TOLERANCE_M} m)")
    ax.set_ylabel("minimum clearance over the mission (m)")
    ax.set_title(f"{title}: clearance per run")
    ax.legend(fontsize=8, loc="upper right")
    rates = [100.0 * s["runs_with_violation"] / max(s["runs"] - s["failed_runs"], 1)
             for s in summary.values()]
    bars = bx.bar(modes, rates, color=["tab:red" if r > 0 else "tab:green" for r in rates])
    for b, s in zip(bars, summary.values()):
        text = (f"{s['runs_with_violation']}/{s['runs'] - s['failed_runs']} runs\n"
                f"{s['violation_steps']} steps\nreached {s['reached_target']}")
        bx.annotate(text, (b.get_x() + b.get_width() / 2, b.get_height()),
                    ha="center", va="bottom", fontsize=8)
    bx.set_ylim(0, max(max(rates, default=0.0) * 1.35, 10.0))
    bx.set_ylabel("runs with a violation (%)")
    bx.set_title("violation rate per mode")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_campaign(rows: list[dict], out: str | Path, title: str,
                   plot: bool = True) -> dict[str, dict]:
    """Write campaign.csv (sorted rows) and campaign.png into ``out``.

    Return :func:`mode_summary` of the rows.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_rows(rows, out / "campaign.csv", CAMPAIGN_COLUMNS)
    if plot:
        plot_campaign(rows, out / "campaign.png", title)
    return mode_summary(rows)
