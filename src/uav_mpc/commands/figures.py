"""``uav-mpc figures --out DIR``: our versions of the thesis's figures of chapters 5-7."""

from __future__ import annotations

from pathlib import Path

from ..scenarios import scenario_dir

DEFAULT_SCENARIOS = scenario_dir()


def register(sub) -> None:
    """Add the ``figures`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    p = sub.add_parser("figures", help="regenerate the thesis's figures (chapters 5-7) as PNGs",
                       description="Fly the thesis missions and write fig5.2.png ... fig7.5.png "
                                   "into --out (Figs 7.6-7.7 come from `uav-mpc bench --plot`).")
    p.add_argument("--out", required=True, help="output directory (created)")
    p.add_argument("--scenarios", default=str(DEFAULT_SCENARIOS),
                   help="folder with thesis-5.1/6.1/6.2/7.1 and head-on-0/30/45 .yaml "
                        "(default: %(default)s)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``uav-mpc figures`` with the parsed ``args``; the exit status."""
    from ..figures import make_figures

    folder = Path(args.scenarios)
    if not folder.is_dir():
        raise FileNotFoundError(f"--scenarios: no such folder {folder}")
    for path in make_figures(folder, Path(args.out)):
        print(path)
    return 0
