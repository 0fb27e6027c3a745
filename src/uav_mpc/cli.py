"""The ``uav-mpc`` command line. Each sub-command lives in its own module with ``register(sub)``.

Sub-commands of other distributions register through the entry point group
``uav_mpc.commands`` (name: the sub-command, value: its ``register`` function): the ROS 2
bring-up package registers ``launch`` that way, so this library never imports ROS code.

Exit status: 0 for a completed run whatever its outcome, 2 for bad input (with a message
naming what was wrong), 1 for an unexpected internal error.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import entry_points

from .rules import TERMINALS
from .scenario import MODES, PLANT_MODELS, TURBULENCE_LEVELS, Scenario, ScenarioError, with_plant

#: Sub-commands in help order: modules exposing ``register(subparsers)``, which sets ``func`` on
#: its parser, or names of plugin sub-commands (:data:`PLUGINS`).
COMMANDS = (
    "uav_mpc.commands.simulate",
    "launch",
    "replay",
    "uav_mpc.commands.campaign",
    "uav_mpc.commands.stress",
    "uav_mpc.commands.bench",
    "uav_mpc.commands.figures",
    "soak",
    "uav_mpc.commands.terminal_set",
    "uav_mpc.commands.envelope",
)
#: Entry point group of sub-commands registered by other packages.
PLUGIN_GROUP = "uav_mpc.commands"
#: Plugin sub-commands ``uav-mpc`` always lists -> the package that provides them.
PLUGINS = {name: "uav_mpc_bringup (the ROS 2 side)" for name in ("launch", "replay", "soak")}


def positive_int(text: str) -> int:
    """Argparse type: ``text`` as an integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return v


def _finite_positive(text: str, noun: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0 < v < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite {noun} > 0, got {text!r}")
    return v


def positive_float(text: str) -> float:
    """Argparse type: ``text`` as a finite number > 0."""
    return _finite_positive(text, "number")


def positive_seconds(text: str) -> float:
    """Argparse type: ``text`` as a duration, a finite number of seconds > 0."""
    return _finite_positive(text, "number of seconds")


def mode_name(text: str) -> str:
    """Argparse type: ``text`` if it names a planner mode."""
    if text not in MODES:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(MODES)}, got {text!r}")
    return text


def mode_list(text: str) -> list[str]:
    """A comma-separated list of modes, duplicates dropped, order kept."""
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list of {', '.join(MODES)}, got {text!r}")
    return list(dict.fromkeys(mode_name(m) for m in names))


def wind(text: str) -> tuple[float, float]:
    """Argparse type: ``SPEED,FROM_DEG`` as (m/s >= 0, degrees clockwise from north)."""
    try:
        speed, frm = (float(v) for v in text.split(","))
    except ValueError:
        speed = frm = float("nan")
    if not (0 <= speed < float("inf") and abs(frm) < float("inf")):
        raise argparse.ArgumentTypeError(
            f"expected SPEED,FROM_DEG (m/s >= 0, degrees from north), got {text!r}")
    return speed, frm


def add_plant_arguments(p: argparse.ArgumentParser) -> None:
    """The true aircraft's options: ``--plant``, ``--aircraft``, ``--wind``, ``--turbulence``."""
    p.add_argument("--plant", choices=PLANT_MODELS,
                   help="the true aircraft: unicycle (the thesis's) or jsbsim (a JSBSim aircraft "
                        "flown by the autopilot, the envelope measured; docs/aircraft.md) "
                        "(default: the scenario's plant.model, else unicycle)")
    p.add_argument("--aircraft", metavar="NAME",
                   help="the JSBSim aircraft, e.g. J3Cub or c172x (default: the scenario's "
                        "plant.aircraft, else J3Cub)")
    p.add_argument("--wind", type=wind, metavar="SPEED,FROM_DEG",
                   help="steady wind: m/s from degrees clockwise from north (default: the "
                        "scenario's wind, else none)")
    p.add_argument("--turbulence", choices=TURBULENCE_LEVELS,
                   help="JSBSim's turbulence (default: the scenario's wind.turbulence, else none)")
    p.add_argument("--fit-aircraft", action="store_true",
                   help="with --plant jsbsim: fit the mission to the aircraft as `stress --plant "
                        "jsbsim` fits its layouts: start at its cruise airspeed, pursuers at half "
                        "their speeds (docs/aircraft.md)")


def add_terminal_argument(p: argparse.ArgumentParser, source: str = "scenario's") -> None:
    """The ``--terminal`` option (chapter 8), defaulting to ``source``'s planner.terminal."""
    p.add_argument("--terminal", choices=TERMINALS,
                   help="terminal constraint of chapter 8: ellipsoid (the last predicted "
                        "error in the robustly invariant set E_P once the target is within reach; "
                        f"docs/terminal-set.md) or none (default: the {source} "
                        "planner.terminal, else none)")


def plant_of(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """``scenario`` with the plant options of :func:`add_plant_arguments` applied."""
    s = with_plant(scenario, args.plant, args.aircraft, args.wind, args.turbulence)
    if getattr(args, "fit_aircraft", False):
        if s.plant.model != "jsbsim":
            raise ValueError("--fit-aircraft: expected with --plant jsbsim (or plant.model "
                             "jsbsim in the scenario)")
        from .flight_envelope import aircraft_layout

        w = s.wind
        s = aircraft_layout(s, s.plant.aircraft, (w.speed_mps, w.from_deg), w.turbulence)
    return s


def build_parser() -> argparse.ArgumentParser:
    """The ``uav-mpc`` argument parser with every installed sub-command."""
    parser = argparse.ArgumentParser(
        prog="uav-mpc", description="Robust model-predictive mission planning for UAVs "
        "(Jardine, RMC 2015): headless missions, the ROS 2 stack, campaigns, benchmarks.")
    sub = parser.add_subparsers(dest="command", required=True)
    found = {ep.name: ep for ep in entry_points(group=PLUGIN_GROUP)}
    for name in COMMANDS + tuple(sorted(set(found) - set(COMMANDS))):
        if name in found:
            found[name].load()(sub)
        elif name in PLUGINS:
            _missing(sub, name, PLUGINS[name])
        else:
            importlib.import_module(name).register(sub)
    return parser


def _missing(sub, name: str, provider: str) -> None:
    """A sub-command whose package is not installed: it fails with a message saying so."""

    def run(args) -> int:
        raise FileNotFoundError(f"`uav-mpc {name}` needs {provider}, which is not installed "
                                "(run `make setup`)")

    p = sub.add_parser(name, help=f"(not installed: needs {provider})", add_help=False)
    p.add_argument("rest", nargs=argparse.REMAINDER)
    p.set_defaults(func=run)


def main(argv: list[str] | None = None) -> int:
    """Run ``uav-mpc`` with ``argv`` (default: sys.argv); the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ScenarioError, ValueError, FileNotFoundError) as exc:
        print(f"uav-mpc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
