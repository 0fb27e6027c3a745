"""Figures: the mission plot written with every run, and helpers shared by the thesis figures."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .mission import MissionLog  # noqa: E402


def column(log: MissionLog, name: str) -> np.ndarray:
    """One trajectory column of ``log`` as floats (T,)."""
    return np.array([r[name] for r in log.trajectory], float)


def draw_track(
    ax, log: MissionLog, scenario=None, label: str | None = None, ranges: bool = True
) -> None:
    """UAV track, target and each platform's range where the UAV passed it closest.

    Mobile platforms also get their track (thin line) and their starting range (dashed).
    """
    x, y = column(log, "x"), column(log, "y")
    ax.plot(x, y, lw=1.5, label=label or log.mode)
    if ranges:
        t, c = log.clearances()
        times = {round(tt, 9): i for i, tt in enumerate(t)}
        for j, eid in enumerate(log.enemy_ids()):
            rows = [r for r in log.enemies if r["id"] == eid and round(r["t"], 9) in times]
            if not rows:
                continue
            closest = min(rows, key=lambda r: c[times[round(r["t"], 9)], j])
            ax.add_patch(
                plt.Circle(
                    (closest["x"], closest["y"]), closest["range"], color="tab:red", alpha=0.18
                )
            )
            ex, ey = [r["x"] for r in rows], [r["y"] for r in rows]
            if np.ptp(ex) + np.ptp(ey) > 0:
                ax.plot(ex, ey, color="tab:red", lw=0.7)
                ax.add_patch(
                    plt.Circle(
                        (ex[0], ey[0]),
                        rows[0]["range"],
                        fill=False,
                        ls="--",
                        color="tab:red",
                        lw=0.6,
                    )
                )
            ax.annotate(eid, (closest["x"], closest["y"]), fontsize=6, ha="center")
    if scenario is not None:
        tx, ty = scenario.target.position
        ax.plot(tx, ty, marker="*", ms=12, color="gold", mec="k", ls="none", label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")


def plot_mission(log: MissionLog, path: Path, scenario=None) -> None:
    """Five panels: track with ranges and target; clearance, inputs, bank, airspeed in time."""
    fig = plt.figure(figsize=(12, 8), constrained_layout=True)
    gs = fig.add_gridspec(4, 2, width_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[:, 0])
    draw_track(ax, log, scenario)
    ax.set_title(f"{log.scenario} - {log.mode} (seed {log.seed})")
    ax.legend(loc="lower right", fontsize=8)
    t, c = log.clearances()
    ax = fig.add_subplot(gs[0, 1])
    for j, eid in enumerate(log.enemy_ids()):
        ax.plot(t, c[:, j], lw=0.9, label=eid)
    ax.axhline(0, color="k", lw=0.8)
    if c.size:
        ax.set_ylim(
            min(-5.0, float(np.nanmin(c)) - 5),
            max(200.0, min(float(np.nanmax(c[np.isfinite(c)])), 1500.0)),
        )
    ax.set_ylabel("clearance (m)")
    ax.set_title("distance to each platform minus its true range")
    ax.legend(fontsize=6, ncol=4)
    ax = fig.add_subplot(gs[1, 1], sharex=ax)
    ax.step(t, column(log, "ux"), where="post", label="u_x")
    ax.step(t, column(log, "uy"), where="post", label="u_y")
    ax.set_ylabel("acceleration (m/s$^2$)")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(gs[2, 1], sharex=ax)
    ax.plot(t, column(log, "roll_deg"), lw=0.9, color="tab:purple")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("bank (deg)")
    ax.set_title(f"plant {log.plant}", fontsize=8)
    ax = fig.add_subplot(gs[3, 1], sharex=ax)
    ax.plot(t, column(log, "airspeed_mps"), lw=0.9, color="tab:green")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("airspeed (m/s)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fleet(log, path: Path, scenario=None) -> None:
    """Three panels of a fleet (:class:`uav_mpc.fleet.FleetLog`).

    Every track with the ranges, the distance between each pair of UAVs, and each UAV's least
    clearance over time.
    """
    from .fleet import pair_distances

    fig = plt.figure(figsize=(12, 5.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[:, 0])
    for i, (uav_id, mlog) in enumerate(log.uavs.items()):
        draw_track(ax, mlog, scenario if i == 0 else None, label=uav_id, ranges=i == 0)
    ax.set_title(f"{log.scenario} - {log.mode} fleet (seed {log.seed})")
    ax.legend(loc="lower right", fontsize=8)
    ax = fig.add_subplot(gs[0, 1])
    for (a, b), (t, d) in pair_distances(log).items():
        ax.plot(t, d, lw=0.9, label=f"{a}-{b}")
    ax.axhline(log.separation_m, color="k", lw=0.8, ls="--", label="separation_m")
    ax.set_ylabel("distance (m)")
    ax.set_title("distance between UAVs")
    ax.legend(fontsize=6, ncol=3)
    ax = fig.add_subplot(gs[1, 1], sharex=ax)
    for uav_id, mlog in log.uavs.items():
        t, c = mlog.clearances()
        if c.size:
            ax.plot(t, np.minimum(c.min(axis=1), 1500.0), lw=0.9, label=uav_id)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("least clearance (m)")
    ax.legend(fontsize=6)
    fig.savefig(path, dpi=110)
    plt.close(fig)
