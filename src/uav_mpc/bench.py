"""Step-time benchmark of the planners against the thesis's way of solving them.

States, from two sources. ``thesis``: one flight of a thesis mission (thesis-7.1 by default) in
its own mode and horizon; every (estimate, observed platforms) pair the planner was given is
recorded and ``count`` of them, evenly spaced along the flight, are replayed in flight order.
``layouts``: the same from flights of random layouts (:mod:`.layouts`), each flown in minmax at
its own horizon, each replayed to a planner built for its own mission. Every state is replayed
to every mode at every horizon (warm starts carry over from one benchmark state to the next, a
harder case than consecutive sample steps). Platforms axis: each state is padded with static
and pursuing decoy platforms (:func:`pad_platforms`, fixed per flight, clear of its track) up to
7, 20, 50 or 100 platforms: a large threat picture in which most platforms are far away.

Modes: the three planners (``minmax`` with its fast ``tau_qp`` method), the exact reference
``reference_sdp`` (the same min-max relaxation as a full SDP, Clarabel) and the two cvxpy
baselines of :mod:`.baselines` built afresh each step. A mode's step time is the wall time of
``plan`` (constraint build, solve, extraction): the command's delay. A planner's preparation
phase (``prepare``, the route's goal, run in flight once the previous command went out) runs
before each state's ``plan``, given that state (the prediction come true), and is timed apart
(``prepare_cpu_ms``); its setup time is construction plus the first
``plan`` call (which compiles what is compiled once). The slow modes (``SLOW_MODES``) replay
only as many evenly spaced states as fit in ``SLOW_BUDGET_S`` at the pace of a second call (at
least ``SLOW_MIN_STATES``); the speed ratios use the states both ran. The bound ratio compares
minmax with the reference on the same problem: fresh planners for each reference state
(:func:`reference_pair`).

BLAS runs single-threaded while timing: multi-threaded OpenBLAS on small dense matrices
spikes step times on a shared machine.
"""

from __future__ import annotations

import importlib
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import cast

import numpy as np

from .assumptions import JSBSIM_RATE_HZ
from .baselines import CvxpyFresh, CvxpyLoops
from .collector import long_lived_frozen
from .layouts import draw_layouts
from .mission import FINAL_STATUS
from .planners import EnemyObservation, MpcPlanner, PlannerSetup, make_planner
from .rules import MODES as _PLANNERS
from .scenario import Scenario
from .simulation import simulate
from .threads import blas_threads

SOLVED = ("optimal", "deadline")  # statuses of a hard problem solved (with a valid bound)
#: Statuses of a step whose command keeps out without slack: a solved plan, or the safety
#: filter's certified escape (the filter overrides a solved plan whose end it cannot certify).
KEPT_OUT = SOLVED + ("escape",)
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
SOURCES = ("thesis", "layouts")
#: Platforms per state (the source's own, padded with decoys up to this many).
PLATFORMS = (7, 20, 50, 100)
#: Decoy platforms: range (m), the pursuers' reach speed (m/s) and share, and the least gap (m)
#: between a decoy's disc (grown by its reach) and the flown track or the target.
DECOY_RANGE = (150.0, 400.0)
DECOY_REACH_SPEED = 15.0
DECOY_PURSUER_SHARE = 1 / 3
DECOY_CLEARANCE = 300.0
#: Margin (m) around the track, start, target and platforms of the area decoys are drawn in.
DECOY_AREA_MARGIN = 2000.0
STATES_PER_LAYOUT = 15
#: Time budget (s) of the exact reference's steps: unbounded in practice. With the default
#: (dt/2) a loaded machine stopped its along-plan re-solve at the deadline, and a reference
#: status ``deadline`` left the bound ratio without states.
REFERENCE_BUDGET_S = 3600.0

State = tuple[np.ndarray, list[EnemyObservation]]


@dataclass
class StateSet:
    """States recorded from one flight, replayed to planners built for its ``scenario``."""

    scenario: Scenario
    states: list[State]


