"""``uav-mpc bench``: step-time benchmark.

``uav-mpc bench [--source S] [--platforms 7,20,..] [--modes M,..] [--horizons 1,2,..] [--quick]
[--json FILE] [--plot FILE]``.
"""

from __future__ import annotations

import argparse
import sys

from ..bench import (
    HORIZONS,
    MODES,
    PLANT_CASES,
    PLATFORMS,
    SOURCES,
    STATES_PER_LAYOUT,
    StateSet,
    layout_state_sets,
    mission_real_time,
    pad_platforms,
    plant_costs,
    plant_report,
    plot,
    record_states,
    report,
    run_bench,
    write_json,
)
from ..layouts import LAYOUT_KINDS
from ..scenario import load_scenario
from ..scenarios import scenario_file

#: ``--quick``: what the defaults shrink to (a bench in seconds, for tests and a first look).
QUICK = dict(horizons=[2, 5], states=4, layouts=2, states_per_layout=3, platforms=[7, 20])

DEFAULT_SCENARIO = scenario_file()


def register(sub) -> None:
    """Add the ``bench`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import positive_int

    def modes(text: str) -> list[str]:
        names = [m.strip() for m in text.split(",") if m.strip()]
        bad = [m for m in names if m not in MODES]
        if not names or bad:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list of {', '.join(MODES)}, got {text!r}")
        return list(dict.fromkeys(names))

    def horizons(text: str) -> list[int]:
        try:
            values = [positive_int(v.strip()) for v in text.split(",") if v.strip()]
        except argparse.ArgumentTypeError:
            values = []
        if not values:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list of positive integers, got {text!r}")
        return sorted(set(values))

    p = sub.add_parser("bench",
                       help="time every planner against the thesis's formulation and cvxpy "
                            "baselines",
                       description="Replay states recorded from a thesis mission and from random "
                                   "layouts, padded with decoy platforms up to each platform "
                                   "count, to every mode at every horizon; print step times "
                                   "(median, p95, p99, max), setup times, feasibility, growth "
                                   "exponents, speed ratios to the baselines and minmax's bound "
                                   "over the exact SDP's.")
    p.add_argument("--modes", type=modes, default=list(MODES),
                   help=f"comma-separated (default: {','.join(MODES)})")
    p.add_argument("--horizons", type=horizons,
                   help=f"comma-separated horizons N (default: {','.join(map(str, HORIZONS))})")
    p.add_argument("--source", choices=(*SOURCES, "both"), default="both",
                   help="where the states come from: a thesis flight, random layouts, or both "
                        "(default)")
    p.add_argument("--platforms", type=horizons,
                   help=f"platforms per state, the source's own padded with decoys (default: "
                        f"{','.join(map(str, PLATFORMS))}; the references and baselines run at "
                        "the first only)")
    p.add_argument("--json", help="write the results as JSON to this file")
    p.add_argument("--plot", help="write the figure (Figs 7.6/7.7, random layouts, platforms) "
                                  "to this PNG file")
    p.add_argument("--scenario", default=str(DEFAULT_SCENARIO),
                   help="mission the thesis states come from (default: scenarios/thesis-7.1.yaml)")
    p.add_argument("--states", type=positive_int,
                   help="thesis states replayed per run (default: 75)")
    p.add_argument("--layouts", type=positive_int,
                   help="random layouts flown for states (default: 10)")
    p.add_argument("--states-per-layout", type=positive_int,
                   help=f"states per layout (default: {STATES_PER_LAYOUT})")
    p.add_argument("--layout-seed", type=int, default=0, help="seed of the layouts (default: 0)")
    p.add_argument("--layout-kind", choices=LAYOUT_KINDS, default="mixed",
                   help="layout kind (default: mixed)")
    p.add_argument("--quick", action="store_true",
                   help="small defaults: horizons 2,5, 4 thesis states, 2 layouts of 3 states, "
                        "platforms 7,20")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc bench`` with the parsed ``args``; the exit status."""
    defaults = dict(horizons=list(HORIZONS), states=75, layouts=10,
                    states_per_layout=STATES_PER_LAYOUT, platforms=list(PLATFORMS))
    defaults.update(QUICK if args.quick else {})
    for key, value in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    sources = SOURCES if args.source == "both" else (args.source,)
    scenario = load_scenario(args.scenario)
    flights: dict[str, list[StateSet]] = {}
    titles = {}
    if "thesis" in sources:
        print(f"recording {args.states} states from a {scenario.name} flight ...", flush=True)
        flights["thesis"] = [StateSet(scenario, record_states(scenario, args.states))]
        pl = scenario.planner
        titles["thesis"] = (f"uav-mpc bench: {len(flights['thesis'][0].states)} states from a "
                            f"{scenario.name} flight ({pl.mode}, N={pl.horizon}, dt={pl.dt} s)")
    if "layouts" in sources:
        print(f"recording {args.states_per_layout} states from each of {args.layouts} random "
              f"layouts ({args.layout_kind}, seed {args.layout_seed}) flown in minmax ...",
              flush=True)
        flights["layouts"] = layout_state_sets(args.layouts, args.layout_seed, args.layout_kind,
                                               args.states_per_layout)
        n = sum(len(g.states) for g in flights["layouts"])
        titles["layouts"] = (f"uav-mpc bench: {n} states from {args.layouts} random layouts "
                             f"({args.layout_kind}, seed {args.layout_seed}; "
                             "dt and limits their own)")
    blocks = {(src, P): pad_platforms(sets, P)
              for src, sets in flights.items() for P in args.platforms}
    bench = run_bench(blocks, args.modes, args.horizons,
                      progress=lambda line: print(line, flush=True))
    print()
    print(report(bench, titles))
    plants = plant_costs(scenario, cases=PLANT_CASES[:2] if args.quick else PLANT_CASES)
    ours = next((r for (src, _), runs in bench.items() if src == "thesis"
                 for (m, N), r in runs.items()
                 if m == scenario.planner.mode and N == scenario.planner.horizon), None)
    print(plant_report(plants, None if ours is None else ours.median_ms))
    mission = mission_real_time(scenario)
    print(f"a {mission['scenario']} mission ({mission['mode']}) on {mission['plant']}, headless: "
          f"{mission['mission_s']:g} s in {mission['wall_s']:.2f} s of wall time "
          f"({mission['real_time_factor']:.0f}x real time), {mission['cpu_s']:.2f} s of CPU "
          f"({mission['cpu_real_time_factor']:.0f}x real time on one core); per sample step "
          f"{mission['planner_ms_per_step']:.2f} ms planning, {mission['rest_ms_per_step']:.2f} "
          "ms the rest (plant, route preparation, estimator, log)")
    if args.json:
        write_json(bench, args.json, dict(
            plants=plants, jsbsim_mission=mission,
            scenario=scenario.name,
            states=len(flights["thesis"][0].states) if "thesis" in flights else None,
            layouts=args.layouts if "layouts" in flights else None, layout_seed=args.layout_seed,
            layout_kind=args.layout_kind, platforms=args.platforms, sources=list(flights)))
        print(f"wrote {args.json}")
    if args.plot:
        plot(bench, args.plot)
        print(f"wrote {args.plot}")
    sys.stdout.flush()
    return 0
