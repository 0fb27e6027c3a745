"""Step-time benchmark of the planners against the thesis's way of solving them.

States: one flight of a thesis mission (thesis-7.1 by default) in its own mode and horizon;
every (estimate, observed platforms) pair the planner was given is recorded and ``count`` of
them, evenly spaced along the flight, are replayed in flight order to every mode at every
horizon (warm starts carry over from one benchmark state to the next, a harder case than
consecutive sample steps).

Modes: the three planners (``minmax`` with its fast ``tau_qp`` method), the exact reference
``reference_sdp`` (the same min-max relaxation as a full SDP, Clarabel) and the two cvxpy
baselines of :mod:`.baselines` built afresh each step. A mode's step time is the wall time of
``plan`` (constraint build, solve, extraction); its setup time is construction plus the first
``plan`` call (which compiles what is compiled once). The slow modes (``SLOW_MODES``) replay
only as many evenly spaced states as fit in ``SLOW_BUDGET_S`` at the pace of a second call (at
least ``SLOW_MIN_STATES``); the bound ratio and the speed ratios use the states both ran.

BLAS runs single-threaded while timing: multi-threaded OpenBLAS on small dense matrices
spikes step times on a shared machine.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from .baselines import CvxpyFresh, CvxpyLoops
from .planners import EnemyObservation, PlannerSetup, make_planner
from .rules import MODES as _PLANNERS
from .scenario import Scenario
from .simulation import simulate

#: The three planners of the thesis's Figs 7.6/7.7, the exact reference and the cvxpy baselines.
MODES = (*_PLANNERS, "reference_sdp", "baseline_cvxpy_fresh", "baseline_cvxpy_loops")
HORIZONS = (1, 2, 5, 10, 15, 20, 25, 30)
BASELINE_MODES = ("baseline_cvxpy_fresh", "baseline_cvxpy_loops")
SLOW_MODES = ("reference_sdp", "baseline_cvxpy_loops")
#: Seconds of replay a slow mode may spend per horizon, and its fewest states.
SLOW_BUDGET_S = 30.0
SLOW_MIN_STATES = 8
#: Horizons from which the growth exponent is fitted (below, fixed overheads dominate).
FIT_FROM_HORIZON = 5

State = tuple[np.ndarray, list[EnemyObservation]]


@dataclass
class ModeRun:
    """One mode at one horizon: per-state step times (ms), statuses and costs, by state index."""

    mode: str
    horizon: int
    setup_ms: float
    states: list[int] = field(default_factory=list)
    times_ms: list[float] = field(default_factory=list)
    statuses: list[str] = field(default_factory=list)
    costs: list[float] = field(default_factory=list)

    @property
    def median_ms(self) -> float:
        """Median step time (ms)."""
        return float(np.median(self.times_ms))

    @property
    def p95_ms(self) -> float:
        """95th percentile of the step time (ms)."""
        return float(np.percentile(self.times_ms, 95))

    @property
    def feasible_fraction(self) -> float:
        """Fraction of the states solved ``optimal``."""
        return float(np.mean([s == "optimal" for s in self.statuses]))

    def by_state(self) -> dict[int, tuple[str, float, float]]:
        """State index -> (status, cost, step time ms)."""
        return dict(zip(self.states, zip(self.statuses, self.costs, self.times_ms)))


class _Recorder:
    """Wraps a planner and keeps every (estimate, observations) pair it is asked to plan from."""

    def __init__(self, planner):
        self.planner, self.name, self.calls = planner, planner.name, []

    def plan(self, x, enemies):
        self.calls.append((np.array(x, float), list(enemies)))
        return self.planner.plan(x, enemies)


def record_states(scenario: Scenario, count: int = 75) -> list[State]:
    """Fly the scenario in its own mode and horizon; ``count`` evenly spaced planner inputs."""
    recorder = _Recorder(make_planner(scenario.planner.mode, PlannerSetup.from_scenario(scenario)))
    simulate(scenario, planner=recorder)
    idx = np.unique(np.linspace(0, len(recorder.calls) - 1, min(count, len(recorder.calls))).round().astype(int))
    return [recorder.calls[i] for i in idx]


def make_runner(mode: str, scenario: Scenario, horizon: int):
    """The object whose ``plan(x, enemies)`` a mode times (a planner or a baseline)."""
    if mode not in MODES:
        raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    if mode in BASELINE_MODES:
        planner = make_planner("nominal", PlannerSetup.from_scenario(scenario, horizon=horizon))
        return (CvxpyFresh if mode == "baseline_cvxpy_fresh" else CvxpyLoops)(planner)
    if mode == "reference_sdp":
        return make_planner("minmax", PlannerSetup.from_scenario(scenario, horizon=horizon, minmax_method="sdp"))
    overrides = {"minmax_method": "tau_qp"} if mode == "minmax" else {}
    return make_planner(mode, PlannerSetup.from_scenario(scenario, horizon=horizon, **overrides))


def run_mode(mode: str, scenario: Scenario, horizon: int, states: list[State]) -> ModeRun:
    """Time one mode at one horizon over the states (a subset for the slow modes)."""
    t0 = time.perf_counter()
    runner = make_runner(mode, scenario, horizon)
    runner.plan(*states[0])
    setup_ms = 1e3 * (time.perf_counter() - t0)
    idx = np.arange(len(states))
    if mode in SLOW_MODES:  # pace from a second, compiled call
        t1 = time.perf_counter()
        runner.plan(*states[0])
        n = int(np.clip(SLOW_BUDGET_S / max(time.perf_counter() - t1, 1e-6), SLOW_MIN_STATES, len(states)))
        idx = np.unique(np.linspace(0, len(states) - 1, n).round().astype(int))
    run = ModeRun(mode, horizon, setup_ms)
    for i in idx:
        t = time.perf_counter()
        step = runner.plan(*states[i])
        run.times_ms.append(1e3 * (time.perf_counter() - t))
        run.states.append(int(i))
        run.statuses.append(step.status)
        run.costs.append(float(step.cost))
    return run


def bound_ratios(fast: ModeRun, ref: ModeRun) -> np.ndarray:
    """Worst-case bound of ``fast`` over the reference's, on the states both solved optimally."""
    r = ref.by_state()
    return np.array([c / r[i][1] for i, s, c in zip(fast.states, fast.statuses, fast.costs)
                     if s == "optimal" and i in r and r[i][0] == "optimal"])