@dataclass
class ModeRun:
    """One mode at one horizon: per-state step times (ms), statuses and costs, by state index."""

    mode: str
    horizon: int
    setup_ms: float
    states: list[int] = field(default_factory=list)
    times_ms: list[float] = field(default_factory=list)
    # the thread's CPU time: robust to a loaded machine
    cpu_ms: list[float] = field(default_factory=list)
    #: The preparation phase after each step (``prepare``, the next state's route goal; ms, CPU).
    prepare_cpu_ms: list[float] = field(default_factory=list)
    statuses: list[str] = field(default_factory=list)
    costs: list[float] = field(default_factory=list)
    #: The reference's only: (status, worst-case bound) of minmax (tau_qp) on each same problem.
    twins: list[tuple[str, float]] = field(default_factory=list)

    @property
    def median_ms(self) -> float:
        """Median step time (ms)."""
        return float(np.median(self.times_ms))

    @property
    def p95_ms(self) -> float:
        """95th percentile of the step time (ms)."""
        return float(np.percentile(self.times_ms, 95))

    @property
    def p99_ms(self) -> float:
        """99th percentile of the step times (ms)."""
        return float(np.percentile(self.times_ms, 99))

    @property
    def max_ms(self) -> float:
        """Longest step time (ms)."""
        return float(np.max(self.times_ms))

    def cpu_percentile(self, q: float) -> float:
        """Percentile ``q`` (0-100) of the steps' thread CPU times (ms); NaN if none."""
        return float(np.percentile(self.cpu_ms, q)) if self.cpu_ms else float("nan")

    @property
    def feasible_fraction(self) -> float:
        """Share of states planned without slack (solved, or the safety filter's escape)."""
        return float(np.mean([s in KEPT_OUT for s in self.statuses]))

    def by_state(self) -> dict[int, tuple[str, float, float]]:
        """State index -> (status, cost, step time ms)."""
        return dict(zip(self.states, zip(self.statuses, self.costs, self.times_ms)))


class _Recorder:
    """Wraps a planner and keeps every (estimate, observations) pair it is asked to plan from."""

    def __init__(self, planner):
        self.planner, self.name, self.calls = planner, planner.name, []

    def plan(self, x, enemies, covariance=None):
        self.calls.append((np.array(x, float), list(enemies)))  # replayed without the covariance
        return self.planner.plan(x, enemies, covariance)

    def prepare(self, x_next=None, enemies=None):
        self.planner.prepare(x_next, enemies)


def record_states(scenario: Scenario, count: int = 75) -> list[State]:
    """Fly the scenario in its own mode and horizon; ``count`` evenly spaced planner inputs."""
    recorder = _Recorder(make_planner(scenario.planner.mode, PlannerSetup.from_scenario(scenario)))
    simulate(scenario, planner=cast(MpcPlanner, recorder))  # duck-typed: plan, prepare, name
    total = len(recorder.calls)
    idx = np.unique(np.linspace(0, total - 1, min(count, total)).round().astype(int))
    return [recorder.calls[i] for i in idx]


def layout_state_sets(layouts: int, seed: int, kind: str = "moderate",
                      per_layout: int = STATES_PER_LAYOUT) -> list[StateSet]:
    """``per_layout`` states from a minmax flight of each of ``layouts`` random layouts."""
    return [StateSet(s, record_states(replace(s, planner=replace(s.planner, mode="minmax")),
                                      per_layout))
            for s in draw_layouts(layouts, seed, kind)]


