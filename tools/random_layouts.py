"""Stress the planners on random mission layouts (not the thesis's).

How often do they enter a range?

    .venv/bin/python tools/random_layouts.py --mode closed_loop --layouts 30 --seed 7 \
        [--measurement-noise]

Each layout takes thesis-7.1 and redraws the target, the start (2.5-3.5 km away), dt, N, the
deflection, and 3-8 platforms (layer, range 150-400 m, static or pursuing at 15-20 m/s,
buffer 0 or 25 m) placed inside their layer's radius; layouts the loader rejects (start or
target inside a range) are skipped. Prints one line per layout and a tally. Layouts are
written to --keep DIR if given, to re-fly one with ``uav-mpc simulate``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from uav_mpc.mission import summarise
from uav_mpc.scenario import ScenarioError, parse_scenario
from uav_mpc.simulation import simulate

BASE = Path(__file__).resolve().parents[1] / "scenarios" / "thesis-7.1.yaml"


def random_layout(rng: np.random.Generator, mode: str, measurement_noise: bool) -> dict:
    d = yaml.safe_load(BASE.read_text())
    d["name"] = "random-layout"
    d["planner"].update(
        mode=mode,
        dt=float(rng.choice([0.2, 0.5])),
        horizon=int(rng.choice([8, 10, 15])),
        deflection_deg=float(rng.choice([0.0, 30.0])),
    )
    target = rng.uniform(2000, 4000, 2)
    d["target"]["position"] = target.tolist()
    d["uav"]["position"] = (
        target + rng.uniform(-3500, -2500, 2) * rng.choice([-1, 1], 2)
    ).tolist()
    radii = d["defence_layers"]
    d["enemies"] = []
    for j in range(int(rng.integers(3, 9))):
        layer = int(rng.integers(1, len(radii) + 1))
        d["enemies"].append(
            dict(
                id=f"e{j}",
                position=(target + rng.uniform(-1, 1, 2) * radii[layer - 1]).tolist(),
                range=float(rng.uniform(150, 400)),
                layer=layer,
                speed_max=float(rng.choice([0, 15, 20])),
                buffer=float(rng.choice([0, 25])),
            )
        )
    d["noise"] = dict(process_std=float(rng.choice([0, 1])), process_bound=3.0,
                      measurement_std=float(rng.choice([0, 2])) if measurement_noise else 0.0)
    d["max_time"] = 300.0
    return d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", default="closed_loop", choices=("nominal", "closed_loop", "minmax"))
    ap.add_argument("--layouts", type=int, default=30)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--measurement-noise", action="store_true", help="also draw 2 m GPS noise")
    ap.add_argument("--keep", type=Path, help="write each layout's YAML here")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    flown = violating = reached = 0
    for i in range(args.layouts):
        d = random_layout(rng, args.mode, args.measurement_noise)
        try:
            s = parse_scenario(d, f"layout {i}")
        except ScenarioError:
            continue
        if args.keep:
            args.keep.mkdir(parents=True, exist_ok=True)
            (args.keep / f"layout-{i}.yaml").write_text(yaml.safe_dump(d))
        sm = summarise(simulate(s))
        flown += 1
        reached += sm["reached_target"]
        violating += sm["violation_steps"] > 0
        print(
            f"layout {i:3d}: dt {s.planner.dt} N {s.planner.horizon:2d} "
            f"platforms {len(s.enemies)}  "
            f"reached {sm['reached_target']!s:5}  min clearance {sm['min_clearance_m']:8.1f} m  "
            f"violation steps {sm['violation_steps']:3d}  relaxed {sm['relaxed_steps']:3d}",
            flush=True,
        )
    print(
        f"{args.mode}: {flown} layouts flown, {reached} reached the target, "
        f"{violating} entered a range"
    )


if __name__ == "__main__":
    main()
