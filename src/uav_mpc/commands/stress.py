"""``uav-mpc stress --layouts K --seed S --modes M[,M] --jobs J --out DIR``: random layouts."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..batch import CsvAppender
from ..layouts import LAYOUT_KINDS, write_layouts
from ..scenario import DEFAULT_AIRCRAFT, MODES
from ..stress import STRESS_COLUMNS, aircraft_layouts, run_stress, stress_layouts, write_stress
from .campaign import add_engine_arguments, add_fleet_argument, print_summary


def register(sub) -> None:
    """Add the ``stress`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import (
        add_plant_arguments,
        add_terminal_argument,
        mode_list,
        positive_float,
        positive_int,
        positive_seconds,
    )

    def seed(text: str) -> int:
        if not text.isdigit():
            raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
        return int(text)

    p = sub.add_parser(
        "stress",
        help="fly every planner on random solvable layouts; stress.csv and stress.png",
        description="Draw K random solvable layouts (uav_mpc.layouts: corridors between the "
        "ranges, pursuers, noise, dt and N varied) from seed S, save each as "
        "DIR/layouts/<layout>.yaml, fly each with every mode on the layout's noise "
        "seed on Dask, and write DIR/stress.csv (one row per layout and mode) and "
        "DIR/stress.png. Any row re-flies with `uav-mpc simulate "
        "DIR/layouts/<layout>.yaml --mode M --seed SEED --out OUT`. With --plant jsbsim "
        "the layouts are fitted to the aircraft (start at its cruise airspeed, pursuers at "
        "half the drawn speeds; docs/aircraft.md).",
    )
    p.add_argument("--layouts", type=positive_int, required=True, help="number of layouts, K")
    p.add_argument(
        "--seed", type=seed, default=0, help="seed of the layout generator (default: 0)"
    )
    p.add_argument(
        "--kind",
        choices=LAYOUT_KINDS,
        default="mixed",
        help="moderate (corridors >= 250 m, pursuers <= 25 m/s), dense (>= 120 m, <= 35 m/s), "
        "field (40-100 platforms, >= 150 m, <= 25 m/s, across 12-16 km), ringed (the target "
        "ringed at every bearing by 4-6 static and 3-6 mobile platforms, >= 120 m, <= 45 m/s), "
        "or mixed: each layout moderate or dense (default: mixed)",
    )
    p.add_argument(
        "--modes",
        type=mode_list,
        default=list(MODES),
        help=f"comma-separated planners (default: {','.join(MODES)})",
    )
    add_engine_arguments(p)
    p.add_argument(
        "--max-time",
        type=positive_seconds,
        help="end every mission after this many seconds (default: the layouts' 300 s)",
    )
    p.add_argument(
        "--time-budget-fraction",
        type=positive_seconds,
        metavar="F",
        help="planning time budget of each step as a fraction of the layout's dt (e.g. 0.1; "
        "default: planner.time_budget, else half of dt); "
        "stress.csv counts deadline_steps, late_steps",
    )
    add_plant_arguments(p)
    p.add_argument("--wind-max", type=positive_float, metavar="SPEED",
                   help="with --plant jsbsim: a random wind per layout, 0..SPEED m/s from any "
                        "direction (drawn from --seed), instead of --wind")
    add_terminal_argument(p, "layouts'")
    add_fleet_argument(p)
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--no-plot", action="store_true", help="skip stress.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc stress`` with the parsed ``args``; return the exit status."""
    from ..cli import plant_of

    layouts = stress_layouts(args.layouts, args.seed, args.kind, args.max_time,
                             args.time_budget_fraction, args.terminal, args.fleet)
    if args.plant == "jsbsim":  # fitted to the aircraft: its speeds, pursuers slower than it
        layouts = aircraft_layouts(layouts, args.aircraft or DEFAULT_AIRCRAFT, args.wind,
                                   args.turbulence or "none", args.wind_max, args.seed)
    elif args.wind_max is not None:
        raise ValueError("--wind-max: expected with --plant jsbsim")
    else:
        layouts = [plant_of(s, args) for s in layouts]
    out = Path(args.out)
    write_layouts(layouts, out / "layouts")
    partial = CsvAppender(
        out / "stress.csv", STRESS_COLUMNS
    )  # rows as they finish; rewritten sorted below
    try:
        rows = run_stress(
            layouts, args.modes, args.jobs, args.scheduler, progress=not args.quiet, on_row=partial
        )
    finally:
        partial.close()
    summary = write_stress(
        rows,
        out,
        f"stress: {args.layouts} {args.kind} layouts, seed {args.seed}",
        plot=not args.no_plot,
    )
    print_summary({k.replace("\n", " "): v for k, v in summary.items()}, "kind mode", 20)
    print(
        f"wrote {out}/stress.csv"
        + ("" if args.no_plot else ", stress.png")
        + f", {len(layouts)} layouts in "
        f"{out}/layouts"
    )
    failed = [f"{r['layout']} {r['mode']}: {r['error']}" for r in rows if r["error"]]
    for line in failed:
        print(f"run failed: {line}")
    return 1 if failed else 0
