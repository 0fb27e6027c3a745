"""``uav-mpc replay DIR [--rate R] [--delay S]``: publish a recording onto a running ROS 2 graph again.

The ROS part lives in sim_pkg.replay; this module only parses the command line.
"""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    from ..cli import positive_float

    p = sub.add_parser(
        "replay",
        help="republish a recording (rosbag2 directory) onto the running graph",
        description="Publish every topic recorded in DIR (a rosbag2 directory, as "
        "`uav-mpc launch --record DIR` writes it) again, with its recorded QoS, "
        "spaced as recorded divided by --rate; for RViz, Foxglove or other nodes.",
    )
    p.add_argument("directory", metavar="DIR", help="rosbag2 directory (metadata.yaml + .mcap)")
    p.add_argument(
        "--rate",
        type=positive_float,
        default=1.0,
        help="speed-up over the recorded timing (default 1: as recorded)",
    )
    p.add_argument(
        "--delay",
        type=positive_float,
        default=1.0,
        metavar="S",
        help="seconds to wait before the first message, for subscribers to match (default 1)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    try:
        from sim_pkg.replay import replay
    except ImportError as exc:
        raise FileNotFoundError(
            f"the ROS 2 packages are not installed ({exc}); run `make setup`"
        ) from exc
    return replay(Path(args.directory), args.rate, args.delay)
