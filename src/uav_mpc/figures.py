"""Our versions of the thesis's figures of chapters 5-7, regenerated from the scenario files.

One PNG per figure, named after the thesis's figure number (``fig5.2.png`` ...). Figures 7.6
and 7.7 (computation time against horizon) come from ``uav-mpc bench --plot``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from .mission import FINAL_STATUS, MissionLog
from .plotting import column, draw_track
from .scenario import Scenario, load_scenario
from .simulation import simulate


def _save(fig, out: Path, number: str, title: str) -> Path:
    fig.suptitle(f"Fig {number} (ours): {title}", fontsize=10)
    path = out / f"fig{number}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _planned(log: MissionLog) -> list[dict]:
    return [r for r in log.trajectory if r["status"] != FINAL_STATUS]


def _track(out, number, title, s: Scenario, logs: list[MissionLog]) -> Path:
    fig, ax = plt.subplots(figsize=(6.5, 6.5), constrained_layout=True)
    for i, log in enumerate(logs):
        draw_track(ax, log, s if i == 0 else None, ranges=i == 0)
    ax.legend(fontsize=8, loc="lower right")
    return _save(fig, out, number, title)


def _clearance(out, number, title, logs: list[MissionLog], ids: list[str] | None = None,
               window: tuple[float, float] | None = None) -> Path:
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    for log in logs:
        t, c = log.clearances()
        names = log.enemy_ids()
        for j, eid in enumerate(names):
            if ids is None or eid in ids:
                ax.plot(t, c[:, j], lw=1, label=f"{log.mode}: {eid}" if len(logs) > 1 else eid)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylim(-20, 600)
    if window:
        ax.set_xlim(*window)
        ax.set_ylim(-10, 60)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance minus true range (m)")
    ax.legend(fontsize=6, ncol=3)
    return _save(fig, out, number, title)


def _inputs(out, number, title, logs: list[MissionLog], axes=("ux", "uy")) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
    for log in logs:
        for a in axes:
            ax.step(column(log, "t"), column(log, a), where="post", lw=1, label=f"{log.mode} {a}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("acceleration (m/s$^2$)")
    ax.legend(fontsize=7)
    return _save(fig, out, number, title)


def _cost(out, number, title, logs: list[MissionLog]) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
    for log in logs:
        rows = _planned(log)
        ax.semilogy([r["t"] for r in rows], [r["cost"] for r in rows], lw=1, label=log.mode)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("optimal cost J*")
    ax.legend(fontsize=8)
    return _save(fig, out, number, title)


def _perturbations(out, number, title, log: MissionLog) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.5), constrained_layout=True)
    rows = _planned(log)
    t = [r["t"] for r in rows]
    ax.step(t, [r["g_x"] for r in rows], where="post", label="g_x")
    ax.step(t, [r["g_y"] for r in rows], where="post", label="g_y")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("perturbation g_0 (m/s$^2$)")
    ax.legend(fontsize=8)
    return _save(fig, out, number, title)


def _head_on(out, scenarios: dict[int, Scenario]) -> list[Path]:
    logs = {deg: simulate(s) for deg, s in scenarios.items()}
    fig, ax = plt.subplots(figsize=(6, 6.5), constrained_layout=True)
    for i, (deg, log) in enumerate(logs.items()):
        draw_track(
            ax,
            log,
            scenarios[deg] if i == 0 else None,
            label=f"theta_d = {deg} deg",
            ranges=i == 0,
        )
    ax.set_xlim(2400, 3600)
    ax.legend(fontsize=8)
    paths = [_save(fig, out, "5.6", "head-on tracks for three deflection angles")]
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    for deg, log in logs.items():
        t, c = log.clearances()
        ax.plot(
            t, c[:, 0], label=f"theta_d = {deg} deg" + ("" if log.reached_target else " (stalls)")
        )
    ax.set_ylim(-10, 400)
    ax.set_xlim(0, 80)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance minus range (m)")
    ax.legend(fontsize=8)
    paths.append(_save(fig, out, "5.7", "separation during head-on approaches"))
    return paths


def _closed_loop_chapter(out, s: Scenario, first: int) -> list[Path]:
    cl, nom = simulate(s, mode="closed_loop"), simulate(s, mode="nominal")
    n = lambda k: f"6.{first + k}"  # noqa: E731
    return [
        _track(out, n(0), f"{s.name}: closed-loop and nominal tracks", s, [cl, nom]),
        _clearance(out, n(1), f"{s.name}: enemy avoidance (closed loop)", [cl]),
        _inputs(out, n(2), f"{s.name}: applied inputs in x", [cl, nom], ("ux",)),
        _inputs(out, n(3), f"{s.name}: applied inputs in y", [cl, nom], ("uy",)),
        _cost(out, n(4), f"{s.name}: objective cost, closed loop vs nominal", [cl, nom]),
        _perturbations(
            out, n(5), f"{s.name}: perturbations on the stabilising law converge to zero", cl
        ),
    ]


def _robust_chapter(out, s: Scenario) -> list[Path]:
    robust, plain = simulate(s, mode="minmax"), simulate(s, mode="closed_loop")
    t, c = plain.clearances()
    j = int(np.argmin(c.min(axis=0)))  # the platform the non-robust planner passes closest
    eid = plain.enemy_ids()[j]
    t_min = float(t[np.argmin(c[:, j])])
    return [
        _track(
            out, "7.1", f"{s.name}: robust (minmax) and closed-loop tracks", s, [robust, plain]
        ),
        _inputs(out, "7.2", f"{s.name}: applied inputs in x", [robust, plain], ("ux",)),
        _inputs(out, "7.3", f"{s.name}: applied inputs in y", [robust, plain], ("uy",)),
        _clearance(out, "7.4", f"{s.name}: clearance from {eid}", [robust, plain], [eid]),
        _clearance(
            out,
            "7.5",
            f"{s.name}: clearance from {eid} near the closest pass",
            [robust, plain],
            [eid],
            (t_min - 5, t_min + 5),
        ),
    ]


def make_figures(scenario_dir: Path, out: Path) -> list[Path]:
    """Fly the thesis missions in ``scenario_dir`` and write every figure into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    load = lambda name: load_scenario(scenario_dir / f"{name}.yaml")  # noqa: E731
    s51 = load("thesis-5.1")
    nominal = simulate(s51, mode="nominal")
    paths = [
        _track(out, "5.2", "nominal simulation 1: target tracking", s51, [nominal]),
        _clearance(out, "5.3", "nominal simulation 1: enemy avoidance", [nominal]),
        _inputs(out, "5.4", "nominal simulation 1: applied inputs", [nominal]),
        _cost(out, "5.5", "nominal simulation 1: objective cost decreasing with time", [nominal]),
    ]
    paths += _head_on(out, {deg: load(f"head-on-{deg}") for deg in (0, 30, 45)})
    paths += _closed_loop_chapter(out, load("thesis-6.1"), 1)
    paths += _closed_loop_chapter(out, load("thesis-6.2"), 7)
    paths += _robust_chapter(out, load("thesis-7.1"))
    return paths
