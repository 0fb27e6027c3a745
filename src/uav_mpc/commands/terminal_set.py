"""``uav-mpc terminal-set SCENARIO [--mode M] --json FILE``: the terminal set of chapter 8.

Computes the largest robustly invariant ellipsoid E_P around the scenario's target (moved when
it does not fit between the ranges, chapter 10), writes it with the matrices that check it,
prints the exact certificate in one line and draws its position projection.
"""

from __future__ import annotations

import json
from pathlib import Path


def register(sub) -> None:
    """Add the ``terminal-set`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import mode_name

    p = sub.add_parser("terminal-set", help="compute and certify the terminal set E_P (chapter 8)",
                       description="The largest robustly positively invariant ellipsoid "
                                   "{e : e' Pi e <= 1} under K_cl around the target, inside the "
                                   "input, speed and range constraints; JSON, certificate, figure "
                                   "(docs/terminal-set.md).")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--mode", type=mode_name,
                   help="planner mode (default: the scenario's planner.mode); the set is the same "
                        "for the three modes, the mode decides how the planner imposes it")
    p.add_argument("--json", required=True, metavar="FILE", help="where to write the set")
    p.add_argument("--figure", metavar="PNG",
                   help="the set's position projection over the target and the ranges "
                        "(default: FILE with the suffix .png)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc terminal-set`` with the parsed ``args``; the exit status."""
    from ..scenario import load_scenario
    from ..terminal import terminal_set_of_scenario
    from ..terminal_plot import plot_terminal_set

    scenario = load_scenario(args.scenario)
    mode = args.mode or scenario.planner.mode
    ts = terminal_set_of_scenario(scenario)
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(ts.as_json(mode), indent=1) + "\n")
    figure = Path(args.figure) if args.figure else out.with_suffix(".png")
    plot_terminal_set(ts, scenario, figure)
    for note in ts.notes:
        print(note)
    if ts.certificate is not None:
        scope = "" if ts.Pi is not None else f"the set of {ts.w_scale_max:.4f} W: "
        print(scope + ts.certificate.line())
    print(f"wrote {out}, {figure}")
    return 0
