"""The figure of ``terminal-set``: the set's position projection over the target and the ranges."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .model import POS  # noqa: E402


def ellipse_points(centre: np.ndarray, Q_pos: np.ndarray, n: int = 200) -> np.ndarray:
    """Boundary (n, 2) m of {p : (p - c)' Q_pos^-1 (p - c) <= 1}, the projection of E_P on p."""
    L = np.linalg.cholesky(0.5 * (Q_pos + Q_pos.T))
    a = np.linspace(0.0, 2 * np.pi, n)
    return np.asarray(centre, float) + (L @ np.vstack([np.cos(a), np.sin(a)])).T


def plot_terminal_set(ts, scenario, path: str | Path) -> Path:
    """Draw E_P's position projection and write ``path``.

    Around its centre: the real target, each platform's range and planning radius where the
    scenario places it, and the range rows as lines.
    """
    Pi = ts.Pi if ts.Pi is not None else ts.Pi_reduced
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    centre = np.asarray(ts.target, float)
    extent = 100.0
    if Pi is not None:
        Q_pos = np.linalg.inv(Pi)[POS, POS]
        pts = ellipse_points(centre, Q_pos)
        ax.fill(pts[:, 0], pts[:, 1], color="tab:green", alpha=0.35,
                label="E_P (position projection)" if ts.Pi is not None
                else f"E_P for {ts.w_scale_max:.3f} W (none with W)")
        extent = max(extent, 4 * float(np.max(np.hypot(*(pts - centre).T))))
    if len(ts.ranges.h):  # show the nearest range too
        extent = max(extent, float(np.min(ts.ranges.h)) + 150.0)
    for e in scenario.enemies:
        c = (float(e.position[0]), float(e.position[1]))
        ax.add_patch(plt.Circle(c, e.range, color="tab:red", alpha=0.2))
        if e.buffer:
            ax.add_patch(plt.Circle(c, e.range + e.buffer, color="tab:red", fill=False, ls="--"))
    for h, b in zip(ts.ranges.H, ts.ranges.h):
        n = -h[POS]  # the row reads -n . e_pos <= b: the line n . p = n . centre - b
        foot = centre - b * n
        along = np.array([-n[1], n[0]])
        line = foot + np.outer(np.linspace(-extent, extent, 2), along)
        ax.plot(line[:, 0], line[:, 1], color="tab:red", lw=0.8)
    ax.plot(*ts.real_target, "k*", ms=12, label="target")
    if ts.moved:
        ax.plot(*centre, "gx", ms=10, label="moved centre (chapter 10)")
    ax.add_patch(plt.Circle((float(ts.real_target[0]), float(ts.real_target[1])),
                            scenario.target.radius, color="k", fill=False, ls=":"))
    ax.set_xlim(centre[0] - extent, centre[0] + extent)
    ax.set_ylim(centre[1] - extent, centre[1] + extent)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title(f"{scenario.name}: terminal set E_P (ranges red, rows as lines)")
    ax.legend(loc="upper right", fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