def pad_platforms(sets: list[StateSet], platforms: int, seed: int = 0) -> list[StateSet]:
    """Every state with decoys added up to ``platforms`` platforms (none if it has that many).

    Decoys are fixed per flight (same ids and places in all its states), a share of them
    pursuing (reach speed DECOY_REACH_SPEED), drawn in the area around the flight and kept
    DECOY_CLEARANCE beyond their reach from every replayed position and from the target, so
    they load the planner without making the flown states infeasible.
    """
    rng = np.random.default_rng(seed)
    out = []
    for group in sets:
        s = group.scenario
        track = np.array([x[:2] for x, _ in group.states])
        have = max(len(e) for _, e in group.states)
        t_turn = (s.uav.speed_max + DECOY_REACH_SPEED) / s.uav.accel_max
        pts = np.vstack([track, s.target.position, s.uav.position]
                        + [e.position for e in s.enemies])
        lo, hi = pts.min(axis=0) - DECOY_AREA_MARGIN, pts.max(axis=0) + DECOY_AREA_MARGIN
        keep_clear = np.vstack([track, s.target.position])
        decoys: list[EnemyObservation] = []
        while len(decoys) < platforms - have:
            c, r = rng.uniform(lo, hi), float(rng.uniform(*DECOY_RANGE))
            reach = DECOY_REACH_SPEED if rng.random() < DECOY_PURSUER_SHARE else 0.0
            clear = np.min(np.linalg.norm(keep_clear - c, axis=1))
            if clear > r + reach * t_turn + DECOY_CLEARANCE:
                decoys.append(EnemyObservation(f"decoy-{len(decoys)}", c, r, reach))
        out.append(StateSet(s, [(x, list(e) + decoys[:max(platforms - len(e), 0)])
                                for x, e in group.states]))
    return out


def make_runner(mode: str, scenario: Scenario, horizon: int):
    """The object whose ``plan(x, enemies)`` a mode times (a planner or a baseline)."""
    if mode not in MODES:
        raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    if mode in BASELINE_MODES:
        planner = make_planner("nominal", PlannerSetup.from_scenario(scenario, horizon=horizon))
        return (CvxpyFresh if mode == "baseline_cvxpy_fresh" else CvxpyLoops)(planner)
    if mode == "reference_sdp":  # exact: no time budget cuts it (an SDP step takes seconds)
        return reference_pair(scenario, horizon)[0]
    overrides = {"minmax_method": "tau_qp"} if mode == "minmax" else {}
    return make_planner(mode, PlannerSetup.from_scenario(scenario, horizon=horizon, **overrides))


def reference_pair(scenario: Scenario, horizon: int) -> tuple:
    """Fresh planners that pose one state the same problem: the exact SDP and minmax (tau_qp).

    A planner's problem depends on its past (the route's timers, the plan the half-planes are
    taken along), and the reference replays a subset of the states: so each reference state
    gets fresh planners, both with one linearisation (about the straight line), whose worst-case
    bounds compare (:func:`bound_ratios`), as in tests/test_realtime.py.
    """
    setup = PlannerSetup.from_scenario(scenario, horizon=horizon, scp_max_solves=1)
    return (make_planner("minmax", replace(setup, minmax_method="sdp",
                                           time_budget=REFERENCE_BUDGET_S)),
            make_planner("minmax", replace(setup, minmax_method="tau_qp")))


def run_mode(mode: str, sets: list[StateSet], horizon: int) -> ModeRun:
    """Time one mode at one horizon over the states of every set (a subset for the slow modes).

    States are numbered across the sets in order; each set gets its own planner (its mission).
    """
    flat = [(g, i, st) for g, group in enumerate(sets) for i, st in enumerate(group.states)]
    t0 = time.perf_counter()
    runners = {0: make_runner(mode, sets[0].scenario, horizon)}
    runners[0].plan(*flat[0][2])
    setup_ms = 1e3 * (time.perf_counter() - t0)
    idx = np.arange(len(flat))
    if mode in SLOW_MODES:  # pace from a second, compiled call
        t1 = time.perf_counter()
        runners[0].plan(*flat[0][2])
        n = int(np.clip(SLOW_BUDGET_S / max(time.perf_counter() - t1, 1e-6),
                        SLOW_MIN_STATES, len(flat)))
        idx = np.unique(np.linspace(0, len(flat) - 1, n).round().astype(int))
    run = ModeRun(mode, horizon, setup_ms)
    for i in idx:
        g, _, state = flat[i]
        twin = None
        if mode == "reference_sdp":  # its own problem each state (reference_pair)
            runners[g], twin = reference_pair(sets[g].scenario, horizon)
        elif g not in runners:
            runners[g] = make_runner(mode, sets[g].scenario, horizon)
        prepare = getattr(runners[g], "prepare", None)
        if prepare is not None:  # the last step's preparation, its prediction come true
            c = time.thread_time()
            prepare(*state)
            run.prepare_cpu_ms.append(1e3 * (time.thread_time() - c))
        c, t = time.thread_time(), time.perf_counter()
        step = runners[g].plan(*state)
        run.times_ms.append(1e3 * (time.perf_counter() - t))
        run.cpu_ms.append(1e3 * (time.thread_time() - c))
        run.states.append(int(i))
        run.statuses.append(step.status)
        run.costs.append(float(step.cost))
        if twin is not None:
            bound = twin.plan(*state)
            run.twins.append((bound.status, float(bound.cost)))
    return run


