"""The lockstep stack's real-time factor, this tree's ROS packages against another revision's,
alternated.

Exports the ROS packages (``uav_mpc_ros``, ``sim_pkg``, ``enemy_pkg``, ``planner_pkg``,
``uav_mpc_bringup``) of ``--base`` with ``git archive`` and flies ``uav-mpc launch SCENARIO
--mode MODE --record DIR [EXTRA...]`` once with them first on ``PYTHONPATH`` (the node
executables run ``python -m <package>.<node>``, so the launcher and every node run the base's
code; the core ``src/`` is this tree's for both) and once with this tree's installed packages
(or ``--head``'s, exported alike), the order swapped every round, so both meet the same load of
a shared machine. Prints each run's ``real_time_factor`` (summary.json: step 0's status to the
last), the same without step 0 (which waits for the nodes' first plan), its violation steps and
end, then per mode and code the median and the worst, and the median of the per-round ratios
this tree / base:

    nice .venv/bin/python tools/stack_ab.py --base a5266b0 --rounds 3 -- --plant jsbsim \
        --aircraft J3Cub --fit-aircraft --wind 8,135 --turbulence light
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from step_timeline import first_sent

from uav_mpc_ros import interfaces as ifc

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("uav_mpc_ros", "sim_pkg", "enemy_pkg", "planner_pkg", "uav_mpc_bringup")
CODES = ("this", "base")


def export(base: str, into: Path) -> str:
    """The ROS packages of revision ``base`` under ``into``; their PYTHONPATH."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", base, *PACKAGES],
                             check=True, capture_output=True).stdout
    into.mkdir(parents=True)
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return os.pathsep.join(str(into / p) for p in PACKAGES)


def fly(scenario: str, mode: str, out: Path, extra: list[str], pythonpath: str | None
        ) -> dict:
    """One ``uav-mpc launch``; its summary and the real-time factor without step 0."""
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    subprocess.run([str(Path(sys.prefix) / "bin" / "uav-mpc"), "launch", scenario, "--mode", mode,
                    "--record", str(out), *extra], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    summary = json.loads((out / "summary.json").read_text())
    dt, sent = first_sent(out / "recording.mcap")
    status = sorted(sent[ifc.MISSION].values())
    summary["rtf_after_step0"] = (len(status) - 2) * dt / ((status[-1] - status[1]) * 1e-9)
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for flag, default, text in (
            ("--base", "main", "the git revision whose ROS packages to compare against"),
            ("--scenario", str(ROOT / "scenarios" / "thesis-7.1.yaml"), "the mission"),
            ("--modes", "minmax,nominal,closed_loop", "planner modes, comma-separated"),
            ("--out", "out/stack-ab", "each run's recording and outputs go under it")):
        parser.add_argument(flag, default=default, help=text)
    parser.add_argument("--head", help="fly this revision's ROS packages (exported as the "
                        "base's) instead of the installed ones")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each code and mode")
    parser.add_argument("extra", nargs="*", help="more arguments of uav-mpc launch (after --)")
    args = parser.parse_args()
    args.out = Path(args.out)
    modes = args.modes.split(",")
    rows: dict[tuple[str, str], list[dict]] = {(m, c): [] for m in modes for c in CODES}
    with tempfile.TemporaryDirectory() as tmp:
        paths = {"base": export(args.base, Path(tmp) / "base"),
                 "this": None if args.head is None else export(args.head, Path(tmp) / "head")}
        for r in range(args.rounds):
            for mode in modes:
                for code in (CODES if r % 2 == 0 else CODES[::-1]):
                    s = fly(args.scenario, mode, args.out / f"{mode}-{code}-{r}", args.extra,
                            paths[code])
                    rows[mode, code].append(s)
                    print(f"round {r} {mode:<11} {code:<4} rtf {s['real_time_factor']:6.1f}x  "
                          f"after step 0 {s['rtf_after_step0']:6.1f}x  violation steps "
                          f"{s['violation_steps']}  {s['end_reason']}  load "
                          f"{os.getloadavg()[0]:.1f}", flush=True)
    for mode in modes:
        for key in ("real_time_factor", "rtf_after_step0"):
            ratios = [t[key] / b[key] for t, b in zip(rows[mode, "this"], rows[mode, "base"])]
            cells = "  ".join(
                f"{c} median {np.median([s[key] for s in rows[mode, c]]):5.1f}x "
                f"worst {min(s[key] for s in rows[mode, c]):5.1f}x" for c in CODES)
            print(f"{mode:<11} {key:<16} {cells}  this/base median {np.median(ratios):.2f}")


if __name__ == "__main__":
    main()
