"""``uav-mpc envelope --aircraft NAME [--wind SPEED,FROM_DEG] [--turbulence L] [--json FILE]``.

Measure a JSBSim aircraft's envelope and the tracking error of its autopilot, and print the
scenario's ``uav`` block and the ``planner.disturbance_bound`` that cover it.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import yaml

from ..assumptions import BANK_LIMIT_DEG, ENVELOPE_FLIGHT_S
from ..flight_envelope import AircraftEnvelope, measure_envelope
from ..scenario import DEFAULT_AIRCRAFT, TURBULENCE_LEVELS


def register(sub) -> None:
    """Add the ``envelope`` sub-command to the ``uav-mpc`` sub-parsers ``sub``."""
    from ..cli import positive_float, positive_seconds, wind

    p = sub.add_parser(
        "envelope", help="measure a JSBSim aircraft's envelope and the disturbance bound",
        description="Trim a JSBSim aircraft, measure its envelope (airspeeds, bank-limited "
                    "normal acceleration, thrust and drag, roll lag), fly random admissible "
                    "commands in the wind and turbulence and measure the per-step tracking error "
                    "w = dv/dt - u; print the scenario uav block and planner.disturbance_bound "
                    "that cover it (docs/aircraft.md).")
    p.add_argument("--aircraft", default=DEFAULT_AIRCRAFT,
                   help=f"JSBSim aircraft name (default: {DEFAULT_AIRCRAFT})")
    p.add_argument("--wind", type=wind, default=(0.0, 0.0), metavar="SPEED,FROM_DEG",
                   help="steady wind of the random flight (m/s, deg; default: none)")
    p.add_argument("--turbulence", choices=TURBULENCE_LEVELS, default="none",
                   help="turbulence of the random flight (default: none)")
    p.add_argument("--dt", type=positive_float, default=0.2,
                   help="the planner's sample period the commands are held for (s; default 0.2)")
    p.add_argument("--bank-limit", type=positive_float, default=BANK_LIMIT_DEG, metavar="DEG",
                   help=f"the autopilot's bank limit (default: {BANK_LIMIT_DEG:g})")
    p.add_argument("--flight", type=positive_seconds, default=ENVELOPE_FLIGHT_S, metavar="S",
                   help=f"seconds of random commands (default: {ENVELOPE_FLIGHT_S:g})")
    p.add_argument("--measurement-std", type=float, default=0.0, metavar="M",
                   help="noise of the position fixes (m) of the estimator on whose track the "
                        "second random flight's commands are made, as a mission's noise."
                        "measurement_std (default: 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random commands")
    p.add_argument("--json", metavar="FILE", help="also write the measurement as JSON")
    p.set_defaults(func=run)


def table(env: AircraftEnvelope) -> str:
    """The Markdown table: what the aircraft can do against what the thesis assumed."""
    rows = [
        ("least airspeed (m/s)", "0 (hover)", f"{env.speed_min:.1f} (level trim "
         f"{env.trim_speed_min:g}, x sqrt(1/cos bank) x margin)"),
        ("most airspeed (m/s)", "60", f"{env.speed_max:.1f} (fastest level trim)"),
        ("cruise (m/s)", "20 (start)", f"{env.cruise:.1f} (throttle {env.throttle_trim:.2f})"),
        ("normal acceleration (m/s^2)", "20 per axis",
         f"{env.accel_normal_max:.2f} at {env.bank_limit_deg:g} deg bank (flown "
         f"{env.accel_normal_flown:.2f}, {env.height_lost_m:.1f} m of height lost)"),
        ("forward acceleration (m/s^2)", "20", f"{env.accel_forward_max:.2f} (full throttle)"),
        ("braking (m/s^2)", "20", f"{env.accel_brake_max:.2f} (idle)"),
        ("command rate (m/s^3)", "unlimited", f"{env.jerk_max:g} (roll lag 63 % in "
         f"{env.roll_time_constant_s:.1f} s)"),
        ("disturbance (m/s^2 per axis)", "3 (box, thesis-7.1)",
         f"tracking error RMS {env.tracking_rms:.2f}, p99 {env.tracking_p99:.2f}, max "
         f"{env.tracking_max:.2f} -> bound {env.disturbance_bound:g}"),
    ]
    turbulence = "no" if env.turbulence == "none" else env.turbulence
    lines = ["| | thesis's UAV | " + f"{env.aircraft} (wind {env.wind_mps:g} m/s, "
             f"{turbulence} turbulence, dt {env.dt:g} s) |", "|---|---|---|"]
    return "\n".join(lines + [f"| {a} | {b} | {c} |" for a, b, c in rows])


def run(args) -> int:
    """Run ``uav-mpc envelope`` with the parsed ``args``; the exit status."""
    env = measure_envelope(args.aircraft, args.dt, args.wind[0], args.turbulence, args.seed,
                           bank_limit_deg=args.bank_limit, flight_s=args.flight,
                           wind_from_deg=args.wind[1], measurement_std=args.measurement_std)
    print(table(env))
    print()
    print("# scenario keys that fly this aircraft (plant: {model: jsbsim, aircraft: "
          f"{env.aircraft}}}):")
    print(yaml.safe_dump({"uav": env.uav_block(),
                          "planner": {"disturbance_bound": env.disturbance_bound}},
                         sort_keys=False).rstrip())
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(dataclasses.asdict(env), indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0
