"""Step time of this tree's planner against another revision's, on the same missions, paired.

Exports ``src/uav_mpc`` of ``--base`` (a git revision, default main) into a temporary directory
as the package ``uav_mpc_base`` (the package imports itself relatively only), and flies K
layouts of one kind (seed S, mode, N = 20; ``--fleet N``: N UAVs abreast) with both codes in
one process: two threads that take turns step by step, so that only one plans at a time and
both meet the same load on a shared machine. Every planning step (``MpcPlanner.plan``; ``--pilot``
with ``--fleet``: the fleet's whole step, ``FleetPilot.plan``) is timed with its thread's CPU
clock. Prints median, p99 and max per code, their ratios (this
tree over the base), the median per-step ratio (the same state planned by both), and whether
every trajectory is identical (every column but the ``*_ms`` timings), and where not, the
largest deviation of a numeric column between the two (and whether every text column, the
statuses and route kinds, is equal: the same decisions). Without a time budget
by default (``time_budget`` 1e6 s: no step is cut at a deadline, so both plan the same steps
whatever the load); ``--budget`` keeps the layouts' own. ``--by-kind`` also prints each
code's steps and their p99 per route kind of the step (direct, route, flee, dash, lure):
whether a code is slower on the same kind of step, or flies more steps of a harder kind:

    .venv/bin/python tools/step_ab.py --kind ringed --layouts 8 --seed 5150 --mode minmax
    .venv/bin/python tools/step_ab.py --kind moderate --layouts 3 --seed 6262 --mode nominal \
        --fleet 3
    .venv/bin/python tools/step_ab.py --kind moderate --layouts 1 --seed 2777 --mode minmax \
        -N 10 --fleet 10 --pilot
"""

import argparse
import hashlib
import importlib
import io
import json
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CODES = ("uav_mpc_base", "uav_mpc")


def export_base(revision: str, into: Path) -> None:
    """``src/uav_mpc`` of ``revision`` as the package ``into/uav_mpc_base``."""
    tar = subprocess.run(["git", "-C", str(ROOT), "archive", revision, "src/uav_mpc"],
                         check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(tar)) as archive:
        archive.extractall(into, filter="data")
    (into / "src" / "uav_mpc").rename(into / "uav_mpc_base")


def deviation(a: list[dict], b: list[dict]) -> tuple[float, str, bool]:
    """The largest |difference| of a numeric column of two trajectories, its column, and
    whether they have the same samples and equal non-numeric columns (every ``*_ms`` ignored).
    """
    if len(a) != len(b):
        return np.inf, "samples", False
    worst, where, same = 0.0, "", True
    for ra, rb in zip(a, b):
        for k, va in ra.items():
            if "ms" in k:
                continue
            vb = rb.get(k)
            try:
                d = abs(float(va) - float(vb))
            except (TypeError, ValueError):
                same = same and str(va) == str(vb)
                continue
            if d > worst or (np.isnan(d) and not (np.isnan(float(va)) and np.isnan(float(vb)))):
                worst, where = (d if not np.isnan(d) else np.inf), k
    return worst, where, same


def digest(rows: list[dict]) -> str:
    """A digest of trajectory rows, every column but the timings (``*_ms``)."""
    h = hashlib.sha256()
    for r in rows:
        h.update(json.dumps({k: v for k, v in r.items() if "ms" not in k}, sort_keys=True,
                            default=str).encode())
    return h.hexdigest()


class Turns:
    """Two threads planning in turns: thread i plans only while it is i's turn."""

    def __init__(self):
        self.cond = threading.Condition()
        self.turn = 0
        self.done = [False, False]

    def timed(self, plan, i: int, into: list[float], kinds: list[str]):
        """``plan`` run in thread i's turn, its CPU time (s) appended to ``into``, and how the
        step's goal was chosen (the route's kind, :mod:`uav_mpc.planners.route`) to ``kinds``."""
        def call(planner, *args, **kwargs):
            with self.cond:
                self.cond.wait_for(lambda: self.turn == i or self.done[1 - i])
            c0 = time.thread_time()
            out = plan(planner, *args, **kwargs)
            into.append(time.thread_time() - c0)
            kinds.append(getattr(planner, "planner", planner).steering.kind or "-")
            with self.cond:
                self.turn = 1 - i
                self.cond.notify_all()
            return out
        return call

    def finish(self, i: int) -> None:
        """Thread i has flown everything: the other no longer waits for it."""
        with self.cond:
            self.done[i] = True
            self.cond.notify_all()


def by_kind(ms: dict[str, np.ndarray], kinds: dict[str, list[str]]) -> None:
    """Print, per route kind, each code's number of steps and their p99 step CPU time (ms)."""
    for kind in sorted(set(kinds["uav_mpc"]) | set(kinds["uav_mpc_base"])):
        cells = []
        for name, label in zip(CODES, ("base", "this tree")):
            v = ms[name][np.array(kinds[name]) == kind]
            cells.append(f"{label} {len(v)} steps" + (f", p99 {np.percentile(v, 99):.2f}"
                                                      if len(v) else ""))
        print(f"    {kind:7s} " + "; ".join(cells))


