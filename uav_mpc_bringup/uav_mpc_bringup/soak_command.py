"""``uav-mpc soak --minutes M [--out DIR] [--seed S] [--mission-time S]``.

Missions under attack (:mod:`uav_mpc_bringup.soak`), registered with the ``uav-mpc`` command
line through the entry point ``soak`` of the group ``uav_mpc.commands`` (setup.py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def _minutes(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of minutes > 0, got {text!r}"
        ) from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number of minutes > 0, got {text!r}")
    return v


def register(sub) -> None:
    """Add the ``soak`` sub-command to the ``uav-mpc`` parser's sub-parsers ``sub``."""
    p = sub.add_parser(
        "soak",
        help="fly missions through the ROS stack in real time under a flood and restarts",
        description="For M minutes of wall time, fly random layouts through `uav-mpc launch "
        "--realtime`, each with one intruder flooding the domain and one SIGKILLed "
        "planner or estimator; report missions flown, late commands, peak RSS per "
        "node, leaked processes and shared-memory segments (DIR/soak.json).",
    )
    p.add_argument(
        "--minutes", type=_minutes, required=True, help="wall time to keep flying missions"
    )
    p.add_argument("--out", default="runs/soak", help="output directory (default: runs/soak)")
    p.add_argument(
        "--seed", type=int, default=0, help="layouts, attacks and kill times (default: 0)"
    )
    p.add_argument(
        "--mission-time",
        type=_minutes,
        metavar="S",
        help="cap each mission's max_time at S seconds (default: the layout's)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the soak; exit status 0 if every mission ran to its end and no process was left."""
    from .soak import soak

    report = soak(args.minutes, Path(args.out), seed=args.seed, mission_time=args.mission_time)
    print(json.dumps({k: v for k, v in report.items() if k != "runs"}))
    ok = (
        report["missions"] > 0
        and report["completed"] == report["missions"]
        and not report["leaked_processes"]
    )
    return 0 if ok else 1
