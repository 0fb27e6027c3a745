"""The exact check of a terminal ellipsoid, by another method than the SDP that built it.

For E = {e : e' Pi e <= 1}, Pi = L L' (Cholesky), z = L' e ranges over the unit ball and the
successor's level is norm(L' (Phi e + D w))^2 = norm(M z + c)^2 with M = L' Phi L^-T, c = L' D w.
Its maximum over the ball is a trust-region problem solved exactly: with M'M = V diag(s) V' and
beta = V' M' c, the maximiser is z = (mu I - M'M)^-1 M' c on the sphere with mu >= s_max, i.e.
the root of the secular equation sum_i beta_i^2 / (mu - s_i)^2 = 1 (Gay 1981; More and
Sorensen 1983), with the "hard case" (beta ~ 0 on the top eigenspace) handled explicitly.
The level is convex in w, so its maximum over the box is at a vertex: all 2^m are checked.
A row h' e <= b holds on E iff max_E h' e = sqrt(h' Pi^-1 h) <= b.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

#: Secular-equation bisection steps (each halves the bracket of mu: 200 reach double precision).
SECULAR_STEPS = 200


def max_on_ball(M: np.ndarray, c: np.ndarray) -> float:
    """Max of norm(M z + c)^2 over norm(z) <= 1 (M (n, n), c (n,)), as its exact dual bound.

    For norm(z) <= 1 and mu > s_max, norm(M z + c)^2 <= U(mu) = mu + c'c + sum_i beta_i^2 /
    (mu - s_i)
    (add mu (1 - z'z) and maximise the concave rest over z). U is convex in mu; its minimum is
    the root of the secular equation sum_i beta_i^2 / (mu - s_i)^2 = 1, or mu = s_max in the hard
    case, and there U equals the maximum (the trust-region problem has no duality gap). The value
    returned is U at the end of a bisection bracket that keeps mu above the root: never below the
    true maximum, equal to it to rounding.
    """
    A = M.T @ M
    s, V = np.linalg.eigh(0.5 * (A + A.T))
    beta = V.T @ (M.T @ c)
    cc = float(c @ c)
    top = float(s[-1])
    tol = 1e-12 * max(abs(top), 1.0)

    def bound(mu: float) -> float:
        gap = mu - s
        keep = np.abs(beta) > 0
        return float(mu + cc + np.sum(beta[keep] ** 2 / gap[keep]))

    def phi(mu: float) -> float:
        gap = mu - s
        keep = np.abs(beta) > 0
        with np.errstate(divide="ignore"):
            return float(np.sum(beta[keep] ** 2 / gap[keep] ** 2))

    on_top = s >= top - tol
    if not np.any(np.abs(beta[on_top]) > 1e-14 * max(float(np.linalg.norm(beta)), 1.0)):
        # hard case candidate: mu = s_max is optimal when phi there (off the top) is <= 1
        rest = ~on_top
        with np.errstate(divide="ignore"):
            phi_top = float(np.sum(beta[rest] ** 2 / (top - s[rest]) ** 2)) if rest.any() else 0.0
        if phi_top <= 1.0:
            tail = float(np.sum(beta[rest] ** 2 / (top - s[rest]))) if rest.any() else 0.0
            return top + cc + tail
    lo, hi = top, top + float(np.linalg.norm(beta)) + tol  # phi(hi) <= 1
    for _ in range(SECULAR_STEPS):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        lo, hi = (mid, hi) if phi(mid) > 1.0 else (lo, mid)
    return bound(hi)


def worst_level(Pi: np.ndarray, Phi: np.ndarray, D: np.ndarray, w_bound: np.ndarray,
                w_scale: float = 1.0) -> tuple[float, np.ndarray]:
    """Max over e in E and the box's vertices of (Phi e + D w)' Pi (Phi e + D w).

    Returns the level (1 or less: robustly invariant) and the worst vertex w (m,).
    """
    L = np.linalg.cholesky(0.5 * (Pi + Pi.T))
    M = L.T @ Phi @ np.linalg.inv(L.T)
    w = w_scale * np.asarray(w_bound, float)
    vertices = (list(itertools.product(*[(-b, b) for b in w])) if np.any(w > 0)
                else [np.zeros(len(w))])
    levels = [max_on_ball(M, L.T @ D @ np.asarray(v)) for v in vertices]
    i = int(np.argmax(levels))
    return levels[i], np.asarray(vertices[i], float)


def row_maxima(Pi: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Max over E of each row h' e: sqrt(h' Pi^-1 h), (p,) for H (p, n)."""
    H = np.asarray(H, float).reshape(-1, Pi.shape[0])
    Q = np.linalg.inv(0.5 * (Pi + Pi.T))
    return np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", H, Q, H), 0.0))


@dataclass(frozen=True)
class Certificate:
    """What the exact check found.

    Attributes
    ----------
    level : max of e+' Pi e+ over the set and the box (<= 1: robustly invariant).
    worst_w : the box's vertex (m,) where it is reached (m/s^2).
    tightest_row : the row with the least relative slack, and that slack 1 - max/bound.
    """

    level: float
    worst_w: tuple[float, ...]
    tightest_row: str
    row_slack: float

    @property
    def invariance_margin(self) -> float:
        """1 - level: how far inside the set the worst successor stays (in e' Pi e)."""
        return 1.0 - self.level

    @property
    def holds(self) -> bool:
        """Robustly invariant and inside every row."""
        return self.level <= 1.0 and self.row_slack >= 0.0

    def line(self) -> str:
        """The one-line certificate ``terminal-set`` prints."""
        verdict = "certified" if self.holds else "NOT certified"
        return (f"{verdict}: invariance margin {self.invariance_margin:.3e} "
                f"(worst e+'Pi e+ = {self.level:.6f} at w = {list(self.worst_w)}), "
                f"tightest row {self.tightest_row} (slack {100 * self.row_slack:.2f} %)")

    def as_dict(self) -> dict:
        """The certificate as JSON-ready numbers."""
        return {"invariance_margin": self.invariance_margin, "worst_level": self.level,
                "worst_w": list(self.worst_w), "tightest_row": self.tightest_row,
                "row_slack": self.row_slack, "holds": self.holds}


def certify(Pi: np.ndarray, dyn, rows, w_scale: float = 1.0) -> Certificate:
    """The exact check of E = {e' Pi e <= 1} for ``dyn`` (Phi, D, w_bound) and ``rows``."""
    level, w = worst_level(Pi, dyn.Phi, dyn.D, dyn.w_bound, w_scale)
    return _with_rows(level, w, Pi, rows.H, rows.h, rows.names)


def _with_rows(level: float, w: np.ndarray, Pi: np.ndarray, H: np.ndarray, h: np.ndarray,
               names) -> Certificate:
    if len(h):
        slack = 1.0 - row_maxima(Pi, H) / np.asarray(h, float)
        i = int(np.argmin(slack))
        name = names[i] if names else f"row {i}"
        return Certificate(level, tuple(float(x) for x in w), name, float(slack[i]))
    return Certificate(level, tuple(float(x) for x in w), "none", math.inf)


def certify_json(data: dict) -> Certificate:
    """The exact check of a ``terminal-set --json`` document.

    Pi against Phi, D, w_bound and every row it lists (input, speed and state rows).
    """
    Pi = np.asarray(data["Pi"], float)
    n = Pi.shape[0]
    level, w = worst_level(Pi, np.asarray(data["Phi"], float), np.asarray(data["D"], float),
                           np.asarray(data["w_bound"], float))
    H: list[np.ndarray] = []
    h: list[np.ndarray] = []
    names: list[str] = []
    for key, label in (("input", "input"), ("speed", "speed"), ("state", "state")):
        rows = np.asarray(data.get(f"{key}_rows", []), float).reshape(-1, n)
        H.append(rows)
        h.append(np.asarray(data.get(f"{key}_bounds", []), float))
        names.extend(f"{label} {i}" for i in range(len(rows)))
    return _with_rows(level, w, Pi, np.vstack(H), np.concatenate(h), tuple(names))


def rpi_scale_min(Pi: np.ndarray, dyn, steps: int = 60) -> float:
    """The least s in (0, 1] such that s E is robustly invariant at every scale in [s, 1].

    sE = {e' (Pi / s^2) e <= 1} is robustly invariant iff max_{z, w} norm(M z + c_w / s) <= 1; that
    maximum is convex in t = 1/s, below 1 at t = 1 (E certified) and at t = 0 (norm(M) < 1), so the
    scales that hold form an interval [s_min, 1] (and beyond), found by bisection in t.
    Returns 1 if E itself is not robustly invariant (no smaller scale is certified).
    """
    L = np.linalg.cholesky(0.5 * (Pi + Pi.T))
    M = L.T @ dyn.Phi @ np.linalg.inv(L.T)
    cs = [L.T @ dyn.D @ v for v in dyn.vertices()]

    def level(t: float) -> float:
        return max(max_on_ball(M, t * c) for c in cs)

    if level(1.0) > 1.0:
        return 1.0
    if not any(np.any(c) for c in cs):
        return 0.0 if level(0.0) <= 1.0 else 1.0
    lo, hi = 1.0, 2.0
    while level(hi) <= 1.0 and hi < 1e6:
        lo, hi = hi, 2 * hi
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if level(mid) <= 1.0 else (lo, mid)
    return 1.0 / lo
