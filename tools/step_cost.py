"""Step time of a planner inside real missions, and the safety filter's share of it.

Flies K layouts of one kind of `uav_mpc.layouts` (seed S) with one mode at horizon N (the
layouts' own N replaced) and times every planning step (`MpcPlanner.plan`) and every safety
check (`SafetyFilter.check`) with the thread's CPU clock and the wall clock; prints median,
p99 and max in ms; and the preparation of the next step (`MpcPlanner.prepare`: the route's
search and the lure's, after the command went out). CPU time is what one core spends on the
step, so the numbers hold on a machine shared with other jobs (the wall times then include
waiting for a core):

    .venv/bin/python tools/step_cost.py --kind ringed --layouts 10 --seed 7 --mode minmax -N 20

With ``--fleet N`` every layout is flown by N UAVs abreast (`uav_mpc.layouts.abreast`, the
missions of `uav-mpc stress --fleet N`), and every UAV's planning steps are timed, and the
fleet's part of a step outside the planner (`FleetPilot.plan` less `MpcPlanner.plan`: the
separation discs, T*, the pace) as ``pilot``. ``--compare`` flies each layout with one UAV as
well, right after its fleet (the same cores at the same load), and prints the fleet's times
over the single UAV's (ratios):

    .venv/bin/python tools/step_cost.py --kind moderate --layouts 4 --seed 2777 --mode nominal \
        -N 20 --fleet 3 --compare
"""

import argparse
import time

import numpy as np

from uav_mpc.fleet import simulate_fleet
from uav_mpc.fleet_pilot import FleetPilot
from uav_mpc.layouts import LAYOUT_KINDS, abreast, draw_layouts
from uav_mpc.planners import base, safety
from uav_mpc.simulation import simulate

Times = dict[str, tuple[list[float], list[float]]]


def new_times() -> Times:
    """Empty CPU and wall time lists (s) per timed part."""
    return {"step": ([], []), "filter": ([], []), "prepare": ([], []), "pilot": ([], [])}


def timed(cls: type, name: str, part: str, into: list[Times]) -> None:
    """Wrap ``cls.name`` so that each call appends its CPU and wall time (s) to ``into[-1]``.

    ``part`` "pilot": the call's time less that of the planner steps made within it.
    """
    inner = getattr(cls, name)

    def call(self, *a, **k):
        cpu, wall = into[-1][part]
        steps = len(into[-1]["step"][0])
        c0, w0 = time.thread_time(), time.perf_counter()
        out = inner(self, *a, **k)
        c, w = time.thread_time() - c0, time.perf_counter() - w0
        if part == "pilot":
            c -= sum(into[-1]["step"][0][steps:])
            w -= sum(into[-1]["step"][1][steps:])
        cpu.append(c)
        wall.append(w)
        return out

    setattr(cls, name, call)


def report(title: str, times: Times) -> None:
    """Print median, p99 and max (ms) of every part timed, CPU and wall."""
    print(f"{title}: {len(times['step'][0])} steps")
    for name, (cpu, wall) in times.items():
        for clock, values in (("cpu", cpu), ("wall", wall)):
            if values:
                ms = 1e3 * np.array(values)
                print(f"  {name:7s} {clock:4s} ms: median {np.median(ms):.2f}  "
                      f"p99 {np.percentile(ms, 99):.2f}  max {ms.max():.2f}")


def ratios(fleet: Times, single: Times) -> None:
    """Print the fleet's step CPU time over the single UAV's: median, p99, max."""
    f, s = (1e3 * np.array(t["step"][0]) for t in (fleet, single))
    stats = [("median", np.median), ("p99", lambda v: np.percentile(v, 99)), ("max", np.max)]
    print("  fleet / single step cpu: " + "  ".join(
        f"{name} {q(f):.2f}/{q(s):.2f} = {q(f) / q(s):.2f}" for name, q in stats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=LAYOUT_KINDS, default="ringed")
    parser.add_argument("--layouts", type=int, default=10, help="layouts flown")
    parser.add_argument("--seed", type=int, default=7, help="seed of the layout generator")
    parser.add_argument("--mode", default="minmax")
    parser.add_argument("-N", "--horizon", type=int, default=20)
    parser.add_argument("--fleet", type=int, default=0, help="UAVs abreast (0: one UAV)")
    parser.add_argument("--compare", action="store_true",
                        help="with --fleet: fly each layout with one UAV too and print ratios")
    args = parser.parse_args()
    if args.compare and not args.fleet:
        parser.error("--compare needs --fleet N")
    into: list[Times] = [new_times()]
    timed(base.MpcPlanner, "plan", "step", into)
    timed(safety.SafetyFilter, "check", "filter", into)
    timed(base.MpcPlanner, "prepare", "prepare", into)
    timed(FleetPilot, "plan", "pilot", into)
    fleet, single = into[0], new_times()
    for s in draw_layouts(args.layouts, args.seed, args.kind):
        if args.fleet:
            into[-1] = fleet
            simulate_fleet(abreast(s, args.fleet), mode=args.mode, horizon=args.horizon)
        if args.compare or not args.fleet:
            into[-1] = single
            simulate(s, mode=args.mode, horizon=args.horizon)
    where = f"{args.mode} N={args.horizon}, {args.layouts} {args.kind} layouts (seed {args.seed})"
    if args.fleet:
        report(f"{where}, {args.fleet} UAVs abreast", fleet)
    if args.compare or not args.fleet:
        report(f"{where}, one UAV", single)
    if args.compare:
        ratios(fleet, single)


if __name__ == "__main__":
    main()
