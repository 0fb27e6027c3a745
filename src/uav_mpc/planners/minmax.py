"""Robust min-max MPC (7.2-7.31): Lofberg's semidefinite relaxation plus constraint tightening.

The worst case over the box |W| <= 1 of the cost |z|^2, z = Z0 e0 + Zv G + Zw W, is bounded
by t through the S-procedure relaxation (7.17-7.22), written with the weights factored into z
(a congruence of the thesis's Q^-1, R^-1 blocks, with the terminal term e_N' P e_N included):

    min_{G, t, tau}  t   s.t.   [ t - sum(tau)   z'    0  ]
                                [ z              I     Zw ]  >= 0,   tau >= 0,   T = diag(tau)
                                [ 0              Zw'   T  ]

and every state constraint row m' E <= f is tightened by zeta = |m' Omega| 1 (7.24-7.31), so
it holds for every disturbance in the box. By default Omega propagates the disturbance through
the closed loop Phi = A_bar - B_bar K_cl (``propagation='closed_loop'``); the thesis's open-loop
Omega through A_bar (7.4) is kept as ``propagation='open_loop'``.

Scaling (t is ~1e7 kilometres from the target): with s = max(1, |Z0 e0|), G = s g, t = s^2 t~,
tau = s tau~ and the congruence diag(1/s, I, 1/sqrt(s)), the LMI reads
[[t~ - sum(tau~)/s, z~', 0], [z~, I, Zw/sqrt(s)], [0, ., T~]] with z~ = Z0 e0 / s + Zv g.
The problem is compiled once per structure (cvxpy parameters, DPP) and solved by Clarabel.

Two ways of solving the relaxation (``PlannerSetup.minmax_method``):

* ``sdp``: the LMI above as a semidefinite program (cvxpy + Clarabel), the exact reference;
* ``tau_qp`` (the default): for fixed multipliers tau the relaxed worst case is a convex
  quadratic in G, so the step is a short sequence of warm-started dense QPs in G (DAQP):
  Newton steps in (G, tau) on a log-det barrier with tau eliminated in closed form
  (derivation in :mod:`.tau_qp`), tau warm-started from the previous step. Every iterate is
  feasible for the LMI, so the cost it reports is a valid worst-case bound.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from ..assumptions import SLACK_PENALTY
from ..model import Predictions, closed_loop_predictions
from ..rules import MINMAX_METHODS  # noqa: F401  (the methods this module implements)
from .base import MpcPlanner
from .qp import QpResult
from .tau_qp import TauQp


class _Sdp:
    """The scaled relaxation for a fixed number of constraint rows, compiled once."""

    def __init__(self, Zv: np.ndarray, nw: int, m: int, soft: np.ndarray | None):
        nz, nv = Zv.shape
        self.g, self.t, self.tau = cp.Variable(nv), cp.Variable(), cp.Variable(nw, nonneg=True)
        self.z0 = cp.Parameter(nz)
        self.zw = cp.Parameter((nz, nw))
        self.inv_s = cp.Parameter(nonneg=True)
        self.A = cp.Parameter((m, nv))
        self.b = cp.Parameter(m)
        z = cp.reshape(self.z0 + Zv @ self.g, (nz, 1), order="F")
        lmi = cp.bmat([
            [cp.reshape(self.t - self.inv_s * cp.sum(self.tau), (1, 1), order="F"), z.T,
             np.zeros((1, nw))],
            [z, np.eye(nz), self.zw],
            [np.zeros((nw, 1)), self.zw.T, cp.diag(self.tau)],
        ])
        cons = [lmi >> 0]
        objective = self.t
        self.slack = None
        if soft is not None:
            self.slack = cp.Variable(int(np.count_nonzero(soft)), nonneg=True)
            S = np.zeros((m, self.slack.size))
            S[np.flatnonzero(soft), np.arange(self.slack.size)] = 1.0
            cons.append(self.A @ self.g <= self.b + S @ self.slack)
            objective = self.t + self.inv_s * SLACK_PENALTY * cp.sum(self.slack)
        else:
            cons.append(self.A @ self.g <= self.b)
        self.problem = cp.Problem(cp.Minimize(objective), cons)
        assert self.problem.is_dpp()

    def solve(self, z0: np.ndarray, Zw: np.ndarray, A: np.ndarray,
              b: np.ndarray) -> tuple[QpResult, float]:
        s = max(1.0, float(np.linalg.norm(z0)))
        self.z0.value, self.zw.value, self.inv_s.value = z0 / s, Zw / np.sqrt(s), 1.0 / s
        self.A.value, self.b.value = A, b / s
        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.SolverError:
            return QpResult(None, "failed"), np.nan
        if self.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self.g.value is None:
            infeasible = self.problem.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE)
            return QpResult(None, "infeasible" if infeasible else "failed"), np.nan
        slack = 0.0 if self.slack is None else s * float(np.max(np.asarray(self.slack.value),
                                                                 initial=0.0))
        bound = s * s * float(np.asarray(self.t.value))
        return QpResult(s * self.g.value, "optimal", slack), bound


class MinMaxPlanner(MpcPlanner):
    """Worst-case planner over a box-bounded acceleration disturbance (per-axis bound, m/s^2)."""

    name = "minmax"
    tightens = True

    def __init__(self, setup):
        self._sdps: dict[tuple[int, bool], _Sdp] = {}
        super().__init__(setup)
        self._tau_qp = (TauQp(self.Zv, self.Zw, setup.solver)
                        if setup.minmax_method == "tau_qp" else None)

    def _predictions(self) -> Predictions:
        return closed_loop_predictions(self.model, self.K, self.setup.horizon,
                                       feedback=self.setup.propagation == "closed_loop")

    def tightening_rows(self, MW: np.ndarray) -> np.ndarray:
        """zeta_i = |omega_i' | 1, the worst case of row i over |W| <= 1 (Theorem 1, 7.28)."""
        return np.abs(MW).sum(axis=1)

    def _optimise(self, e0, A, b, soft, near=None):
        if self._tau_qp is not None:
            return self._tau_qp.solve(self.Z0 @ e0, A, b, soft, self.deadline, near)
        key = (A.shape[0], soft is not None)
        if key not in self._sdps:
            self._sdps[key] = _Sdp(self.Zv, self.Zw.shape[1], A.shape[0], soft)
        return self._sdps[key].solve(self.Z0 @ e0, self.Zw, A, b)
