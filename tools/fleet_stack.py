"""Fleets flown through the ROS 2 stack, and the same missions headless: one table per mode.

Draws K layouts of a kind (uav_mpc.layouts, seed S), flies each with N UAVs abreast
(uav_mpc.layouts.abreast: 150 m apart, one target, separation_m 60, arrival together within 15
s) through ``uav-mpc launch`` (lockstep, every node a process) and with ``uav-mpc simulate``'s
fleet loop, in every mode (headless without a wall-clock budget, as a lockstep planner plans:
planner_pkg.planner_node.step_setup; with the default budget a loaded machine cut headless
steps short, moderate-s77-002 minmax's first step of uav3 at load 31, and the flights parted),
and prints per mode and way: missions, all UAVs reached, ... and spread within the window,
missions entering a range, missions closer than the separation, the least separation, the
largest spread, and the launches' real-time factors:

    nice -n 10 .venv/bin/python tools/fleet_stack.py --layouts 10 --seed 77 --out out/fleet-stack

Each launch's directory (outputs, recording, logs) is kept under OUT/<layout>-<mode>. Per run
(on stderr) the stack's and the headless brief summaries side by side and how far apart they
flew: the largest distance (m) between a UAV's true position through the stack and headless at
the same sample time, over every UAV and every sample both flew (0: the same flight).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

from planner_pkg.planner_node import LOCKSTEP_TIME_BUDGET_S
from uav_mpc.fleet import simulate_fleet, summarise_fleet
from uav_mpc.layouts import abreast, draw_layouts
from uav_mpc.outputs import read_csv
from uav_mpc.rules import MODES
from uav_mpc.scenario import write_scenario
from uav_mpc_ros.stack import domain_id

UAV_MPC = Path(sys.prefix) / "bin" / "uav-mpc"


def launched(path: Path, mode: str, out: Path) -> tuple[dict | None, float | None]:
    """The summary of ``uav-mpc launch`` of the fleet file ``path`` and its real-time factor."""
    done = subprocess.run([str(UAV_MPC), "launch", str(path), "--mode", mode, "--record",
                           str(out)], capture_output=True, text=True, timeout=1800)
    (out / "launch.log").write_text(done.stdout + done.stderr)
    rtf = next((float(line.split("real-time factor ")[1].split()[0])
                for line in done.stdout.splitlines() if "real-time factor" in line), None)
    summary = out / "summary.json"
    return (json.loads(summary.read_text()) if summary.exists() else None), rtf


def apart(out: Path, log) -> float:
    """The largest distance (m) between a UAV's position in the launch's ``out/<id>/
    trajectory.csv`` and in the headless FleetLog ``log`` at a sample time both have."""
    worst = 0.0
    for uav, mission in log.uavs.items():
        csv = out / uav / "trajectory.csv"
        if not csv.exists():
            return float("nan")
        flown = {round(r["t"], 6): (r["x"], r["y"]) for r in mission.trajectory}
        for r in read_csv(csv):
            at = flown.get(round(r["t"], 6))
            if at is not None:
                worst = max(worst, math.hypot(r["x"] - at[0], r["y"] - at[1]))
    return worst


def row(name: str, summaries: list[dict | None], window: float, separation: float) -> str:
    ok = [s for s in summaries if s is not None]
    reached = [s for s in ok if s["all_reached"]]
    spread = [s for s in reached if s["arrival_spread_s"] <= window]
    entered = sum((s["min_clearance_m"] or 0.0) < 0 for s in ok)
    close = sum((s["min_separation_m"] or 0.0) < separation for s in ok)
    least = min((s["min_separation_m"] for s in ok if s["min_separation_m"] is not None),
                default=float("nan"))
    largest = max((s["arrival_spread_s"] for s in reached), default=float("nan"))
    return (f"| {name} | {len(summaries)} | {len(reached)} | {len(spread)} | {entered} | {close} "
            f"| {least:.1f} | {largest:.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layouts", type=int, default=10, help="layouts, K")
    parser.add_argument("--seed", type=int, default=77, help="seed of the layout generator")
    parser.add_argument("--kind", default="moderate", help="layout kind")
    parser.add_argument("--fleet", type=int, default=3, help="UAVs abreast, N")
    parser.add_argument("--modes", default=",".join(MODES), help="planner modes")
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_DOMAIN_ID"] = domain_id()
    fleets = [abreast(s, args.fleet) for s in draw_layouts(args.layouts, args.seed, args.kind)]
    f = fleets[0].fleet
    print("| mode | missions | all UAVs reached | ... and spread <= window | entering a range "
          "| closer than separation | least separation (m) | largest spread (s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for mode in args.modes.split(","):
        stack, headless, rtfs = [], [], []
        for fleet in fleets:
            path = write_scenario(fleet, args.out / f"{fleet.name}.yaml")
            summary, rtf = launched(path, mode, args.out / f"{fleet.name}-{mode}")
            stack.append(summary)
            rtfs.append(rtf)
            unbudgeted = replace(fleet, planner=replace(fleet.planner,
                                                        time_budget=LOCKSTEP_TIME_BUDGET_S))
            log = simulate_fleet(unbudgeted, mode=mode)
            headless.append(summarise_fleet(log))
            print(f"  {fleet.name} {mode}: stack {json.dumps(_brief(summary))}, headless "
                  f"{json.dumps(_brief(headless[-1]))}, real-time factor {rtf}, apart "
                  f"{apart(args.out / f'{fleet.name}-{mode}', log):.3f} m",
                  file=sys.stderr, flush=True)
        print(row(f"{mode}, stack", stack, f.arrival_window_s, f.separation_m))
        print(row(f"{mode}, headless", headless, f.arrival_window_s, f.separation_m))
        known = sorted(r for r in rtfs if r is not None)
        print(f"|  {mode}: real-time factor of the launches, least / median: "
              f"{known[0] if known else None} / {known[len(known) // 2] if known else None} |",
              flush=True)


def _brief(summary: dict | None) -> dict | None:
    if summary is None:
        return None
    return {k: summary[k] for k in ("all_reached", "min_separation_m", "arrival_spread_s",
                                    "min_clearance_m")}


if __name__ == "__main__":
    main()