def ab_parser(doc: str) -> argparse.ArgumentParser:
    """The command line every A/B tool starts from: ``doc``'s first line and ``--base REV``."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--base", default="main", help="git revision to compare against")
    return parser


def main() -> None:
    parser = ab_parser(__doc__)
    parser.add_argument("--kind", default="ringed")
    parser.add_argument("--layouts", type=int, default=8)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--mode", default="minmax")
    parser.add_argument("-N", "--horizon", type=int, default=20)
    parser.add_argument("--fleet", type=int, default=0, help="UAVs abreast (0: one UAV)")
    parser.add_argument("--pilot", action="store_true",
                        help="with --fleet: time the fleet's whole step (FleetPilot.plan: the "
                             "planner's step and the fleet's part, the discs, T*, the pace)")
    parser.add_argument("--budget", action="store_true", help="keep the layouts' time budget")
    parser.add_argument("--by-kind", action="store_true",
                        help="also per route kind of the step (direct, route, flee, dash, lure): "
                             "the steps of each code and their p99")
    args = parser.parse_args()
    if args.pilot and not args.fleet:
        parser.error("--pilot needs --fleet N")
    overrides = {} if args.budget else {"time_budget": 1e6}
    turns = Turns()
    times: dict[str, list[float]] = {name: [] for name in CODES}
    kinds: dict[str, list[str]] = {name: [] for name in CODES}
    digests: dict[str, list[str]] = {name: [] for name in CODES}
    rows: dict[str, list[list[dict]]] = {name: [] for name in CODES}
    with tempfile.TemporaryDirectory() as tmp:
        export_base(args.base, Path(tmp))
        sys.path.insert(0, tmp)
        mods = {}
        for i, name in enumerate(CODES):
            timed = (importlib.import_module(f"{name}.fleet_pilot").FleetPilot if args.pilot
                     else importlib.import_module(f"{name}.planners.base").MpcPlanner)
            timed.plan = turns.timed(timed.plan, i, times[name], kinds[name])
            mods[name] = {m: importlib.import_module(f"{name}.{m}")
                          for m in ("fleet", "layouts", "simulation")}

        def fly(i: int, name: str) -> None:
            m = mods[name]
            try:
                for s in m["layouts"].draw_layouts(args.layouts, args.seed, args.kind):
                    if args.fleet:
                        log = m["fleet"].simulate_fleet(m["layouts"].abreast(s, args.fleet),
                                                        mode=args.mode, horizon=args.horizon,
                                                        **overrides)
                        digests[name].append(",".join(digest(u.trajectory)
                                                      for u in log.uavs.values()))
                        rows[name].extend(u.trajectory for u in log.uavs.values())
                    else:
                        log = m["simulation"].simulate(s, mode=args.mode, horizon=args.horizon,
                                                       **overrides)
                        digests[name].append(digest(log.trajectory))
                        rows[name].append(log.trajectory)
            finally:
                turns.finish(i)

        threads = [threading.Thread(target=fly, args=(i, name)) for i, name in enumerate(CODES)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    ms = {name: 1e3 * np.array(times[name]) for name in CODES}
    stats = {name: (np.median(v), np.percentile(v, 99), v.max()) for name, v in ms.items()}
    where = (f"{args.mode} N={args.horizon}, {args.layouts} {args.kind} layouts (seed "
             f"{args.seed})" + (f", {args.fleet} UAVs abreast" if args.fleet else ""))
    print(where)
    for name, label in zip(CODES, (f"base ({args.base})", "this tree")):
        print(f"  {label:16s} {len(ms[name])} steps, {'fleet ' * args.pilot}step cpu ms: "
              f"median {stats[name][0]:.2f}"
              f"  p99 {stats[name][1]:.2f}  max {stats[name][2]:.2f}")
    new, old = stats["uav_mpc"], stats["uav_mpc_base"]
    print("  this tree / base: " + "  ".join(
        f"{q} {a / b:.3f}" for q, a, b in zip(("median", "p99", "max"), new, old)))
    if args.by_kind:
        by_kind(ms, kinds)
    if len(ms["uav_mpc"]) == len(ms["uav_mpc_base"]):
        print(f"  per-step ratio, median: {np.median(ms['uav_mpc'] / ms['uav_mpc_base']):.3f}")
    same = sum(a == b for a, b in zip(digests["uav_mpc"], digests["uav_mpc_base"]))
    print(f"  trajectories identical: {same} of {len(digests['uav_mpc'])} missions")
    devs = [deviation(a, b) for a, b in zip(rows["uav_mpc"], rows["uav_mpc_base"])]
    worst = max(devs, key=lambda d: d[0], default=(0.0, "", True))
    moved = max((np.hypot(float(ra["x"]) - float(rb["x"]), float(ra["y"]) - float(rb["y"]))
                 for a, b in zip(rows["uav_mpc"], rows["uav_mpc_base"]) if len(a) == len(b)
                 for ra, rb in zip(a, b)), default=0.0)
    print(f"  max deviation of a trajectory column: {worst[0]:.3g}"
          + (f" ({worst[1]})" if worst[1] else "") + f", of a position: {moved:.3g} m"
          + f"; text columns (statuses, routes) equal in {sum(d[2] for d in devs)} of "
          f"{len(devs)} trajectories")


if __name__ == "__main__":
    main()
