"""The JSBSim plant of this tree against another revision's: the same commands, alternated.

Exports ``src/uav_mpc`` of ``--base`` as ``uav_mpc_base`` (:func:`step_ab.export_base`) and,
per aircraft, builds one plant of each code at the same start (30 m/s east, wind 8 m/s from
135 deg, light turbulence, the same seed), then flies both through ``--steps`` sample periods
(0.2 s) of the same random admissible commands (normal part up to the bank limit's, tangential
+/- 0.5 m/s^2), in blocks of 10 steps whose order swaps every block: both meet the same load of
a shared machine. Each block is timed with the process's CPU clock. Prints per aircraft the
median and p90 of the per-block step time (ms a sample step) per code, the median of the
per-block ratios this tree / base, and whether every state the plant reports (position,
velocity, heading, roll, airspeed, altitude) is identical to the bit after every step:

    taskset -c 1 .venv/bin/python tools/plant_ab.py --base 7827492 --steps 600
"""

import importlib
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from step_ab import CODES, ab_parser, export_base


def state(plant) -> tuple:
    """Every state the plant interface reports, as floats."""
    return (*plant.position, *plant.velocity, plant.heading, plant.roll_deg, plant.airspeed_mps,
            plant.altitude_m)


def main() -> None:
    parser = ab_parser(__doc__)
    parser.add_argument("--aircraft", default="J3Cub,c172x")
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    dt, block = 0.2, 10
    with tempfile.TemporaryDirectory() as tmp:
        export_base(args.base, Path(tmp))
        sys.path.insert(0, tmp)
        for aircraft in args.aircraft.split(","):
            speed = {"c172x": 45.0}.get(aircraft, 30.0)
            wind = 8.0 * np.array([-math.sin(math.radians(135)), -math.cos(math.radians(135))])
            plants = {}
            for name in CODES:
                mod = importlib.import_module(f"{name}.jsbsim_plant")
                plants[name] = mod.JsbsimPlant(aircraft, np.zeros(2), np.array([speed, 0.0]),
                                               wind=wind, turbulence="light", seed=args.seed,
                                               speed_range=(0.8 * speed, 1.3 * speed))
            rng = np.random.default_rng(args.seed)
            a_n = 9.81 * math.tan(math.radians(40))
            times = {n: [] for n in CODES}
            same = True
            for b in range(args.steps // block):
                cmds = [(rng.uniform(-a_n, a_n), rng.uniform(-0.5, 0.5)) for _ in range(block)]
                states = {}
                for name in (CODES if b % 2 == 0 else CODES[::-1]):
                    plant, flown = plants[name], []
                    c0 = time.process_time()
                    for normal, tangential in cmds:
                        v = plant.velocity
                        t = v / max(float(np.hypot(*v)), 1e-9)
                        plant.step(tangential * t + normal * np.array([-t[1], t[0]]), dt)
                        flown.append(state(plant))
                    times[name].append((time.process_time() - c0) / block)
                    states[name] = flown
                same = same and states[CODES[0]] == states[CODES[1]]
            f = {n: 1e3 * np.array(times[n]) for n in CODES}
            for name, label in zip(CODES, (f"base ({args.base})", "this tree")):
                print(f"{aircraft:7s} {label:18s} ms a sample step: median "
                      f"{np.median(f[name]):.3f}, p90 {np.percentile(f[name], 90):.3f}")
            print(f"{aircraft:7s} this tree / base, median of blocks: "
                  f"{np.median(f['uav_mpc'] / f['uav_mpc_base']):.3f}; states "
                  + ("identical to the bit" if same else "DIFFER"), flush=True)


if __name__ == "__main__":
    main()
