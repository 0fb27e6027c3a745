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
missions of `uav-mpc stress --fleet N`), and every UAV's planning steps are timed.
"""

import argparse
import time

import numpy as np

from uav_mpc.fleet import simulate_fleet
from uav_mpc.layouts import LAYOUT_KINDS, abreast, draw_layouts
from uav_mpc.planners import base, safety
from uav_mpc.simulation import simulate


def timed(cls: type, name: str, cpu: list[float], wall: list[float]) -> None:
    """Wrap ``cls.name`` so that each call appends its CPU and wall time (s)."""
    inner = getattr(cls, name)

    def call(self, *a, **k):
        c0, w0 = time.thread_time(), time.perf_counter()
        out = inner(self, *a, **k)
        cpu.append(time.thread_time() - c0)
        wall.append(time.perf_counter() - w0)
        return out

    setattr(cls, name, call)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=LAYOUT_KINDS, default="ringed")
    parser.add_argument("--layouts", type=int, default=10, help="layouts flown")
    parser.add_argument("--seed", type=int, default=7, help="seed of the layout generator")
    parser.add_argument("--mode", default="minmax")
    parser.add_argument("-N", "--horizon", type=int, default=20)
    parser.add_argument("--fleet", type=int, default=0, help="UAVs abreast (0: one UAV)")
    args = parser.parse_args()
    times: dict[str, tuple[list[float], list[float]]] = {
        "step": ([], []), "filter": ([], []), "prepare": ([], [])}
    timed(base.MpcPlanner, "plan", *times["step"])
    timed(safety.SafetyFilter, "check", *times["filter"])
    timed(base.MpcPlanner, "prepare", *times["prepare"])
    for s in draw_layouts(args.layouts, args.seed, args.kind):
        if args.fleet:
            simulate_fleet(abreast(s, args.fleet), mode=args.mode, horizon=args.horizon)
        else:
            simulate(s, mode=args.mode, horizon=args.horizon)
    fleet = f", {args.fleet} UAVs abreast" if args.fleet else ""
    print(f"{args.mode} N={args.horizon}, {args.layouts} {args.kind} layouts (seed {args.seed})"
          f"{fleet}:"
          f" {len(times['step'][0])} steps")
    for name, (cpu, wall) in times.items():
        for clock, values in (("cpu", cpu), ("wall", wall)):
            ms = 1e3 * np.array(values)
            print(f"  {name:6s} {clock:4s} ms: median {np.median(ms):.2f}  "
                  f"p99 {np.percentile(ms, 99):.2f}  max {ms.max():.2f}")


if __name__ == "__main__":
    main()
