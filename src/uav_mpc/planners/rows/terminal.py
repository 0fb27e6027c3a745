"""The terminal constraint of Theorems 5-6 as rows of the step's QP: e_N in O, O inside E_P.

The planners solve QPs, so the ellipsoid E_P = {e' Pi e <= 1} (:mod:`uav_mpc.terminal`) enters
as a polytope O inside it that is itself robustly invariant, which keeps Theorem 6's induction
exact with linear rows:

* the base box B = {abs(g_i' e) <= 1/sqrt(6)}, g_i = sqrt(mu_i) v_i from Pi = V diag(mu) V': a
  box in the coordinates z = L' e in which E_P is the unit ball; its vertices have norm(z) = 1, so
  B lies inside E_P (certified: every vertex on the boundary);
* O = {e : g_i' Phi^k e <= 1/sqrt(6) - sum_{j<k} abs(g_i' Phi^j D) w for all i and k >= 0}, the
  largest robustly invariant subset of B (Kolmanovsky and Gilbert 1998). A row is left out when
  E_P alone implies it (max over E_P of g' Phi^k e = sqrt(g' Phi^k Pi^-1 Phi^k' g) <= its
  bound); from the first k at which every row is implied with the limit of the sums, all later
  ones are (both sides decrease in k), so O is these finitely many rows, less those the others
  imply (one LP each). O is empty (None) when the minimal invariant set does not fit in B.

For minmax each row is tightened by its worst case over the horizon's disturbances,
abs(g' Phi^k Omega_N) 1 (7.28), so e_N(W) in O for every W (Theorem 6); nominal and closed_loop
bound the nominal e_N (Theorem 4). Once met, the shifted plan with g_N = 0 keeps e_N in O
at the next step for every w in W (O robustly invariant): recursive feasibility.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ...assumptions import TERMINAL_POLYTOPE_STEPS
from ...model import NX, POS
from ...terminal import free_set
from ...terminal_target import terminal_centre
from ..screening import reach_distances
from ..step import RowBlock, StepData


@dataclass(frozen=True)
class InvariantPolytope:
    """O = {e : G e <= g} (G (p, 6), g (p,)), robustly invariant and inside E_P."""

    G: np.ndarray
    g: np.ndarray


def invariant_polytope(Pi: np.ndarray, Phi: np.ndarray, D: np.ndarray, w_bound: np.ndarray,
                       steps: int = TERMINAL_POLYTOPE_STEPS) -> InvariantPolytope | None:
    """The robustly invariant polytope O inside E_P of this module's docstring, or None.

    Parameters
    ----------
    Pi : (6, 6) the ellipsoid, robustly invariant for (Phi, D, w_bound).
    Phi : (6, 6), D : (6, m), w_bound : (m,)
        The error dynamics e+ = Phi e + D w, abs(w) <= w_bound.
    steps : the most powers of Phi tried before giving up (None).
    """
    mu, V = np.linalg.eigh(0.5 * (Pi + Pi.T))
    base = np.sqrt(mu)[:, None] * V.T
    base = np.vstack([base, -base])  # (2n, n)
    bound = 1.0 / np.sqrt(Pi.shape[0])
    Q = np.linalg.inv(Pi)
    Dw = D * np.asarray(w_bound, float)  # the box's half-widths, column by column
    # the minimal invariant set's support along each base row: sum_j |g' Phi^j D| w
    total = np.zeros(len(base))
    Pk = np.eye(Pi.shape[0])
    for _ in range(10 * steps):
        step = np.abs(base @ Pk @ Dw).sum(axis=1)
        total += step
        Pk = Phi @ Pk
        if np.max(step, initial=0.0) < 1e-12 * bound:
            break
    if np.max(total, initial=0.0) >= bound:
        return None
    rows, offs = [], []
    spent = np.zeros(len(base))
    Pk = np.eye(Pi.shape[0])
    for _ in range(steps):
        R = base @ Pk
        b = bound - spent
        reach = np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", R, Q, R), 0.0))
        keep = reach > b
        rows.append(R[keep])
        offs.append(b[keep])
        if np.all(reach <= bound - total):
            return _irredundant(np.vstack(rows), np.concatenate(offs))
        spent += np.abs(R @ Dw).sum(axis=1)
        Pk = Phi @ Pk
    return None


def _irredundant(G: np.ndarray, g: np.ndarray) -> InvariantPolytope:
    """{G e <= g} without the rows the others imply (one LP per row, HiGHS): the same set."""
    keep = np.ones(len(g), bool)
    for i in range(len(g)):
        keep[i] = False
        res = linprog(-G[i], A_ub=G[keep], b_ub=g[keep], bounds=[(None, None)] * G.shape[1],
                      method="highs")
        # unbounded or above its bound without it: the row is needed
        keep[i] = res.status != 0 or -res.fun > g[i] + 1e-9 * max(1.0, abs(g[i]))
    return InvariantPolytope(G[keep], g[keep])


@functools.lru_cache(maxsize=32)
def terminal_polytope(dt: float, q: float, r: float, w_bound: float, speed_max: float,
                      accel_max: float) -> InvariantPolytope | None:
    """O of the free set :func:`uav_mpc.terminal.free_set` of this structure (cached), or None."""
    free = free_set(dt, q, r, w_bound, speed_max, accel_max)
    if free.ellipsoid is None:
        return None
    return invariant_polytope(free.ellipsoid.Pi, free.dyn.Phi, free.dyn.D, free.dyn.w_bound)


class TerminalRows:
    """The terminal rows of one planner: e_N in O about the set's centre, hard.

    A row builder of :data:`..pipeline.ROW_BUILDERS`: rows only at a step whose terminal
    constraint is due (``step.terminal``, set by :class:`..stages.terminal.TerminalGoal`), none
    otherwise. Built from the planner's set-up (dt, q, r, disturbance bound, speed and
    acceleration limits), its predictions (the last block of Se, Te, We maps v, e0 and W to e_N)
    and its disturbance tightening (zero unless minmax).

    Attributes
    ----------
    available : whether a set exists (E_P for the box W, and its polytope O).
    A : (p, 2N), E0 : (p, 6), b : (p,): the rows A v <= b - E0 e0 (when available).
    Q_pos : (2, 2) m^2, the position block of Pi^-1 (the move rule's set).
    """

    name = "terminal"

    def __init__(self, planner):
        setup, pred = planner.setup, planner.pred
        self.setup = setup
        self.none = RowBlock(np.zeros((0, pred.Se.shape[1])), np.zeros(0))
        self.available = False
        if setup.terminal == "none":
            return
        structure = (setup.dt, setup.q, setup.r, setup.disturbance_bound, setup.speed_max,
                     setup.accel_max)
        poly = terminal_polytope(*structure)
        if poly is None:
            return
        self.available = True
        N = setup.horizon
        last = slice((N - 1) * NX, N * NX)
        self.A = poly.G @ pred.Se[last]
        self.E0 = poly.G @ pred.Te[last]
        self.b = poly.g - planner.tightening_rows(poly.G @ pred.We[last])
        self.Q_pos = free_set(*structure).ellipsoid.Q[POS, POS]

    def centre(self, target: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """The set's centre (2,) m: the target, or the nearest point where it fits (ch. 10)."""
        return terminal_centre(target, self.Q_pos, centres, radii)

    def within_reach(self, p: np.ndarray, v: np.ndarray, centre: np.ndarray) -> bool:
        """Whether the centre is within the horizon's reach of the UAV at p (2,) m, v (2,) m/s."""
        s = self.setup
        reach = reach_distances(v, s.speed_max, s.dt, s.horizon)[-1]
        return float(np.hypot(*(centre - p))) <= reach

    def rows(self, step: StepData) -> RowBlock:
        """The terminal rows at ``step`` (about its goal, the set's centre) when due, else none."""
        if step.terminal != "due":
            return self.none
        return RowBlock(self.A, self.b - self.E0 @ step.e0)