def _percentile(values: list[float], q: float) -> float | None:
    """Percentile ``q`` (0-100) of ``values``; None (JSON null) if there are none."""
    return float(np.percentile(values, q)) if values else None


def bound_ratios(ref: ModeRun) -> np.ndarray:
    """Minmax's worst-case bound over the exact SDP's, on the same problems.

    Those are the reference run's :attr:`ModeRun.twins`, where the SDP was optimal and minmax
    solved.
    """
    return np.array([c / rc for rs, rc, (s, c) in zip(ref.statuses, ref.costs, ref.twins)
                     if rs == "optimal" and s in SOLVED])


def speed_ratio(ours: ModeRun, base: ModeRun) -> float:
    """Median step time of ``base`` over ours, on the states both ran."""
    mine = {i: t for i, t in zip(ours.states, ours.times_ms)}
    common = [i for i in base.states if i in mine]
    return float(np.median([base.by_state()[i][2] for i in common])
                 / np.median([mine[i] for i in common]))


def growth_exponent(runs: list[ModeRun]) -> float:
    """K of median_ms ~ N^k, least squares in log-log over horizons >= FIT_FROM_HORIZON.

    All horizons are used when fewer than two reach FIT_FROM_HORIZON.
    """
    pts = [(r.horizon, r.median_ms) for r in runs if r.horizon >= FIT_FROM_HORIZON]
    if len(pts) < 2:
        pts = [(r.horizon, r.median_ms) for r in runs]
    if len(pts) < 2 or len({n for n, _ in pts}) < 2:
        return float("nan")
    n, t = np.log(np.array(pts)).T
    return float(np.polyfit(n, t, 1)[0])


Block = tuple[str, int]  # (state source, platforms per state)
Runs = dict[tuple[str, int], ModeRun]  # (mode, horizon) -> run


def run_bench(blocks: dict[Block, list[StateSet]], modes: list[str], horizons: list[int],
              progress=print) -> dict[Block, Runs]:
    """Every mode at every horizon for every block, BLAS single-threaded.

    What exists when it starts (the recorded flights, the imports) is out of the garbage
    collector's reach meanwhile (:func:`.collector.long_lived_frozen`): a full collection of it
    took 38-55 ms, and one that fell due during a step ran inside its timing.

    The slow references and the baselines run only at the smallest platform count of a source
    (their ratios are about the method, not the threat picture). ``progress`` gets one line per
    run.
    """
    first: dict[str, int] = {}
    for source, P in blocks:
        first[source] = min(first.get(source, P), P)
    out: dict[Block, Runs] = {}
    with blas_threads(1), long_lived_frozen():  # the recorded states: out of every collection
        for (source, P), sets in blocks.items():
            runs = out[source, P] = {}
            for N in horizons:
                for mode in modes:
                    if mode not in _PLANNERS and P != first[source]:
                        continue
                    run = runs[mode, N] = run_mode(mode, sets, N)
                    progress(f"  {source:7s} {P:3d} platforms  {mode:21s} N={N:<3d} "
                             f"{len(run.states):4d} states  "
                             f"median {run.median_ms:9.2f}  p99 {run.p99_ms:9.2f}  "
                             f"max {run.max_ms:9.2f} ms  "
                             f"(CPU {run.cpu_percentile(50):.2f} / {run.cpu_percentile(99):.2f} / "
                             f"{run.cpu_percentile(100):.2f})")
    return out


