"""``uav-mpc simulate SCENARIO.yaml [--mode M] [--horizon N] [--seed S] --out DIR``.

One headless mission; a fleet scenario (``uavs:``) writes DIR/<id>/trajectory.csv per UAV.
"""

from __future__ import annotations

import json

from ..fleet import simulate_fleet
from ..outputs import write_fleet_outputs, write_outputs
from ..planners.qp import QP_SOLVERS
from ..rules import (
    CONSTRAINT_CONSTRUCTIONS,
    INFEASIBLE_POLICIES,
    PLANNER_KEYS,
    ROUTES,
)
from ..scenario import load_scenario, with_planner
from ..simulation import simulate


def register(sub) -> None:
    """Add the ``simulate`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import (
        add_plant_arguments,
        add_terminal_argument,
        mode_name,
        positive_int,
        positive_seconds,
    )

    p = sub.add_parser("simulate", help="fly one mission headless and write its files",
                       description="Fly one mission headless; write trajectory.csv, enemies.csv, "
                                   "summary.json and mission.png into --out.")
    p.add_argument("scenario", help="scenario YAML file (format: scenarios/README.md)")
    p.add_argument("--mode", type=mode_name, help="planner (default: the scenario's planner.mode)")
    p.add_argument("--horizon", type=positive_int,
                   help="prediction horizon N (default: the scenario's)")
    p.add_argument("--seed", type=int, help="noise seed (default: the scenario's)")
    p.add_argument("--solver", choices=QP_SOLVERS, default="daqp",
                   help="QP solver of nominal/closed_loop")
    p.add_argument("--time-budget", type=positive_seconds, metavar="S",
                   help="time budget of one planning step (s): minmax returns its best valid "
                        "bound before it runs out (status deadline); default: "
                        "planner.time_budget, else half of dt")
    p.add_argument("--on-infeasible", choices=INFEASIBLE_POLICIES,
                   help="when no plan keeps out of the ranges: keep_out flies the least-exposed "
                        "plan (may end with end_reason no_safe_path), push_through relaxes "
                        "towards the target as the thesis does (default: the scenario's "
                        f"planner.on_infeasible, else {PLANNER_KEYS['on_infeasible'].default})")
    p.add_argument("--constraints", choices=CONSTRAINT_CONSTRUCTIONS,
                   help="enemy half-planes: along_plan (predicted pursuers, per-step tangents) "
                        "or thesis (5.14-5.16) (default: the scenario's planner.constraints, "
                        f"else {PLANNER_KEYS['constraints'].default})")
    p.add_argument("--route", choices=ROUTES,
                   help="goal of the MPC: graph (a route around the platforms, fleeing pursuers "
                        "that close in) or none (the target, as the thesis) (default: the "
                        f"scenario's planner.route, else {PLANNER_KEYS['route'].default})")
    add_plant_arguments(p)
    add_terminal_argument(p)
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--no-plot", action="store_true", help="skip mission.png")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc simulate`` with the parsed ``args``; the exit status."""
    from ..cli import plant_of

    scenario = with_planner(plant_of(load_scenario(args.scenario), args), terminal=args.terminal)
    overrides = dict(mode=args.mode, horizon=args.horizon, seed=args.seed, solver=args.solver,
                     time_budget=args.time_budget, on_infeasible=args.on_infeasible,
                     constraints=args.constraints, route=args.route)
    if scenario.is_fleet:
        fleet = simulate_fleet(scenario, **overrides)
        summary = write_fleet_outputs(fleet, args.out, scenario, plot=not args.no_plot)
        shown = ("scenario", "mode", "seed", "all_reached", "min_separation_m",
                 "arrival_spread_s", "min_clearance_m", "violation_steps")
        print(json.dumps({k: summary[k] for k in shown}))
        print(f"wrote {args.out}/<id>/trajectory.csv for {', '.join(fleet.uavs)}, enemies.csv, "
              "summary.json" + ("" if args.no_plot else ", mission.png"))
        return 0
    log = simulate(scenario, **overrides)
    summary = write_outputs(log, args.out, scenario, plot=not args.no_plot)
    keys = ("scenario", "mode", "seed", "reached_target", "time_s", "min_clearance_m",
            "violation_steps", "infeasible_steps", "deadline_steps", "late_steps", "end_reason",
            "plant", "tracking_error_p99_mps2")
    print(json.dumps({k: summary[k] for k in keys}))
    print(f"wrote {args.out}/trajectory.csv, enemies.csv, summary.json"
          + ("" if args.no_plot else ", mission.png"))
    return 0
