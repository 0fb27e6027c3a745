"""How fast an aircraft flies in steep turns: the measurement behind ESCAPE_AIRSPEED_GAIN_MPS.

Flies the aircraft (JSBSim, the autopilot, the envelope measured at the planner's dt) from
level flight at each start airspeed into a turn at a fraction of its bank limit with the
tangential command 0, as the safety filter's escape turns are commanded, for 16 s in light
turbulence (seeds 0..K-1, steady wind 0 or 8 m/s from 45 deg x seed), and prints the largest
airspeed (ground velocity less the steady wind: what the turn's radius depends on) above the
start's, and the start plus it. The filter certifies each escape up to
max(s, speed_min + ESCAPE_AIRSPEED_FLOOR_MPS) + ESCAPE_AIRSPEED_GAIN_MPS
(:meth:`uav_mpc.planners.safety.Escapes.fastest`), printed beside it:

    .venv/bin/python tools/turn_airspeed.py --aircraft J3Cub --seeds 8
"""

import argparse

import numpy as np

from uav_mpc.assumptions import ESCAPE_AIRSPEED_FLOOR_MPS, ESCAPE_AIRSPEED_GAIN_MPS
from uav_mpc.flight_envelope import _along, _plant, measure_envelope
from uav_mpc.scenario import Wind


def main() -> None:
    """Print the airspeed gained in turns, per bank fraction and start airspeed."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", default="J3Cub")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--dt", type=float, default=0.5)
    args = ap.parse_args()
    env = measure_envelope(args.aircraft, dt=args.dt)
    limits = env.plant_arguments()
    starts = [env.speed_min + d for d in (0.0, 3.0, 5.8, 9.8, 13.8)]
    for fraction in (0.8, 1.0):
        for start in starts:
            gains = []
            for seed in range(args.seeds):
                wind = Wind(8.0 * (seed % 2), 45.0 * seed).velocity
                plant = _plant(args.aircraft, start, wind, "light", seed, **limits)
                v0 = float(np.hypot(*(plant.velocity - wind)))
                most = 0.0
                for _ in range(int(16.0 / args.dt)):
                    plant.step(_along(plant, 0.0, fraction * env.accel_normal_max), args.dt)
                    most = max(most, float(np.hypot(*(plant.velocity - wind))) - v0)
                gains.append(most)
            certified = min(max(start, env.speed_min + ESCAPE_AIRSPEED_FLOOR_MPS)
                            + ESCAPE_AIRSPEED_GAIN_MPS, env.speed_max)
            most = max(gains)
            print(f"bank fraction {fraction:.1f}  start {start:5.1f} m/s  gain max {most:4.2f} "
                  f"mean {np.mean(gains):4.2f}  reached {start + most:5.1f}  certified up to "
                  f"{certified:5.1f}", flush=True)


if __name__ == "__main__":
    main()
