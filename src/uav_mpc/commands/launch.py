"""``uav-mpc launch SCENARIO.yaml [--mode M] [--record DIR] [--realtime] [--secure KEYSTORE]``: one mission.

The nodes, the recorder and the shutdown live in the ROS package sim_pkg (sim_pkg.launcher);
this module only parses the command line, so ``uav-mpc`` itself never needs rclpy.
"""

from __future__ import annotations

from pathlib import Path

from ..scenario import load_scenario


def register(sub) -> None:
    from ..cli import mode_name

    p = sub.add_parser("launch", help="fly one mission through the ROS 2 nodes, recorded to MCAP",
                       description="Start the sim, enemy, estimator and planner nodes as separate processes, "
                                   "record every topic to DIR/recording.mcap, and write trajectory.csv, "
                                   "enemies.csv, summary.json and mission.png into DIR from the recording.")
    p.add_argument("scenario", help="scenario YAML file (format: scenarios/README.md)")
    p.add_argument("--mode", type=mode_name, help="planner (default: the scenario's planner.mode)")
    p.add_argument("--record", metavar="DIR", help="output directory (default: runs/<scenario>-<mode>[-realtime])")
    p.add_argument("--realtime", action="store_true",
                   help="run on the wall clock at the scenario's sample rate (default: lockstep on /clock)")
    p.add_argument("--secure", metavar="KEYSTORE",
                   help="SROS2: run every node in its enclave /uav_mpc/<node> of KEYSTORE with "
                        "ROS_SECURITY_ENABLE=true and Enforce (docker/sros2.sh makes the keystore); "
                        "refused where the middleware has no DDS Security plugins")
    p.add_argument("--step-timeout", type=positive_seconds, metavar="S",
                   help="lockstep: wall seconds to wait for a step's command before flying it on the safe "
                        "command (default: the simulator's, 1 s)")
    p.set_defaults(func=run)


def run(args) -> int:
    scenario = load_scenario(args.scenario)
    try:
        from sim_pkg.launcher import run_mission
    except ImportError as exc:
        raise FileNotFoundError(f"the ROS 2 packages are not installed ({exc}); run `make setup`") from exc
    mode = args.mode or scenario.planner.mode
    out = args.record or Path("runs") / f"{scenario.name}-{mode}{'-realtime' if args.realtime else ''}"
    return run_mission(scenario, mode, Path(out), realtime=args.realtime, step_timeout=args.step_timeout,
                       keystore=args.secure)


def positive_seconds(text: str) -> float:
    import argparse
    import math

    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text!r}")
    return v
