"""``uav-mpc bench [--modes M,..] [--horizons 1,2,..] [--json FILE] [--plot FILE]``: step-time benchmark."""

from __future__ import annotations

import argparse
import sys

from ..bench import HORIZONS, MODES, plot, record_states, report, run_bench, write_json
from ..scenario import load_scenario
from ..scenarios import scenario_file

DEFAULT_SCENARIO = scenario_file()


def register(sub) -> None:
    """Add the ``bench`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import positive_int

    def modes(text: str) -> list[str]:
        names = [m.strip() for m in text.split(",") if m.strip()]
        bad = [m for m in names if m not in MODES]
        if not names or bad:
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(MODES)}, got {text!r}")
        return list(dict.fromkeys(names))

    def horizons(text: str) -> list[int]:
        try:
            values = [positive_int(v.strip()) for v in text.split(",") if v.strip()]
        except argparse.ArgumentTypeError:
            values = []
        if not values:
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of positive integers, got {text!r}")
        return sorted(set(values))

    p = sub.add_parser("bench", help="time every planner against the thesis's formulation and cvxpy baselines",
                       description="Replay states recorded from a thesis mission to every mode at every horizon; "
                                   "print step times (median, p95), setup times, feasibility, growth exponents, "
                                   "speed ratios to the baselines and minmax's bound over the exact SDP's.")
    p.add_argument("--modes", type=modes, default=list(MODES), help=f"comma-separated (default: {','.join(MODES)})")
    p.add_argument("--horizons", type=horizons, default=list(HORIZONS),
                   help=f"comma-separated horizons N (default: {','.join(map(str, HORIZONS))})")
    p.add_argument("--json", help="write the results as JSON to this file")
    p.add_argument("--plot", help="write the time-vs-horizon figure (Figs 7.6/7.7) to this PNG file")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO), help="mission the states come from "
                   "(default: scenarios/thesis-7.1.yaml)")
    p.add_argument("--states", type=positive_int, default=75, help="states replayed per run (default: 75)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc bench`` with the parsed ``args``; the exit status."""
    scenario = load_scenario(args.scenario)
    print(f"recording {args.states} states from a {scenario.name} flight ...", flush=True)
    states = record_states(scenario, args.states)
    runs = run_bench(scenario, args.modes, args.horizons, states, progress=lambda line: print(line, flush=True))
    print()
    print(report(runs, scenario, len(states)))
    if args.json:
        write_json(runs, args.json, scenario, len(states))
        print(f"wrote {args.json}")
    if args.plot:
        plot(runs, args.plot)
        print(f"wrote {args.plot}")
    sys.stdout.flush()
    return 0