def results(bench: dict[Block, Runs], layouts: int | None = None) -> list[dict]:
    """The ``results`` rows of the JSON.

    The original keys in their order, then p99_ms, max_ms, platforms, layouts and ``source``.
    """
    rows = []
    for (source, P), runs in bench.items():
        for (mode, N), run in runs.items():
            ratio = None
            if mode == "minmax" and ("reference_sdp", N) in runs:
                r = bound_ratios(runs["reference_sdp", N])
                ratio = float(np.median(r)) if r.size else None
            rows.append(dict(mode=mode, horizon=N, median_ms=run.median_ms, p95_ms=run.p95_ms,
                             setup_ms=run.setup_ms, feasible_fraction=run.feasible_fraction,
                             worst_case_bound_ratio=ratio, p99_ms=run.p99_ms, max_ms=run.max_ms,
                             platforms=P, layouts=layouts if source == "layouts" else None,
                             source=source,
                             deadline_fraction=float(np.mean([s == "deadline"
                                                              for s in run.statuses])),
                             cpu_median_ms=run.cpu_percentile(50),
                             cpu_p99_ms=run.cpu_percentile(99),
                             cpu_max_ms=run.cpu_percentile(100),
                             prepare_cpu_p99_ms=_percentile(run.prepare_cpu_ms, 99),
                             prepare_cpu_max_ms=_percentile(run.prepare_cpu_ms, 100)))
    return rows


def exponents(runs: Runs) -> dict[str, float]:
    """Per mode: the growth exponent of its step time over the horizons (growth_exponent)."""
    modes = dict.fromkeys(m for m, _ in runs)
    return {m: growth_exponent([r for (mm, _), r in runs.items() if mm == m]) for m in modes}


def report(bench: dict[Block, Runs], titles: dict[str, str]) -> str:
    """The printed tables, one section per source and platform count (``titles``: per source)."""
    return "\n\n".join(report_block(runs, f"{titles[source]}; {P} platforms per state")
                        for (source, P), runs in bench.items())


