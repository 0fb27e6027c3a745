"""Flights with and without the terminal constraint, and what it costs per planning step.

Flies the thesis's files and K layouts of one kind of `uav_mpc.layouts` (seed S) in every mode
at horizon N (each file's own N replaced), once with ``planner.terminal: none`` and once with
``ellipsoid``; prints, per pair, whether each reached the target, its time, range entries and
least clearance, and the steps that met or dropped the terminal constraint; then each mode's
planning-step CPU time (thread clock: it holds on a shared machine) over every step and over
the steps at which the constraint was due:

    .venv/bin/python tools/terminal_cost.py --layouts 10 --seed 24 --kind moderate -N 20
"""

import argparse
import time
from pathlib import Path

import numpy as np

from uav_mpc.layouts import LAYOUT_KINDS, draw_layouts
from uav_mpc.mission import summarise
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.rules import MODES
from uav_mpc.scenario import load_scenario, with_planner
from uav_mpc.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]


def fly(scenario, mode: str, horizon: int | None, cpu: list[float], due: list[float]) -> dict:
    """Fly ``scenario`` in ``mode``; append each step's CPU ms to ``cpu`` (and ``due``)."""
    planner = make_planner(mode, PlannerSetup.from_scenario(scenario, horizon=horizon))
    inner = planner.plan

    def timed(*a, **k):
        c0 = time.thread_time()
        plan = inner(*a, **k)
        ms = 1e3 * (time.thread_time() - c0)
        cpu.append(ms)
        if plan.terminal:
            due.append(ms)
        return plan

    planner.plan = timed
    return summarise(simulate(scenario, planner=planner))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=LAYOUT_KINDS, default="moderate")
    parser.add_argument("--layouts", type=int, default=10, help="layouts flown")
    parser.add_argument("--seed", type=int, default=24, help="seed of the layout generator")
    parser.add_argument("--modes", default=",".join(MODES))
    parser.add_argument("-N", "--horizon", type=int, default=20, help="0: each file's own")
    args = parser.parse_args()
    horizon = args.horizon or None
    missions = [load_scenario(p) for p in sorted((ROOT / "scenarios").glob("thesis-*.yaml"))]
    missions += draw_layouts(args.layouts, args.seed, args.kind)
    times = {(m, t): ([], []) for m in args.modes.split(",") for t in ("none", "ellipsoid")}
    worse = 0
    print("mission mode: reached time entered clearance | with ellipsoid: reached time entered "
          "clearance met dropped moves")
    for s in missions:
        for mode in args.modes.split(","):
            a = fly(with_planner(s, terminal="none"), mode, horizon, *times[mode, "none"])
            b = fly(with_planner(s, terminal="ellipsoid"), mode, horizon,
                    *times[mode, "ellipsoid"])
            worse += (a["reached_target"] and not b["reached_target"]) or (
                b["violation_steps"] > a["violation_steps"])
            print(f"{s.name} {mode}: {a['reached_target']} {a['time_s']:.1f} "
                  f"{a['violation_steps']} {a['min_clearance_m']:.1f} | {b['reached_target']} "
                  f"{b['time_s']:.1f} {b['violation_steps']} {b['min_clearance_m']:.1f} "
                  f"{b['terminal_steps']} {b['terminal_dropped_steps']} "
                  f"{len(b['terminal_target_moves'])}", flush=True)
    print(f"pairs where the constraint lost the target or entered a range more: {worse}")
    for (mode, term), (cpu, due) in times.items():
        ms = np.array(cpu)
        line = (f"{mode} terminal={term} N={args.horizon}: step cpu ms median "
                f"{np.median(ms):.2f} p99 {np.percentile(ms, 99):.2f} max {ms.max():.2f}")
        if due:
            d = np.array(due)
            line += (f"; the {len(d)} steps it was due: median {np.median(d):.2f} "
                     f"p99 {np.percentile(d, 99):.2f} max {d.max():.2f}")
        print(line)


if __name__ == "__main__":
    main()
