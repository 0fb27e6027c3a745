"""``uav-mpc campaign SCENARIO [--modes M,..] [--seeds K] [--jobs J] --out DIR``.

A Monte-Carlo campaign.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..batch import CsvAppender
from ..campaign import CAMPAIGN_COLUMNS, campaign_seeds, run_campaign, write_campaign
from ..layouts import abreast
from ..planners import PlannerSetup
from ..planners.minmax import MINMAX_METHODS
from ..planners.qp import QP_SOLVERS
from ..scenario import MODES, load_scenario


def register(sub) -> None:
    """Add the ``campaign`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import add_plant_arguments, mode_list, positive_int, positive_seconds

    p = sub.add_parser("campaign",
                       help="fly many noise seeds per planner in parallel; campaign.csv and "
                            "campaign.png",
                       description="Fly K noise seeds per mode (seeds FIRST..FIRST+K-1, the same "
                                   "for every mode) on Dask (J local worker processes, or "
                                   "--scheduler); write campaign.csv (one row per run) and "
                                   "campaign.png (clearance distribution and violation rate per "
                                   "mode) into --out.")
    p.add_argument("scenario", help="scenario YAML file (format: scenarios/README.md)")
    p.add_argument("--modes", type=mode_list, default=list(MODES),
                   help=f"comma-separated planners (default: {','.join(MODES)})")
    p.add_argument("--seeds", type=positive_int, default=20,
                   help="noise seeds per mode, K (default: 20)")
    p.add_argument("--first-seed", type=int, default=0, help="first noise seed (default: 0)")
    add_engine_arguments(p)
    p.add_argument("--horizon", type=positive_int,
                   help="prediction horizon N (default: the scenario's)")
    p.add_argument("--solver", choices=QP_SOLVERS,
                   help="QP solver of nominal/closed_loop (default: daqp)")
    p.add_argument("--minmax-method", choices=MINMAX_METHODS,
                   help=f"how minmax solves its problem (default: {PlannerSetup.minmax_method})")
    p.add_argument("--time-budget", type=positive_seconds, metavar="S",
                   help="time budget of one planning step (s): minmax returns its best valid "
                        "bound before it runs out (status deadline); default: "
                        "planner.time_budget, else half of dt")
    add_plant_arguments(p)
    add_fleet_argument(p)
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--no-plot", action="store_true", help="skip campaign.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc campaign`` with the parsed ``args``; return the exit status."""
    from ..cli import plant_of

    scenario = plant_of(load_scenario(args.scenario), args)
    if args.fleet:
        scenario = abreast(scenario, args.fleet)
    seeds = campaign_seeds(args.seeds, args.first_seed)
    given = dict(horizon=args.horizon, solver=args.solver, minmax_method=args.minmax_method,
                 time_budget=args.time_budget)
    overrides = {k: v for k, v in given.items() if v is not None}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # rows as they finish; rewritten sorted below
    partial = CsvAppender(out / "campaign.csv", CAMPAIGN_COLUMNS)
    try:
        rows = run_campaign(scenario, args.modes, seeds, args.jobs, progress=not args.quiet,
                            on_row=partial, scheduler=args.scheduler, **overrides)
    finally:
        partial.close()
    summary = write_campaign(rows, out, scenario.name, plot=not args.no_plot)
    print_summary(summary)
    print(f"wrote {out}/campaign.csv" + ("" if args.no_plot else ", campaign.png"))
    failed = [f"{r['mode']} seed {r['seed']}: {r['error']}" for r in rows if r["error"]]
    for line in failed:
        print(f"run failed: {line}")
    return 1 if failed else 0


def add_fleet_argument(p: argparse.ArgumentParser) -> None:
    """``--fleet N``: every mission flown by N UAVs abreast (:func:`uav_mpc.layouts.abreast`)."""
    from ..cli import positive_int

    p.add_argument("--fleet", type=positive_int, metavar="N",
                   help="fly every mission with N UAVs abreast, 150 m apart, one target, "
                        "separation_m 60, arrival together within 15 s (docs/fleet.md)")


def add_engine_arguments(p: argparse.ArgumentParser) -> None:
    """--jobs and --scheduler: where the runs go (uav_mpc.batch)."""
    from ..cli import positive_int

    p.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                   help="Dask worker processes of the embedded local cluster, one thread each; "
                        "1: in this process (default: the number of CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on the existing Dask cluster at ADDRESS (tcp://host:8786) instead")


def print_summary(summary: dict[str, dict], label: str = "mode", width: int = 12) -> None:
    """One line per mode (or group) of :func:`uav_mpc.campaign.mode_summary`."""
    print(f"{label:<{width}} {'runs':>5} {'reached':>8} {'violating':>9} {'viol.steps':>10} "
          f"{'min clr m':>10} {'median clr m':>12} {'relaxed':>8} {'fallback':>8} {'solve ms':>9}")
    for mode, s in summary.items():
        print(f"{mode:<{width}} {s['runs']:>5} {s['reached_target']:>8} "
              f"{s['runs_with_violation']:>9} {s['violation_steps']:>10} "
              f"{_num(s['min_clearance_m']):>10} {_num(s['median_min_clearance_m']):>12} "
              f"{s['relaxed_steps']:>8} {s['fallback_steps']:>8} "
              f"{_num(s['solve_ms_median'], 3):>9}"
              + (f"  min sep m {_num(s['min_separation_m'])}, max spread s "
                 f"{_num(s['max_arrival_spread_s'])}" if "min_separation_m" in s else ""))


def _num(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"