def report_block(runs: Runs, title: str) -> str:
    """Per mode and horizon, growth exponents, speed ratios, bound and feasibility."""
    lines = [title + "; BLAS single-threaded",
             f"slow modes ({', '.join(SLOW_MODES)}) replay at most {SLOW_BUDGET_S:.0f} s "
             "of states per horizon "
             f"(at least {SLOW_MIN_STATES}): see the states column", "",
             f"{'mode':21s} {'N':>3s} {'states':>6s} {'median ms':>10s} {'p95 ms':>10s} "
             f"{'p99 ms':>10s} {'max ms':>10s} {'setup ms':>10s} {'feasible':>8s} "
             f"{'bound/SDP':>10s} {'CPU p50/p99/max ms':>22s} "
             f"{'prepare p99/max':>16s}"]
    for row, run in zip(results({("", 0): runs}), runs.values()):
        bound = row["worst_case_bound_ratio"]
        ratio = "" if bound is None else f"{bound:.6f}"
        lines.append(f"{row['mode']:21s} {row['horizon']:3d} {len(run.states):6d} "
                     f"{row['median_ms']:10.3f} {row['p95_ms']:10.3f} {row['p99_ms']:10.3f} "
                     f"{row['max_ms']:10.3f} {row['setup_ms']:10.1f} "
                     f"{row['feasible_fraction']:8.2f} {ratio:>10s} {row['cpu_median_ms']:7.2f}/"
                     f"{row['cpu_p99_ms']:.2f}/{row['cpu_max_ms']:.2f} " + _prepared(row))
    lines += ["", f"growth exponent k (median ~ N^k, least squares over N >= {FIT_FROM_HORIZON}, "
                  "all N if fewer than two):"]
    lines += [f"  {m:21s} {k:5.2f}" for m, k in exponents(runs).items()]
    horizons = sorted({N for _, N in runs})
    pairs = ([(o, b) for o in ("nominal", "closed_loop") for b in BASELINE_MODES]
             + [("minmax", "reference_sdp")])
    pairs = [(o, b) for o, b in pairs if any((o, N) in runs and (b, N) in runs for N in horizons)]
    if pairs:
        lines += ["", "speed ratio, baseline median / ours (same states, same run):",
                  f"{'ours':12s} {'baseline':21s} "
                  + " ".join(f"{'N=' + str(N):>8s}" for N in horizons)]
        for o, b in pairs:
            cells = [f"{speed_ratio(runs[o, N], runs[b, N]):7.1f}x"
                     if (o, N) in runs and (b, N) in runs else f"{'-':>8s}" for N in horizons]
            lines.append(f"{o:12s} {b:21s} " + " ".join(cells))
    if any(m == "minmax" for m, _ in runs) and any(m == "reference_sdp" for m, _ in runs):
        lines += ["", "minmax (tau_qp) worst-case bound / reference SDP's, "
                  "same problems (fresh planners):"]
        for N in horizons:
            if ("minmax", N) in runs and ("reference_sdp", N) in runs:
                r = bound_ratios(runs["reference_sdp", N])
                if r.size:
                    lines.append(f"  N={N:<3d} median {np.median(r):.6f}  "
                                 f"min {r.min():.6f}  max {r.max():.6f}  "
                                 f"({r.size} states)")
    if any(m == "minmax" for m, _ in runs) and any(m == "nominal" for m, _ in runs):
        lines += ["", "minmax feasible (optimal or deadline) where nominal is:"]
        for N in horizons:
            if ("minmax", N) in runs and ("nominal", N) in runs:
                nom, mm = runs["nominal", N].by_state(), runs["minmax", N].by_state()
                both = [i for i in nom if nom[i][0] == "optimal"]
                lines.append(f"  N={N:<3d} {sum(mm[i][0] in SOLVED for i in both)}/{len(both)}")
    return "\n".join(lines)


def _prepared(row: dict) -> str:
    """The report's preparation cell: p99/max CPU ms, or "-" for a mode that prepares nothing."""
    if row["prepare_cpu_p99_ms"] is None:
        return f"{'-':>16s}"
    return f"{row['prepare_cpu_p99_ms']:>10.2f}/{row['prepare_cpu_max_ms']:.2f}"


def write_json(bench: dict[Block, Runs], path: str | Path, info: dict) -> None:
    """Write the benchmark's JSON to ``path``.

    ``results`` rows, growth exponents (those of the first block keyed by mode),
    states per run, and ``info`` (scenario, states, layouts, ...).
    """
    blocks = list(bench)
    doc = {"results": results(bench, info.get("layouts")),
           "growth_exponents": exponents(bench[blocks[0]]) if blocks else {},
           "growth_exponents_by_block": {f"{src}/{P}": exponents(r)
                                         for (src, P), r in bench.items()},
           **info,
           "states_per_run": {f"{src}/{P}/{m}/{N}": len(r.states)
                              for (src, P), runs in bench.items() for (m, N), r in runs.items()}}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")


