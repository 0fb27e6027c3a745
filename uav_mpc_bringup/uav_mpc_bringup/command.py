"""``uav-mpc launch SCENARIO.yaml [--mode M] [--record DIR] [--realtime] [--foxglove]
[--secure KEYSTORE] [--namespace NS] [--compose]`` and
``uav-mpc replay DIR [--rate R] [--delay S] [--namespace NS]``.

One mission through the ROS 2 stack; a recording published again onto a running graph.

Registered with the ``uav-mpc`` command line through the entry points ``launch`` and ``replay``
of the group ``uav_mpc.commands`` (setup.py), so the core never imports ROS code; the nodes, the
recorder and the shutdown are in :mod:`uav_mpc_bringup.launcher`, the replay in
:mod:`uav_mpc_bringup.replay`.
"""

from __future__ import annotations

from pathlib import Path

from .foxglove_bridge import DEFAULT_PORT


def register(sub) -> None:
    """Add the ``launch`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from uav_mpc.cli import add_plant_arguments, add_terminal_argument, mode_name, positive_seconds

    p = sub.add_parser(
        "launch",
        help="fly one mission through the ROS 2 nodes, recorded to MCAP",
        description="Start the sim, enemy, estimator and planner nodes as separate "
        "processes, record every topic to DIR/recording.mcap, and write "
        "trajectory.csv, enemies.csv, summary.json and mission.png into "
        "DIR from the recording. A fleet file (uavs:) starts one sim and enemy node and an "
        "estimator and planner per UAV in /<id>, and writes DIR/<id>/trajectory.csv.",
    )
    p.add_argument("scenario", help="scenario YAML file (format: scenarios/README.md)")
    p.add_argument("--mode", type=mode_name, help="planner (default: the scenario's planner.mode)")
    p.add_argument("--record", metavar="DIR",
                   help="output directory (default: runs/<scenario>-<mode>[-realtime][-NS])")
    p.add_argument("--realtime", action="store_true",
                   help="run on the wall clock at the scenario's sample rate "
                        "(default: lockstep on /clock)")
    p.add_argument("--foxglove", action="store_true",
                   help="serve the topics live to Foxglove (foxglove-sdk WebSocket server) "
                        "while the mission flies")
    p.add_argument("--foxglove-port", type=int, default=DEFAULT_PORT, metavar="PORT",
                   help=f"port of that server (default: {DEFAULT_PORT}, Foxglove's; 0: any free)")
    p.add_argument("--secure", metavar="KEYSTORE",
                   help="SROS2: run every node in its enclave /uav_mpc/<node> of KEYSTORE with "
                        "ROS_SECURITY_ENABLE=true and Enforce (docker/sros2.sh makes the "
                        "keystore); refused where the middleware has no DDS Security plugins")
    p.add_argument("--namespace", type=namespace, default="/", metavar="NS",
                   help="push every node and the recorder into the ROS namespace NS (its "
                        "topics /NS/uav/odom, ..., its clock /NS/clock), so that missions in "
                        "different namespaces fly side by side in one ROS domain "
                        "(default: the root namespace)")
    p.add_argument("--step-timeout", type=positive_seconds, metavar="S",
                   help="lockstep: wall seconds to wait for a step's command before flying it "
                        "on the safe command (default: the simulator's, 1 s)")
    p.add_argument("--compose", action="store_true",
                   help="run the simulator and the enemy node as two nodes of one process "
                        "(uav_mpc_bringup world_node), and the estimator and the planner (a "
                        "fleet: each UAV's) as two of another (planner_pkg uav_node), as "
                        "component containers would; less CPU per lockstep step "
                        "(default: a process per node)")
    add_plant_arguments(p)
    add_terminal_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Fly the mission of ``args`` through the stack; the launcher's exit status."""
    from uav_mpc.cli import plant_of
    from uav_mpc.scenario import load_scenario, with_planner, write_scenario
    from uav_mpc_ros.interfaces import fleet_refusal

    from .launcher import run_mission

    given = load_scenario(args.scenario)
    scenario = with_planner(plant_of(given, args), terminal=args.terminal)
    if fleet_refusal(scenario, args.scenario):
        raise ValueError(fleet_refusal(scenario, args.scenario))
    mode = args.mode or scenario.planner.mode
    suffix = "-realtime" if args.realtime else ""
    if args.namespace != "/":
        suffix += "-" + args.namespace.strip("/").replace("/", "-")
    if scenario.plant.model != "unicycle":
        suffix += f"-{scenario.plant.aircraft}"
    out = args.record or Path("runs") / f"{scenario.name}-{mode}{suffix}"
    if (args.fit_aircraft or (scenario.plant, scenario.wind) != (given.plant, given.wind)
            or scenario.planner != given.planner):
        # the stack flies the file the options made: it goes to /sim
        scenario = load_scenario(write_scenario(scenario, Path(out) / "scenario.yaml"))
    return run_mission(scenario, mode, Path(out), realtime=args.realtime,
                       foxglove_port=args.foxglove_port if args.foxglove else None,
                       step_timeout=args.step_timeout, keystore=args.secure,
                       namespace=args.namespace, compose=args.compose)


def namespace(text: str) -> str:
    """argparse type of ``--namespace``: the namespace as ROS spells it, or a usage error."""
    import argparse

    from uav_mpc_ros.interfaces import namespace_of

    try:
        return namespace_of(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def register_replay(sub) -> None:
    """Add the ``replay`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from uav_mpc.cli import positive_float

    p = sub.add_parser(
        "replay",
        help="republish a recording (rosbag2 directory) onto the running graph",
        description="Publish every topic recorded in DIR (a rosbag2 directory, as "
        "`uav-mpc launch --record DIR` writes it) again, with its recorded QoS, "
        "spaced as recorded divided by --rate; for RViz, Foxglove or other nodes.",
    )
    p.add_argument("directory", metavar="DIR", help="rosbag2 directory (metadata.yaml + .mcap)")
    p.add_argument("--rate", type=positive_float, default=1.0,
                   help="speed-up over the recorded timing (default 1: as recorded)")
    p.add_argument("--delay", type=positive_float, default=1.0, metavar="S",
                   help="seconds to wait before the first message, for subscribers to match "
                        "(default 1)")
    p.add_argument("--namespace", type=namespace, metavar="NS",
                   help="publish the stack's topics in the ROS namespace NS (/NS/uav/odom, "
                        "/NS/clock; /diagnostics stays global) instead of the recorded one")
    p.set_defaults(func=run_replay)


def run_replay(args) -> int:
    """Replay the recording of ``args``; the replay's exit status."""
    from .replay import replay

    return replay(Path(args.directory), args.rate, args.delay, args.namespace)