def speed_ratio(ours: ModeRun, base: ModeRun) -> float:
    """Median step time of ``base`` over ours, on the states both ran."""
    mine = {i: t for i, t in zip(ours.states, ours.times_ms)}
    common = [i for i in base.states if i in mine]
    return float(np.median([base.by_state()[i][2] for i in common]) / np.median([mine[i] for i in common]))


def growth_exponent(runs: list[ModeRun]) -> float:
    """K of median_ms ~ N^k, least squares in log-log over horizons >= FIT_FROM_HORIZON (all if < 2)."""
    pts = [(r.horizon, r.median_ms) for r in runs if r.horizon >= FIT_FROM_HORIZON]
    if len(pts) < 2:
        pts = [(r.horizon, r.median_ms) for r in runs]
    if len(pts) < 2 or len({n for n, _ in pts}) < 2:
        return float("nan")
    n, t = np.log(np.array(pts)).T
    return float(np.polyfit(n, t, 1)[0])


def run_bench(scenario: Scenario, modes: list[str], horizons: list[int], states: list[State],
              progress=print) -> dict[tuple[str, int], ModeRun]:
    """Every mode at every horizon, BLAS single-threaded; ``progress`` gets one line per run."""
    runs = {}
    with threadpool_limits(limits=1, user_api="blas"):
        for N in horizons:
            for mode in modes:
                run = runs[mode, N] = run_mode(mode, scenario, N, states)
                progress(f"  {mode:21s} N={N:<3d} {len(run.states):3d} states  median {run.median_ms:9.2f} ms")
    return runs


def results(runs: dict[tuple[str, int], ModeRun]) -> list[dict]:
    """The ``results`` rows of the JSON (the keys users rely on, in their documented order)."""
    rows = []
    for (mode, N), run in runs.items():
        ratio = None
        if mode == "minmax" and ("reference_sdp", N) in runs:
            r = bound_ratios(run, runs["reference_sdp", N])
            ratio = float(np.median(r)) if r.size else None
        rows.append(dict(mode=mode, horizon=N, median_ms=run.median_ms, p95_ms=run.p95_ms, setup_ms=run.setup_ms,
                         feasible_fraction=run.feasible_fraction, worst_case_bound_ratio=ratio))
    return rows


def exponents(runs: dict[tuple[str, int], ModeRun]) -> dict[str, float]:
    """Per mode: the growth exponent of its step time over the horizons (growth_exponent)."""
    modes = dict.fromkeys(m for m, _ in runs)
    return {m: growth_exponent([r for (mm, _), r in runs.items() if mm == m]) for m in modes}