def plot(bench: dict[Block, Runs], path: str | Path) -> None:
    """Write the figure to ``path``.

    Figs 7.6/7.7 with our numbers (the first block: median step time vs horizon, bars p5-p95);
    with random layouts also their median and p99 vs horizon, and step time vs platforms.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {"minmax": "minmax (tau_qp)", "reference_sdp": "reference SDP (Clarabel)"}
    style = {"nominal": ("C0", "-o"), "closed_loop": ("C1", "-s"), "minmax": ("C2", "-^"),
             "reference_sdp": ("C3", "--v"), "baseline_cvxpy_fresh": ("C7", ":x"),
             "baseline_cvxpy_loops": ("C5", ":+")}
    blocks = list(bench)
    layout_blocks = [b for b in blocks if b[0] == "layouts"]
    fig, axes = plt.subplots(2 if layout_blocks else 1, 2,
                             figsize=(12, 9.6 if layout_blocks else 4.8), squeeze=False)
    runs = bench[blocks[0]]
    panels = ((axes[0, 0], MODES, "Fig. 7.6: robust vs nominal planners (log scale)", True),
              (axes[0, 1], ("nominal", "closed_loop"), "Fig. 7.7: nominal vs closed-loop", False))
    for ax, modes, title, log in panels:
        for m in modes:
            rr = sorted((r for (mm, _), r in runs.items() if mm == m), key=lambda r: r.horizon)
            if not rr:
                continue
            horizon_values = [r.horizon for r in rr]
            med = np.array([r.median_ms for r in rr])
            lo = med - np.array([np.percentile(r.times_ms, 5) for r in rr])
            hi = np.array([r.p95_ms for r in rr]) - med
            c, fmt = style[m]
            ax.errorbar(horizon_values, med, yerr=[lo, hi], fmt=fmt, color=c, capsize=3,
                        label=labels.get(m, m))
        _axes(ax, "prediction horizon N",
              f"{title}\n({blocks[0][0]} states, {blocks[0][1]} platforms)", log)
    if layout_blocks:
        ax = axes[1, 0]
        lruns = bench[layout_blocks[0]]
        for m in _PLANNERS:
            rr = sorted((r for (mm, _), r in lruns.items() if mm == m), key=lambda r: r.horizon)
            if rr:
                c, fmt = style[m]
                ax.plot([r.horizon for r in rr], [r.median_ms for r in rr], fmt, color=c,
                        label=f"{labels.get(m, m)} median")
                ax.plot([r.horizon for r in rr], [r.p99_ms for r in rr], fmt.replace("-", ":"),
                        color=c, label="p99")
                ax.plot([r.horizon for r in rr], [r.max_ms for r in rr], "x", color=c, label="max")
        _axes(ax, "prediction horizon N",
              f"random layouts ({layout_blocks[0][1]} platforms): median, p99, max", True)
        ax = axes[1, 1]
        for src in dict.fromkeys(b[0] for b in blocks):
            sb = sorted(b for b in blocks if b[0] == src)
            horizons = sorted({N for b in sb for _, N in bench[b]})
            N = max([n for n in horizons if n <= 20] or horizons)
            for m in _PLANNERS:
                pts = [(P, bench[src, P][m, N]) for _, P in sb if (m, N) in bench[src, P]]
                if pts:
                    c, fmt = style[m]
                    ls = "-" if src == "layouts" else "--"
                    ax.plot([P for P, _ in pts], [r.median_ms for _, r in pts], ls + fmt[-1],
                            color=c,
                            label=f"{m} {src} N={N} median")
                    ax.plot([P for P, _ in pts], [r.p99_ms for _, r in pts], ":" + fmt[-1],
                            color=c, alpha=0.6)
        _axes(ax, "platforms per state", "step time vs platforms (dotted: p99)", True)
        ax.set_xscale("log")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _axes(ax, xlabel: str, title: str, log: bool) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel("step time (ms)")
    ax.set_title(title, fontsize=10)
    if log:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)


#: The plants ``uav-mpc bench`` times beside the planners: the thesis's, and two JSBSim aircraft.
PLANT_CASES = (("unicycle", "unicycle"), ("jsbsim", "J3Cub"), ("jsbsim", "c172x"))


def plant_costs(scenario: Scenario, steps: int = 300,
                cases: tuple[tuple[str, str], ...] = PLANT_CASES) -> list[dict]:
    """Wall time of the plant per sample step (a slalom of banked turns), for PLANT_CASES.

    Each plant flies ``steps`` sample periods of the scenario's dt from its start state, fitted
    to the aircraft (:func:`.flight_envelope.flown_scenario`; the envelope's measurement, done
    once per aircraft, is not timed). Rows: plant, step_ms (median over blocks of 10 steps),
    per_step_us per flight-model step, real_time_factor (dt / step time). ``cases``: (model,
    aircraft) pairs.
    """
    from .flight_envelope import flown_scenario
    from .plant import mission_plant
    from .scenario import with_plant

    rows = []
    dt = scenario.planner.dt
    for model, aircraft in cases:
        s = flown_scenario(with_plant(scenario, model, aircraft if model != "unicycle" else None))
        plant = mission_plant(s, 0)
        a_n = 0.5 * (s.uav.accel_normal_max or s.uav.accel_max)
        blocks = []
        for b in range(steps // 10):
            t0 = time.perf_counter()
            for k in range(10):
                v = plant.velocity
                t = v / max(float(np.hypot(*v)), 1e-9)
                side = a_n if (b // 5) % 2 else -a_n  # turns of 10 s each way
                plant.step(side * np.array([-t[1], t[0]]), dt)
            blocks.append((time.perf_counter() - t0) / 10)
        step = float(np.median(blocks))
        substeps = 1 if model == "unicycle" else max(1, round(dt * JSBSIM_RATE_HZ))
        rows.append(dict(plant=model if model == "unicycle" else f"{model}:{aircraft}",
                         step_ms=1e3 * step, per_step_us=1e6 * step / substeps,
                         real_time_factor=dt / step))
    return rows


def plant_report(rows: list[dict], planner_ms: float | None) -> str:
    """The plants' table, with the planner's median step (ms) for comparison."""
    out = ["plant cost per sample step (beside the planner's"
           + (f" median {planner_ms:.2f} ms)" if planner_ms is not None else ")"),
           f"  {'plant':<14} {'ms/step':>8} {'us/model step':>14} {'x real time':>12}"]
    out += [f"  {r['plant']:<14} {r['step_ms']:>8.3f} {r['per_step_us']:>14.1f} "
            f"{r['real_time_factor']:>12.0f}" for r in rows]
    return "\n".join(out)


def mission_real_time(scenario: Scenario, aircraft: str = "J3Cub") -> dict:
    """A whole headless mission of ``scenario`` fitted to the JSBSim ``aircraft``, timed.

    Planner and plant in one process: the mission time over the wall time and over the CPU
    time (what one core spent: on a shared machine the wall time counts the other processes'
    turns too). The envelope is measured before, outside the timing, and the compiled escape
    turns and dashes imported (numba: an aircraft's planner imports them when it is built,
    where the other libraries are imported with the modules that use them).

    Of the mission's wall time per sample step, ``planner_ms_per_step`` is the planning step's
    own (the mean of its ``solve_ms``) and ``rest_ms_per_step`` everything else: the plant
    (JSBSim and the autopilot), the next step's route preparation, the estimator, the
    defences and the log.
    """
    from .flight_envelope import aircraft_layout, scenario_envelope

    s = aircraft_layout(scenario, aircraft)
    scenario_envelope(s)  # measured once, outside the timing
    importlib.import_module(".planners.turns", __package__)
    importlib.import_module(".planners.dash_turns", __package__)
    t0, c0 = time.perf_counter(), time.process_time()
    log = simulate(s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    planned = [r["solve_ms"] for r in log.trajectory if r["status"] != FINAL_STATUS]
    steps = max(len(planned), 1)
    return dict(plant=f"jsbsim:{aircraft}", scenario=scenario.name, mode=log.mode,
                mission_s=log.time_s, wall_s=wall, cpu_s=cpu, real_time_factor=log.time_s / wall,
                cpu_real_time_factor=log.time_s / cpu, steps=len(planned),
                planner_ms_per_step=float(np.sum(planned)) / steps,
                rest_ms_per_step=(1e3 * wall - float(np.sum(planned))) / steps)
