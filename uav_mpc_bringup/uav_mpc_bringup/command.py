"""``uav-mpc launch SCENARIO.yaml [--mode M] [--record DIR] [--realtime]``.

One mission through the ROS 2 stack.

Registered with the ``uav-mpc`` command line through the entry point ``launch`` of the group
``uav_mpc.commands`` (setup.py), so the core never imports ROS code; the nodes, the recorder
and the shutdown are in :mod:`uav_mpc_bringup.launcher`.
"""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    """Add the ``launch`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from uav_mpc.cli import mode_name

    p = sub.add_parser(
        "launch",
        help="fly one mission through the ROS 2 nodes, recorded to MCAP",
        description="Start the sim, enemy, estimator and planner nodes as separate "
        "processes, record every topic to DIR/recording.mcap, and write "
        "trajectory.csv, enemies.csv, summary.json and mission.png into "
        "DIR from the recording.",
    )
    p.add_argument("scenario", help="scenario YAML file (format: scenarios/README.md)")
    p.add_argument("--mode", type=mode_name, help="planner (default: the scenario's planner.mode)")
    p.add_argument("--record", metavar="DIR",
                   help="output directory (default: runs/<scenario>-<mode>[-realtime])")
    p.add_argument("--realtime", action="store_true",
                   help="run on the wall clock at the scenario's sample rate "
                        "(default: lockstep on /clock)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Fly the mission of ``args`` through the stack; the launcher's exit status."""
    from uav_mpc.scenario import load_scenario

    from .launcher import run_mission

    scenario = load_scenario(args.scenario)
    mode = args.mode or scenario.planner.mode
    suffix = "-realtime" if args.realtime else ""
    out = args.record or Path("runs") / f"{scenario.name}-{mode}{suffix}"
    return run_mission(scenario, mode, Path(out), realtime=args.realtime)
