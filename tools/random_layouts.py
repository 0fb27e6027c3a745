"""Stress the planners on random mission layouts (not the thesis's): does any run enter a range?

    .venv/bin/python tools/random_layouts.py --kind dense --layouts 30 --seed 7 \\
        --modes nominal,closed_loop,minmax --jobs 2 [--keep DIR]

Layouts as issue 9 draws them: the target 2-4 km from the origin, the start 2.5-3.5 km from it;
4-9 platforms (range 150-400 m, buffer 0 or 25 m) in random activation layers, 2-6 of them
pursuing at 10-25 m/s (``moderate``) or 10-35 m/s (``dense``); at least 250 m (``moderate``) or
120 m (``dense``) of open corridor between any two ranges+buffers, and start and target at least
that far outside every range; dt 0.2 or 0.5 s, N 8-20, deflection 0 or 30 deg, process noise
0-2 m/s^2 within a 3 m/s^2 bound, GPS noise 0-3 m. Prints one line per run and, per mode, the
runs entering a range, the worst clearance, the reach fraction, the end reasons and the per-step
solve time (p99 over all steps, max). Layouts are written to --keep DIR if given, to re-fly one with
``uav-mpc simulate``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one BLAS thread per run: --jobs parallelises (12x faster under load)

import argparse
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

from uav_mpc.mission import summarise
from uav_mpc.scenario import parse_scenario
from uav_mpc.simulation import simulate

BASE = Path(__file__).resolve().parents[1] / "scenarios" / "thesis-7.1.yaml"
KINDS = {"moderate": dict(corridor=250.0, pursuer_speed=25.0), "dense": dict(corridor=120.0, pursuer_speed=35.0)}


def draw_layout(rng: np.random.Generator, kind: str) -> dict:
    """One random scenario document of ``kind`` (moderate | dense), valid for parse_scenario."""
    corridor, vmax = KINDS[kind]["corridor"], KINDS[kind]["pursuer_speed"]
    while True:
        d = yaml.safe_load(BASE.read_text())
        d["name"] = f"random-{kind}"
        d["planner"].update(dt=float(rng.choice([0.2, 0.5])), horizon=int(rng.integers(8, 21)),
                            deflection_deg=float(rng.choice([0.0, 30.0])))
        target = rng.uniform(2000, 4000, 2)
        ang = rng.uniform(-np.pi, np.pi)
        start = target + rng.uniform(2500, 3500) * np.array([np.cos(ang), np.sin(ang)])
        d["target"]["position"], d["uav"]["position"] = target.tolist(), start.tolist()
        d["uav"]["velocity"] = (20.0 * (target - start) / np.linalg.norm(target - start)).tolist()
        radii = d["defence_layers"]
        count = int(rng.integers(4, 10))
        pursuers = int(rng.integers(2, min(6, count) + 1))
        placed: list[tuple[np.ndarray, float]] = []
        d["enemies"] = []
        for j in range(count):
            layer = int(rng.integers(1, len(radii) + 1))
            rng_m, buf = float(rng.uniform(150, 400)), float(rng.choice([0.0, 25.0]))
            for _ in range(200):
                r = radii[layer - 1] * np.sqrt(rng.uniform(0.05, 1.0))
                a = rng.uniform(-np.pi, np.pi)
                c = target + r * np.array([np.cos(a), np.sin(a)])
                clear = [np.linalg.norm(c - q) - rq - rng_m - buf for q, rq in placed]
                if (min(clear, default=np.inf) >= corridor and np.linalg.norm(c - start) >= rng_m + buf + corridor
                        and np.linalg.norm(c - target) >= rng_m + buf + corridor):
                    break
            else:
                continue
            placed.append((c, rng_m + buf))
            speed = float(rng.uniform(10.0, vmax)) if j < pursuers else 0.0
            d["enemies"].append(dict(id=f"e{j}", position=c.tolist(), range=rng_m, layer=layer,
                                     speed_max=speed, buffer=buf))
        if len(d["enemies"]) >= 4 and sum(e["speed_max"] > 0 for e in d["enemies"]) >= 2:
            break
    d["noise"] = dict(process_std=float(rng.uniform(0, 2)), process_bound=3.0,
                      measurement_std=float(rng.uniform(0, 3)))
    d["seed"] = int(rng.integers(0, 2**31))
    d["max_time"] = 300.0
    return d


def fly(job: tuple[int, str, dict]) -> dict:
    i, mode, d = job
    log = simulate(parse_scenario(d, f"layout {i}"), mode=mode)
    sm = summarise(log)
    ms = np.array([r["solve_ms"] for r in log.trajectory[:-1]], float)
    return dict(layout=i, mode=mode, dt=d["planner"]["dt"], N=d["planner"]["horizon"], platforms=len(d["enemies"]),
                reached=sm["reached_target"], clearance=sm["min_clearance_m"], violations=sm["violation_steps"],
                relaxed=sm["relaxed_steps"], fallback=sm["fallback_steps"], end_reason=sm["end_reason"],
                p99=float(np.percentile(ms, 99)), max=float(ms.max()), ms=ms)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", default="moderate", choices=tuple(KINDS))
    ap.add_argument("--modes", default="nominal,closed_loop,minmax")
    ap.add_argument("--layouts", type=int, default=30)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--keep", type=Path, help="write each layout's YAML here")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    modes = args.modes.split(",")
    layouts = [draw_layout(rng, args.kind) for _ in range(args.layouts)]
    if args.keep:
        args.keep.mkdir(parents=True, exist_ok=True)
        for i, d in enumerate(layouts):
            (args.keep / f"layout-{i}.yaml").write_text(yaml.safe_dump(d))
    jobs = [(i, m, d) for i, d in enumerate(layouts) for m in modes]
    rows = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for r in pool.map(fly, jobs):
            rows.append(r)
            print(f"layout {r['layout']:3d} {r['mode']:11s} dt {r['dt']} N {r['N']:2d} platforms {r['platforms']}  "
                  f"reached {r['reached']!s:5}  min clearance {r['clearance']:8.1f} m  violation steps "
                  f"{r['violations']:3d}  relaxed {r['relaxed']:3d}  fallback {r['fallback']:3d}  "
                  f"{r['end_reason']:14s} solve p99 {r['p99']:6.1f} ms max {r['max']:6.1f} ms", flush=True)
    print(f"\n| {args.kind} ({args.layouts} layouts, seed {args.seed}) | runs entering a range | worst clearance (m) "
          "| reached | end reasons | solve_ms p99 / max |\n|---|---|---|---|---|---|")
    for m in modes:
        mine = [r for r in rows if r["mode"] == m]
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(Counter(r["end_reason"] for r in mine).items()))
        print(f"| {m} | {sum(r['violations'] > 0 for r in mine)} | {min(r['clearance'] for r in mine):.1f} | "
              f"{sum(r['reached'] for r in mine)}/{len(mine)} | {reasons} | "
              f"{np.percentile(np.concatenate([r['ms'] for r in mine]), 99):.1f} / {max(r['max'] for r in mine):.1f} |")


if __name__ == "__main__":
    main()
