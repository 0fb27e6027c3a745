"""The ``uav-mpc`` command line. Each sub-command lives in its own module with ``register(sub)``.

Exit status: 0 for a completed run whatever its outcome, 2 for bad input (with a message
naming what was wrong), 1 for an unexpected internal error.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .scenario import MODES, ScenarioError

#: Sub-command modules, each exposing ``register(subparsers)`` that sets ``func`` on its parser.
COMMANDS = (
    "uav_mpc.commands.simulate",
    "uav_mpc.commands.launch",
    "uav_mpc.commands.campaign",
    "uav_mpc.commands.bench",
    "uav_mpc.commands.figures",
)


def positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def positive_seconds(text: str) -> float:
    """A finite number of seconds > 0 (e.g. ``--time-budget``)."""
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not (v > 0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text!r}")
    return v


def mode_name(text: str) -> str:
    if text not in MODES:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(MODES)}, got {text!r}")
    return text


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uav-mpc", description="Robust model-predictive mission planning for UAVs "
                                     "(Jardine, RMC 2015): headless missions, the ROS 2 stack, campaigns, benchmarks.")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ScenarioError, ValueError, FileNotFoundError) as exc:
        print(f"uav-mpc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
