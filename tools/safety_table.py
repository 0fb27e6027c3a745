"""Issue 9's table on random layouts: runs entering a range, worst clearance, reach, end reasons.

    .venv/bin/python tools/safety_table.py --kind dense --layouts 20 --seed 2026 --jobs 2

Layouts from :func:`uav_mpc.layouts.draw_layouts` (not tuned for), every mode on each. Prints one
line per run and a Markdown row per mode; solve_ms p99 is over all steps of that mode's runs.
(A stopgap until ``uav-mpc stress`` lands: it writes the same numbers as stress.csv.)
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one BLAS thread per run, --jobs runs in parallel

import argparse  # noqa: E402
from collections import Counter  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402

from uav_mpc.layouts import draw_layouts  # noqa: E402
from uav_mpc.mission import summarise  # noqa: E402
from uav_mpc.simulation import simulate  # noqa: E402


def fly(job) -> dict:
    i, mode, s = job
    log = simulate(s, mode=mode)
    sm = summarise(log)
    ms = np.array([r["solve_ms"] for r in log.trajectory[:-1]], float)
    return dict(
        layout=i,
        mode=mode,
        reached=sm["reached_target"],
        clearance=sm["min_clearance_m"],
        violations=sm["violation_steps"],
        relaxed=sm["relaxed_steps"],
        fallback=sm["fallback_steps"],
        end_reason=sm["end_reason"],
        ms=ms,
        dt=s.planner.dt,
        N=s.planner.horizon,
        platforms=len(s.enemies),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", default="moderate", choices=("moderate", "dense"))
    ap.add_argument("--modes", default="nominal,closed_loop,minmax")
    ap.add_argument("--layouts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    modes = args.modes.split(",")
    jobs = [
        (i, m, s)
        for i, s in enumerate(draw_layouts(args.layouts, args.seed, args.kind))
        for m in modes
    ]
    rows = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for r in pool.map(fly, jobs):
            rows.append(r)
            print(
                f"layout {r['layout']:3d} {r['mode']:11s} dt {r['dt']} N {r['N']:2d} "
                f"platforms {r['platforms']} reached {r['reached']!s:5} "
                f"min clearance {r['clearance']:8.1f} m violation steps {r['violations']:3d} "
                f"relaxed {r['relaxed']:3d} fallback {r['fallback']:3d} {r['end_reason']:14s} "
                f"solve p99 {np.percentile(r['ms'], 99):6.1f} ms max {r['ms'].max():6.1f} ms",
                flush=True,
            )
    print(
        f"\n| {args.kind} ({args.layouts} layouts, seed {args.seed}) | runs entering a range "
        "| worst clearance (m) | reached | end reasons | solve_ms p99 / max |\n"
        "|---|---|---|---|---|---|"
    )
    for m in modes:
        mine = [r for r in rows if r["mode"] == m]
        reasons = ", ".join(
            f"{k} {v}" for k, v in sorted(Counter(r["end_reason"] for r in mine).items())
        )
        ms = np.concatenate([r["ms"] for r in mine])
        print(
            f"| {m} | {sum(r['violations'] > 0 for r in mine)} | "
            f"{min(r['clearance'] for r in mine):.1f} | "
            f"{sum(r['reached'] for r in mine)}/{len(mine)} | {reasons} | "
            f"{np.percentile(ms, 99):.1f} / {ms.max():.1f} |"
        )


if __name__ == "__main__":
    main()
