"""Dense QP assembly pieces and one solve function over interchangeable solvers.

Problem form: minimise 1/2 v'Hv + f'v subject to A v <= b, optionally with slack s >= 0 on a
subset of the rows (the enemy constraints) under an exact L1 penalty rho 1's, plus a quadratic
eps rho/2 s's. The quadratic keeps the Hessian definite and, where some violation is
unavoidable, spreads it over the platforms instead of letting the L1 term (indifferent to how
a fixed total is split) put it all into one range; it does not affect exactness: s = 0 whenever
the hard problem is feasible and rho exceeds its multipliers.

:func:`solve_qp` solves one problem from scratch; :class:`QpWorkspace` solves a sequence of
problems of one size, warm-started from the previous active set (DAQP) — the planners' path.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import clarabel
import daqp
import numpy as np
import scipy.sparse as sp

from ..assumptions import SLACK_PENALTY

QP_SOLVERS = ("daqp", "clarabel")
SLACK_QUADRATIC = 1.0e-2  # relative to the L1 weight: spreads an unavoidable violation evenly
#: Clarabel's gap and feasibility tolerances. They are relative and the objective is ~1e8 when
#: kilometres from the target: at 1e-10 first inputs were up to 3e-4 m/s^2 off the exact (DAQP,
#: sparse-form cvxpy) solution on thesis-7.1 states; at 1e-14 they agree within 2e-8.
CLARABEL_TOL = 1.0e-14
#: DAQP's iteration limit (its default is 10,000). The planners' QPs take at most a few hundred
#: active-set iterations (on 4 moderate layouts of seed 9090 with 3 UAVs abreast, 7,537 solves:
#: warm p99.9 261, the largest 396), but one keep-out slack QP, its Hessian spanning 1e-6 (the
#: plan) to 5e6 (the slacks), took 8,551 from scratch (2.4-3.8 s of CPU, DAQP's proximal outer
#: iterations from about the 140th on). Past the limit a warm solve is repeated from scratch and a
#: solve from scratch by Clarabel (the same optimum, to solver tolerance: H is definite).
QP_ITER_LIMIT = 1000
#: DAQP's exit flag for a solve stopped at its iteration limit.
DAQP_ITERATION_LIMIT = -4


@dataclass(frozen=True)
class QpResult:
    """Solution ``x`` (n,) or None, ``status`` optimal|infeasible|failed, the max slack (m)."""

    x: np.ndarray | None
    status: str
    slack: float = 0.0


def _solve_daqp(H, f, A, b, clarabel_after: bool = True) -> tuple[np.ndarray | None, str]:
    """DAQP from scratch, at most QP_ITER_LIMIT iterations; past them Clarabel's verdict.

    ``clarabel_after`` False (Clarabel's own fallback): past the limit it has failed.
    """
    if A.shape[0] == 0:
        A = np.zeros((1, H.shape[0]))
        b = np.ones(1)
    blower = np.full_like(b, -1e30)
    x, _, flag, _ = daqp.solve(np.ascontiguousarray(H), np.ascontiguousarray(f),
                               np.ascontiguousarray(A), np.ascontiguousarray(b), blower,
                               np.zeros(len(b), dtype=np.int32), iter_limit=QP_ITER_LIMIT)
    if flag in (1, 2):
        return np.asarray(x), "optimal"
    if flag == DAQP_ITERATION_LIMIT and clarabel_after:
        return _solve_clarabel(H, f, A, b, daqp_after=False)
    return None, "infeasible" if flag == -1 else "failed"


def _solve_clarabel(H, f, A, b, daqp_after: bool = True) -> tuple[np.ndarray | None, str]:
    """Clarabel; short of its tolerance, DAQP's verdict (``daqp_after``) or failed."""
    if A.shape[0] == 0:
        A = np.zeros((1, H.shape[0]))
        b = np.ones(1)
    P = sp.triu(sp.csc_matrix(H), format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = CLARABEL_TOL
    solver = clarabel.DefaultSolver(P, f, sp.csc_matrix(A), b,
                                    [clarabel.NonnegativeConeT(len(b))], settings)
    sol = solver.solve()
    status = str(sol.status)
    if status == "Solved":
        return np.asarray(sol.x), "optimal"
    if status in ("AlmostSolved", "InsufficientProgress"):
        # Short of CLARABEL_TOL (seen on thesis-7.1 states whose enemy rows are all screened out,
        # inputs ~3e-3 m/s^2 off the optimum): the exact active-set solver decides.
        return _solve_daqp(H, f, A, b, clarabel_after=False) if daqp_after else (None, "failed")
    return None, "infeasible" if "Infeasible" in status else "failed"


def slack_map(m: int, soft_rows: np.ndarray, groups: np.ndarray | None) -> np.ndarray:
    """The (m, k) map from the k slacks to the m rows: -1 where slack g loosens row i.

    ``groups`` (number of soft rows,) int: the slack of each soft row, 0..k-1 (rows of one group
    share one slack, the group's largest violation); None: one slack per soft row.
    """
    rows = np.flatnonzero(soft_rows)
    groups = np.arange(len(rows)) if groups is None else np.asarray(groups, int)
    S = np.zeros((m, int(groups.max(initial=-1)) + 1))
    S[rows, groups] = -1.0
    return S


def solve_qp(H: np.ndarray, f: np.ndarray, A: np.ndarray, b: np.ndarray, solver: str = "daqp",
             soft_rows: np.ndarray | None = None, penalty: float | np.ndarray = SLACK_PENALTY,
             groups: np.ndarray | None = None) -> QpResult:
    """Solve the QP; with ``soft_rows`` (boolean mask over rows of A) add L1-penalised slack.

    Parameters
    ----------
    H : (n, n) positive definite;  f : (n,);  A : (m, n);  b : (m,)
    solver : one of ``QP_SOLVERS``.
    penalty : the L1 weight rho, one for all slacks or (k,) one per slack.
    groups : which slack each soft row uses (:func:`slack_map`); None: one per soft row.
    """
    run = _solve_daqp if solver == "daqp" else _solve_clarabel
    if soft_rows is None or not np.any(soft_rows):
        x, status = run(H, f, A, b)
        return QpResult(x, status)
    S = slack_map(A.shape[0], soft_rows, groups)
    n, k = H.shape[0], S.shape[1]
    penalty = np.broadcast_to(np.asarray(penalty, float), (k,))
    Hs = np.block([[H, np.zeros((n, k))], [np.zeros((k, n)), np.diag(SLACK_QUADRATIC * penalty)]])
    fs = np.concatenate([f, penalty])
    As = np.block([[A, S], [np.zeros((k, n)), -np.eye(k)]])
    bs = np.concatenate([b, np.zeros(k)])
    x, status = run(Hs, fs, As, bs)
    if x is None:
        return QpResult(None, status)
    return QpResult(x[:n], status, float(np.max(x[n:], initial=0.0)))


#: DAQP workspaces a QpWorkspace keeps, the most recently used (one per row count): the row count
#: varies along a mission with the enemy rows and the speed rows in reach, and an unbounded cache
#: grew with every new count (a workspace holds a copy of A, ~100 kB).
MODELS_KEPT = 8


class QpWorkspace:
    """Repeated QPs of one solver, warm-started where the solver allows it.

    With DAQP one workspace (``daqp.Model``) is kept per row count (and per number of soft rows;
    the MODELS_KEPT most recent); each solve updates its data and starts from the active set of the
    previous solve, which along a mission is usually the optimal one (1-2 active-set iterations
    instead of tens). The Hessian is compared by identity: pass the same array for an unchanged H
    (its factorisation is reused) and never modify it in place. Soft rows are solved in the slack
    form of :func:`solve_qp` with the slacks first and s >= 0 as DAQP's simple bounds, warm-started
    like the hard problems. An infeasible verdict of a warm solve stands (DAQP proves it with a
    dual ray) and the model is kept: the next problem of its size (the escape stage's, or the
    next step's) starts from the working set that proved it, not from an empty one, and reaches
    the same verdict or the same optimum (H is positive definite: the optimum is unique). A warm
    solve that fails otherwise (or stops at QP_ITER_LIMIT iterations) is repeated from scratch
    by :func:`solve_qp`, whose verdict stands, and its model is dropped; a new model's solve
    (from scratch itself) that stops at the limit goes to Clarabel at once. Clarabel, an
    interior-point method without warm starts, always goes through :func:`solve_qp`.
    """

    def __init__(self, solver: str = "daqp"):
        if solver not in QP_SOLVERS:
            raise ValueError(f"solver: expected one of {', '.join(QP_SOLVERS)}, got {solver!r}")
        self.solver = solver
        # (rows, soft) -> model, H; the MODELS_KEPT most recently used
        self._models: OrderedDict[tuple[int, int], tuple[daqp.Model, np.ndarray]] = OrderedDict()
        # (rows, soft) -> (H, slack penalties, slack-form H), as many
        self._soft_H: OrderedDict[tuple[int, int],
                                  tuple[np.ndarray, np.ndarray, np.ndarray]] = OrderedDict()

    def solve(self, H: np.ndarray, f: np.ndarray, A: np.ndarray, b: np.ndarray,
              soft_rows: np.ndarray | None = None, penalty: float | np.ndarray = SLACK_PENALTY,
              groups: np.ndarray | None = None) -> QpResult:
        """Same problem and result as :func:`solve_qp` (shapes there)."""
        if self.solver != "daqp" or A.shape[0] == 0:
            return solve_qp(H, f, A, b, self.solver, soft_rows, penalty, groups)
        if soft_rows is not None and np.any(soft_rows):
            return self._solve_soft(H, f, A, b, soft_rows, penalty, groups)
        x, flag, fresh = self._warm((A.shape[0], 0), H, H, f, np.ascontiguousarray(A), b, None)
        if flag in (1, 2):
            return QpResult(x, "optimal")
        if flag == -1:
            return QpResult(None, "infeasible")
        return solve_qp(H, f, A, b, _after_limit(flag, fresh))

    def _solve_soft(self, H, f, A, b, soft_rows, penalty, groups) -> QpResult:
        """The slack form of :func:`solve_qp`: variables [s (k), v (n)], s >= 0 simple bounds."""
        S = slack_map(A.shape[0], soft_rows, groups)
        n, m, k = H.shape[0], A.shape[0], S.shape[1]
        key = (m, k)
        penalty = np.broadcast_to(np.asarray(penalty, float), (k,))
        cached = self._soft_H.get(key)
        if cached is not None and cached[0] is H and np.array_equal(cached[1], penalty):
            Hs = cached[2]
        else:
            Hs = np.zeros((k + n, k + n))
            Hs[:k, :k] = np.diag(SLACK_QUADRATIC * penalty)
            Hs[k:, k:] = H
            _keep(self._soft_H, key, (H, penalty.copy(), Hs))
        As = np.hstack([S, A])
        lower = np.concatenate([np.zeros(k), np.full(m, -1e30)])
        x, flag, fresh = self._warm(key, Hs, Hs, np.concatenate([penalty, f]), As,
                                    np.concatenate([np.full(k, 1e30), b]), lower)
        if flag in (1, 2) and x is not None:
            return QpResult(x[k:], "optimal", float(np.max(x[:k], initial=0.0)))
        if flag == -1:
            return QpResult(None, "infeasible")
        return solve_qp(H, f, A, b, _after_limit(flag, fresh), soft_rows, penalty, groups)

    def _warm(self, key, H, Hm, f, A, bupper, blower) -> tuple[np.ndarray | None, int, bool]:
        """Solve with the workspace ``key`` (created on first use): x, DAQP's exit flag, new.

        ``new``: whether the model was made for this solve (which then started from scratch).
        ``Hm`` is the model's Hessian, refactorised only when ``H`` is not the previous one.
        """
        if blower is None:
            blower = np.full(len(bupper), -1e30)
        fresh = key not in self._models
        if fresh:
            model = daqp.Model()
            ok = model.setup(Hm, f, A, bupper, blower)[0] >= 0
            model.settings = {"iter_limit": QP_ITER_LIMIT}
        else:
            model, H_prev = self._models[key]
            ok = model.update(H=None if H is H_prev else Hm, f=f, A=A, bupper=bupper,
                              blower=blower) >= 0
        _keep(self._models, key, (model, H))
        if ok:
            x, _, flag, _ = model.solve()
            if flag in (1, 2):
                return np.array(x), flag, fresh
            if flag == -1:  # proved infeasible: the model and its working set stay valid
                return None, flag, fresh
        else:
            flag = 0
        del self._models[key]  # failed: the next solve of this size starts afresh
        return None, flag, fresh


def _after_limit(flag: int, fresh: bool) -> str:
    """The solver that repeats a failed workspace solve: DAQP from scratch, or Clarabel.

    Clarabel when the solve that stopped at QP_ITER_LIMIT was from scratch already (DAQP would
    only repeat it).
    """
    return "clarabel" if flag == DAQP_ITERATION_LIMIT and fresh else "daqp"


def _keep(cache: OrderedDict, key, value) -> None:
    """Store ``value`` as the most recent entry of ``cache``, dropping beyond MODELS_KEPT."""
    cache[key] = value
    cache.move_to_end(key)
    while len(cache) > MODELS_KEPT:
        cache.popitem(last=False)