def report(runs: dict[tuple[str, int], ModeRun], scenario: Scenario, n_states: int) -> str:
    """The printed tables: per mode and horizon, growth exponents, speed ratios, bound and feasibility."""
    lines = [f"uav-mpc bench: {n_states} states from a {scenario.name} flight ({scenario.planner.mode}, "
             f"N={scenario.planner.horizon}, dt={scenario.planner.dt} s); BLAS single-threaded",
             f"slow modes ({', '.join(SLOW_MODES)}) replay at most {SLOW_BUDGET_S:.0f} s of states per horizon "
             f"(at least {SLOW_MIN_STATES}): see the states column", "",
             f"{'mode':21s} {'N':>3s} {'states':>6s} {'median ms':>10s} {'p95 ms':>10s} {'setup ms':>10s} "
             f"{'feasible':>8s} {'bound/SDP':>10s}"]
    for row, run in zip(results(runs), runs.values()):
        ratio = "" if row["worst_case_bound_ratio"] is None else f"{row['worst_case_bound_ratio']:.6f}"
        lines.append(f"{row['mode']:21s} {row['horizon']:3d} {len(run.states):6d} {row['median_ms']:10.3f} "
                     f"{row['p95_ms']:10.3f} {row['setup_ms']:10.1f} {row['feasible_fraction']:8.2f} {ratio:>10s}")
    lines += ["", f"growth exponent k (median ~ N^k, least squares over N >= {FIT_FROM_HORIZON}, "
                  "all N if fewer than two):"]
    lines += [f"  {m:21s} {k:5.2f}" for m, k in exponents(runs).items()]
    horizons = sorted({N for _, N in runs})
    pairs = [(o, b) for o in ("nominal", "closed_loop") for b in BASELINE_MODES] + [("minmax", "reference_sdp")]
    pairs = [(o, b) for o, b in pairs if any((o, N) in runs and (b, N) in runs for N in horizons)]
    if pairs:
        lines += ["", "speed ratio, baseline median / ours (same states, same run):",
                  f"{'ours':12s} {'baseline':21s} " + " ".join(f"{'N=' + str(N):>8s}" for N in horizons)]
        for o, b in pairs:
            cells = [f"{speed_ratio(runs[o, N], runs[b, N]):7.1f}x" if (o, N) in runs and (b, N) in runs
                     else f"{'-':>8s}" for N in horizons]
            lines.append(f"{o:12s} {b:21s} " + " ".join(cells))
    if any(m == "minmax" for m, _ in runs) and any(m == "reference_sdp" for m, _ in runs):
        lines += ["", "minmax (tau_qp) worst-case bound / reference SDP's, over the states both solved:"]
        for N in horizons:
            if ("minmax", N) in runs and ("reference_sdp", N) in runs:
                r = bound_ratios(runs["minmax", N], runs["reference_sdp", N])
                if r.size:
                    lines.append(f"  N={N:<3d} median {np.median(r):.6f}  min {r.min():.6f}  max {r.max():.6f}  "
                                 f"({r.size} states)")
    if any(m == "minmax" for m, _ in runs) and any(m == "nominal" for m, _ in runs):
        lines += ["", "minmax feasible (optimal) where nominal is:"]
        for N in horizons:
            if ("minmax", N) in runs and ("nominal", N) in runs:
                nom, mm = runs["nominal", N].by_state(), runs["minmax", N].by_state()
                both = [i for i in nom if nom[i][0] == "optimal"]
                lines.append(f"  N={N:<3d} {sum(mm[i][0] == 'optimal' for i in both)}/{len(both)}")
    return "\n".join(lines)


def write_json(runs: dict[tuple[str, int], ModeRun], path: str | Path, scenario: Scenario, n_states: int) -> None:
    """Write the benchmark's JSON (results, growth exponents, scenario, states) to ``path``."""
    doc = {"results": results(runs), "growth_exponents": exponents(runs),
           "scenario": scenario.name, "states": n_states,
           "states_per_run": {f"{m}/{N}": len(r.states) for (m, N), r in runs.items()}}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")


def plot(runs: dict[tuple[str, int], ModeRun], path: str | Path) -> None:
    """Figs 7.6/7.7 with our numbers: median step time vs horizon, bars from p5 to p95."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {"minmax": "minmax (tau_qp)", "reference_sdp": "reference SDP (Clarabel)"}
    style = {"nominal": ("C0", "-o"), "closed_loop": ("C1", "-s"), "minmax": ("C2", "-^"),
             "reference_sdp": ("C3", "--v"), "baseline_cvxpy_fresh": ("C7", ":x"), "baseline_cvxpy_loops": ("C5", ":+")}
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for ax, modes, title, log in ((axes[0], MODES, "Fig. 7.6: robust vs nominal planners (log scale)", True),
                                  (axes[1], ("nominal", "closed_loop"), "Fig. 7.7: nominal vs closed-loop", False)):
        for m in modes:
            rr = sorted((r for (mm, _), r in runs.items() if mm == m), key=lambda r: r.horizon)
            if not rr:
                continue
            N = [r.horizon for r in rr]
            med = np.array([r.median_ms for r in rr])
            lo = med - np.array([np.percentile(r.times_ms, 5) for r in rr])
            hi = np.array([r.p95_ms for r in rr]) - med
            c, fmt = style[m]
            ax.errorbar(N, med, yerr=[lo, hi], fmt=fmt, color=c, capsize=3, label=labels.get(m, m))
        ax.set_xlabel("prediction horizon N")
        ax.set_ylabel("step time (ms): median, bars p5-p95")
        ax.set_title(title)
        if log:
            ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
