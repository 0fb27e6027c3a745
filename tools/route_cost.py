"""CPU time of the route layer per planning step, inside real missions.

Flies K moderate and K dense layouts of `uav_mpc.layouts` (seed S) with the nominal planner and
times every `Route.goal` call with the process clock:

    .venv/bin/python tools/route_cost.py --layouts 10 --seed 99
"""

import argparse
import time

import numpy as np

from uav_mpc.layouts import draw_layouts
from uav_mpc.planners import route
from uav_mpc.simulation import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=10, help="layouts of each kind")
    parser.add_argument("--seed", type=int, default=99, help="seed of the layout generator")
    args = parser.parse_args()
    cost: list[float] = []
    goal = route.Route.goal

    def timed(self, *a, **k):
        t0 = time.process_time()
        out = goal(self, *a, **k)
        cost.append(time.process_time() - t0)
        return out

    route.Route.goal = timed
    per_mission = []
    for kind in ("moderate", "dense"):
        for s in draw_layouts(args.layouts, args.seed, kind):
            first = len(cost)
            simulate(s, mode="nominal")
            per_mission.append(1e3 * float(np.mean(cost[first:])))
    ms = 1e3 * np.array(cost)
    print(f"route CPU ms per step, {len(ms)} steps of {len(per_mission)} missions: "
          f"mean {ms.mean():.3f}, median {np.median(ms):.3f}, p99 {np.percentile(ms, 99):.3f}, "
          f"max {ms.max():.3f}; worst mission mean {max(per_mission):.3f}")


if __name__ == "__main__":
    main()
