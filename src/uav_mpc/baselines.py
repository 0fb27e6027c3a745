"""The two cvxpy formulations the planners are measured against, built afresh each step.

* :class:`CvxpyLoops` writes the nominal MPC (5.8-5.16) the way CVX is used in the thesis:
  states and input increments as variables, one dynamics equality, speed polygon, acceleration
  box and enemy half-plane per prediction step in Python loops.
* :class:`CvxpyFresh` writes the planner's own condensed QP, min |Z0 e0 + Zv v|^2 subject to
  A v <= b, from the planner's matrices.

Both solve with Clarabel and double as the reference formulation of the correctness tests:
with the same weights, limits and enemy half-planes their first input equals the planners'.
Neither relaxes or falls back; an infeasible step reports ``status='infeasible'``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .constraints import accel_box, speed_polygon
from .model import NU, NX, POS, UPREV, VEL
from .planners import EnemyObservation, MpcPlanner

#: Clarabel settings for reference solutions (tests). Its tolerances are relative and the cost is
#: ~1e8 kilometres from the target: at 1e-10 first inputs were 5e-4 m/s^2 off, at 1e-14
#: within 1e-6.
ACCURATE = dict(tol_gap_abs=1e-14, tol_gap_rel=1e-14, tol_feas=1e-14, max_iter=400)


@dataclass(frozen=True)
class BaselineStep:
    """A baseline's step: ``u`` (2,) m/s^2 (NaN if infeasible), cost, status, solve_ms."""

    u: np.ndarray
    cost: float
    status: str
    solve_ms: float


class _Baseline:
    """Shared: the planner whose setup, weights and enemy half-planes the formulation uses."""

    name = "baseline"

    def __init__(self, planner: MpcPlanner, **solver_options):
        self.planner = planner
        self.setup = planner.setup
        self.solver_options = solver_options

    def plan(self, x: np.ndarray, enemies: list[EnemyObservation]) -> BaselineStep:
        """Build the problem for estimate x (6,), solve it, return the (clipped) first input."""
        t0 = time.perf_counter()
        x = np.asarray(x, float)
        problem, du0 = self._build(x, enemies)
        try:
            problem.solve(solver=cp.CLARABEL, **self.solver_options)
            status = problem.status
        except cp.SolverError:
            status = "failed"
        ms = 1e3 * (time.perf_counter() - t0)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return BaselineStep(
                np.full(NU, np.nan),
                np.nan,
                "infeasible" if "infeasible" in status else "failed",
                ms,
            )
        a = self.setup.accel_max
        u = np.clip(x[UPREV] + du0.value, -a, a)
        return BaselineStep(u, float(problem.value), "optimal", ms)

    def _build(
        self, x: np.ndarray, enemies: list[EnemyObservation]
    ) -> tuple[cp.Problem, cp.Expression]:
        raise NotImplementedError


class CvxpyLoops(_Baseline):
    """The nominal problem with per-step variables and constraint loops, as in the thesis."""

    name = "baseline_cvxpy_loops"

    def _build(self, x, enemies):
        s, p = self.setup, self.planner
        N, model = s.horizon, p.model
        normals, offsets, _ = p.enemy_halfplanes(x, enemies)  # (nE, N, 2), (nE, N)
        sp_a, sp_b = speed_polygon(s.speed_max)
        ac_a, ac_b = accel_box(s.accel_max)
        X = cp.Variable((N + 1, NX))
        dU = cp.Variable((N, NU))
        cons = [X[0] == x]
        cost = 0
        for k in range(N):
            cons.append(X[k + 1] == model.A @ X[k] + model.B @ dU[k])  # (5.2)
            cons.append(sp_a @ X[k + 1, VEL] <= sp_b)  # (5.9)
            cons.append(ac_a @ X[k + 1, UPREV] <= ac_b)  # (5.10)
            for j in range(len(normals)):
                cons.append(normals[j, k] @ X[k + 1, POS] <= offsets[j, k])  # (5.14-5.16)
            cost += s.q * cp.sum_squares(X[k + 1, POS] - s.target) + s.r * cp.sum_squares(
                dU[k]
            )  # (5.7)
        cost += cp.quad_form(X[N] - p.x_ref, p.P)  # terminal e_N' P e_N
        return cp.Problem(cp.Minimize(cost), cons), dU[0]


class CvxpyFresh(_Baseline):
    """The planner's condensed QP in its decision vector v (dU or G), as a new cvxpy problem."""

    name = "baseline_cvxpy_fresh"

    def _build(self, x, enemies):
        p = self.planner
        A, b, _ = p.constraints(x, enemies)
        e0 = x - p.x_ref
        v = cp.Variable(p.Zv.shape[1])
        problem = cp.Problem(cp.Minimize(cp.sum_squares(p.Z0 @ e0 + p.Zv @ v)), [A @ v <= b])
        du0 = p.pred.Tu[:NU] @ e0 + p.pred.Su[:NU] @ v  # first increment (5.5 / 6.7)
        return problem, du0
