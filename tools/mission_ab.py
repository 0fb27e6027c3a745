"""Whole headless JSBSim missions of this tree against another revision's, alternated, one process.

Exports ``src/uav_mpc`` of ``--base`` as ``uav_mpc_base`` (:func:`step_ab.export_base`), fits
the scenario to the aircraft as ``uav-mpc simulate --plant jsbsim --aircraft A --fit-aircraft
--wind S,D --turbulence T`` does (the envelope measured before, outside the timing, as
``bench.mission_real_time``), flies one mission per code of each mode after a warm-up one
(numba's cache of the base's compiled code), then ``--rounds`` rounds, the codes' order swapped
every round: so both meet the same load of a shared machine. Prints each mission's real-time
factor (mission time over wall time and over the process's CPU time), then per mode and code
the median and the worst, the median of the per-round ratios this tree / base, and whether
every trajectory is identical (every column but the ``*_ms`` timings). Without a time budget
by default (minmax's deadline steps would be the machine's load, not the code's); ``--budget``
keeps the scenario's:

    taskset -c 1 .venv/bin/python tools/mission_ab.py --base 492c20f --rounds 3
"""

import importlib
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from step_ab import CODES, ab_parser, digest, export_base

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = ab_parser(__doc__)
    parser.add_argument("--scenario", default=str(ROOT / "scenarios" / "thesis-7.1.yaml"))
    parser.add_argument("--modes", default="minmax,nominal,closed_loop")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--aircraft", default="J3Cub")
    parser.add_argument("--wind", default="8,135", help="SPEED,FROM_DEG")
    parser.add_argument("--turbulence", default="light")
    parser.add_argument("--budget", action="store_true", help="keep the scenario's time budget")
    args = parser.parse_args()
    modes = args.modes.split(",")
    wind = tuple(float(w) for w in args.wind.split(","))
    overrides = {} if args.budget else {"time_budget": 1e6}
    with tempfile.TemporaryDirectory() as tmp:
        export_base(args.base, Path(tmp))
        sys.path.insert(0, tmp)
        codes = {}
        for name in CODES:
            sc = importlib.import_module(f"{name}.scenario")
            fe = importlib.import_module(f"{name}.flight_envelope")
            s = sc.with_plant(sc.load_scenario(args.scenario), "jsbsim", args.aircraft, wind,
                              args.turbulence)
            s = fe.aircraft_layout(s, args.aircraft, wind, args.turbulence)
            fe.scenario_envelope(s)
            codes[name] = (importlib.import_module(f"{name}.simulation").simulate, s)
        for mode in modes:  # warm-up: the compiled code, first imports
            for simulate, s in codes.values():
                simulate(s, mode=mode, **overrides)
        factors = {(m, n): [] for m in modes for n in CODES}
        digests: dict[tuple[str, str], set[str]] = {(m, n): set() for m in modes for n in CODES}
        for r in range(args.rounds):
            for mode in modes:
                for name in (CODES if r % 2 == 0 else CODES[::-1]):
                    simulate, s = codes[name]
                    t0, c0 = time.perf_counter(), time.process_time()
                    log = simulate(s, mode=mode, **overrides)
                    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                    factors[mode, name].append((log.time_s / wall, log.time_s / cpu))
                    digests[mode, name].add(digest(log.trajectory))
                print(f"round {r} {mode:11s} " + "  ".join(
                    f"{n}: {factors[mode, n][-1][0]:.1f}x wall, {factors[mode, n][-1][1]:.1f}x "
                    "cpu" for n in CODES), flush=True)
    print(f"x real time (median / worst of {args.rounds}), wall and CPU time:")
    for mode in modes:
        f = {n: np.array(factors[mode, n]) for n in CODES}
        for name, label in zip(CODES, (f"base ({args.base})", "this tree")):
            print(f"  {mode:11s} {label:18s} wall {np.median(f[name][:, 0]):6.1f} / "
                  f"{f[name][:, 0].min():6.1f}   cpu {np.median(f[name][:, 1]):6.1f} / "
                  f"{f[name][:, 1].min():6.1f}")
        ratio = f["uav_mpc"] / f["uav_mpc_base"]
        same = digests[mode, "uav_mpc"] == digests[mode, "uav_mpc_base"]
        print(f"  {mode:11s} this tree / base, median of rounds: wall "
              f"{np.median(ratio[:, 0]):.3f}, cpu {np.median(ratio[:, 1]):.3f}; trajectories "
              + ("identical" if same else "differ") + f" ({len(digests[mode, 'uav_mpc'])} "
              "distinct)")


if __name__ == "__main__":
    main()
