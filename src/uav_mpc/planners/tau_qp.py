"""The min-max relaxation solved as a sequence of QPs in G with S-procedure multipliers tau.

Bound for fixed multipliers. For the LMI of :mod:`.minmax` (cost output z = Z0 e0 + Zv G,
disturbance map Zw, Q = Zw'Zw, T = diag(tau)) take the Schur complement with respect to its
lower right block [[I, Zw], [Zw', T]], positive definite iff S = T - Q > 0:

    t >= sum(tau) + z' (I - Zw T^-1 Zw')^-1 z = sum(tau) + |z|^2 + y' S^-1 y,   y = Zw' z,   (*)

the second form by the Woodbury identity. So for any tau with S > 0, F(G, tau), the right-hand
side of (*), bounds the worst case of |z + Zw W|^2 over |W| <= 1, and the SDP optimum is the
minimum of F over G (feasible) and tau (S > 0). F is jointly convex (the partial minimisation
over t of the SDP); for fixed tau it is the convex quadratic |z|^2 + |C z|^2 in G with
C = L^-1 Zw', S = L L': a QP with Hessian 2 (Zv'Zv + (C Zv)'(C Zv)).

Why not alternate. Alternating that QP with a minimisation over tau converges slowly (zig-zag)
where the two blocks are coupled, and at the SDP optimum S is often singular, where plain
Newton in tau stalls. We therefore take Newton steps in (G, tau) jointly on the barrier function

    F_mu(G, tau) = F(G, tau) - mu log det S,

with the gradient and Hessian (u = S^-1 y, P = Zw'Zv, all blocks exact)::

    g_G  = 2 Zv' z + 2 P' u                     H_GG = 2 Zv'Zv + 2 P' S^-1 P
    g_t  = 1 - u*u - mu diag(S^-1)              H_Gt = -2 P' S^-1 diag(u)
                                                H_tt = 2 (u u') o S^-1 + mu S^-1 o S^-1

(o: elementwise). tau carries no constraint but S > 0, so the Newton step's tau part is
eliminated in closed form, dtau = -H_tt^-1 (g_t + H_tG dG), and the step in G solves the
QP with the reduced Hessian H_GG - H_Gt H_tt^-1 H_tG under the planner's constraints A G <= b
(warm-started DAQP). A backtracking line search on F_mu (plus the slack cost of the soft rows,
when relaxed) keeps S > 0 and G feasible (a convex combination of feasible points).

Start and path. A step starts from the better (lower F) of the previous step's tau and the
diagonal closed form of :meth:`TauQp.initial`, at the z of a first QP, with the barrier weight
fitted to that point (:meth:`TauQp._fitted_mu`): along a mission one Newton step then usually
suffices. A start far from centred for its fitted weight (Newton decrement > 2N mu) restarts
the path from mu = MU_START F / 2N. Once centred (decrement <= mu), mu shrinks by MU_SHRINK
down to BOUND_TOL F / 2N; the barrier log det S has parameter 2N, so a centred point is within
2N mu, i.e. BOUND_TOL F, of the SDP optimum. The reported cost is F at the final iterate, a
valid worst-case bound whatever the number of iterations (at most MAX_NEWTON), because every
iterate has S > 0 and G feasible.

Relaxed steps (soft rows) stop after the first QP: the L1 slack penalty, 1e8 per metre, drives
G there, the bound F at the better of the two starts is valid for it, and each further slack-form
QP cost as much as the rest of a step (relaxed steps were the late ones of a stress run with a
budget of dt/10).

Stopping. Before each Newton step a lower bound on the optimum from the barrier's dual point
(:meth:`TauQp.lower_bound`, one QP with a constant Hessian) certifies the gap; the step stops
once F - bound <= GAP_TOL F. Along a mission the first QP's F is usually already certified, so
most steps cost two QPs; without the certificate, states near the target (where F falls by
half each step and the warm start is poorly centred) walked the whole barrier path: 20-40
Newton steps for the last 1 % of the bound. With a ``deadline``
(``time.perf_counter()`` seconds) the step also stops before an iteration that would end past
it (at the longest iteration so far) and reports status ``deadline``; the first QP, which
gives the first valid iterate, always runs.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs, dtrtrs

from ..assumptions import SLACK_PENALTY
from .qp import SLACK_QUADRATIC, QpResult, QpWorkspace

#: Relative accuracy aimed for: the last barrier weight is BOUND_TOL F / 2N (gap BOUND_TOL F).
BOUND_TOL = 1.0e-4
#: First barrier weight of a step, relative to F / 2N, and the factor between centrings.
MU_START = 1.0e-2
MU_SHRINK = 0.1
#: Fraction of the distance to the boundary S > 0 that one Newton step may go.
FRACTION = 0.5
#: A step stops as soon as its bound F is certified within GAP_TOL F of the relaxation's optimum
#: (:meth:`TauQp.lower_bound`). F is mostly the nominal cost: at a 1 % gap the plan of
#: tests/test_planners.py (minmax keeps further from a range than closed_loop) loses that
#: property, at 0.3 % it keeps it.
GAP_TOL = 3.0e-3
#: Most Newton steps (each one or two QPs with the certificate) per planning step. The steps
#: that reach it (near the target, fleeing or luring on ringed layouts: ~18 % of their steps)
#: are the p99's; most of them have a bound within 0.3 % of the SDP's after the first QP but a
#: certificate that fails (tau uncentred). Every iterate is a valid bound (S > 0, G feasible,
#: the constraints the same), so the cap trades only the bound's tightness: on 30 states of a
#: thesis-7.1 flight its largest excess over the SDP's is 2.8 % at N = 10 and 5.4 % at N = 20
#: with 2 steps (1.3 % and 3.5 % with 4, 3.8 % and 6.9 % with 1); the cap sets the hard
#: steps' cost, so the p99's (docs/performance.md).
MAX_NEWTON = 2
#: Relative margin of :meth:`TauQp.certified`'s test without the QP over rounding (the dual
#: function at G and F are sums of ~1e7-scale terms, each good to ~1e-16 relative).
CERTIFY_MARGIN = 1.0e-6
#: Cholesky factors of S(tau) kept (the last taus asked for): the two starts and the iterate.
CHOL_KEPT = 3
#: Rows a QP of the path is first solved over: those nearest to binding at the iterate
#: (:meth:`TauQp._near_solve`). 9-33 of ~450 bind at a ringed step's optimum; a DAQP solve with
#: a new Hessian costs about its row count (0.05 ms over 31 rows against 0.17 over 450).
NEAR_ROWS = 40


def _finite(*arrays: np.ndarray) -> None:
    """Raise ValueError on a non-finite entry, as scipy.linalg's check_finite does."""
    for a in arrays:
        if not np.isfinite(a).all():
            raise ValueError("array must not contain infs or NaNs")


def solve_lower(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """L^-1 B for L (n, n) float lower triangular, B (n,) or (n, k) float.

    ``scipy.linalg.solve_triangular(L, B, lower=True)`` bit for bit: the same LAPACK call on
    the same branch (a C-ordered L is solved as its transpose), without its ~35 us of
    validation around a ~3 us solve, which ran ~8 times per planning step.
    """
    _finite(L, B)
    if L.flags.f_contiguous:
        x, info = dtrtrs(L, B, lower=1, trans=0)
    else:
        x, info = dtrtrs(L.T, B, lower=0, trans=1)
    if info > 0:
        raise np.linalg.LinAlgError(f"singular matrix: resolution failed at diagonal {info - 1}")
    return x


def cho_factor(S: np.ndarray) -> tuple[np.ndarray, bool] | None:
    """The upper Cholesky factor of S (n, n) float as ``scipy.linalg.cho_factor(S)`` gives it.

    Bit for bit (the same LAPACK potrf call, the other triangle left as it was), without its
    validation (:func:`solve_lower`); None where it raises LinAlgError (S not positive
    definite).
    """
    _finite(S)
    C, info = dpotrf(S, lower=0, clean=0)
    if info > 0:
        return None
    if info < 0:
        raise ValueError(f"LAPACK potrf: illegal value in argument {-info}")
    return C, False


def cho_solve(factor: tuple[np.ndarray, bool], B: np.ndarray) -> np.ndarray:
    """(C C')^-1 B from ``factor`` = (C (n, n), lower), as scipy.linalg.cho_factor gives it.

    ``scipy.linalg.cho_solve(factor, B)``, B (n,) or (n, k) float, bit for bit (the same
    LAPACK potrs call) without its validation (:func:`solve_lower`).
    """
    C, lower = factor
    _finite(C, B)
    return dpotrs(C, B, lower=int(lower))[0]


class TauQp:
    """Solve min over (G, tau) of F (*) subject to A G <= b for one structure (Zv, Zw).

    Parameters
    ----------
    Zv : (nz, nv) cost output per decision variable.
    Zw : (nz, nw) cost output per unit-box disturbance.
    solver : QP solver of the Newton steps (``QP_SOLVERS``).
    """

    def __init__(self, Zv: np.ndarray, Zw: np.ndarray, solver: str = "daqp"):
        self.Zv, self.Zw = Zv, Zw
        self.ZvZv, self.P, self.Q = Zv.T @ Zv, Zw.T @ Zv, Zw.T @ Zw
        self.nw = Zw.shape[1]
        self.qp = QpWorkspace(solver)
        self.qp_lb, self.H_lb = QpWorkspace(solver), 2.0 * self.ZvZv  # the lower bound's QPs
        # the same QPs over the NEAR_ROWS rows nearest to binding (:meth:`_near_solve`)
        self.qp_near, self.qp_lb_near = QpWorkspace(solver), QpWorkspace(solver)
        self._G: np.ndarray | None = None  # the last step's plan, where its first QP looks
        self._rows, self._inv_norms = None, np.zeros(0)  # the last A and its rows' 1 / |a_i|
        # the factors of the last CHOL_KEPT taus of _chol: tau (bytes) -> [L, S^-1 or None]
        self._factors: dict[bytes, list] = {}
        self._eye = np.eye(self.nw)
        self.tau = self.initial()  # warm start of the next step; S > 0 always

    def initial(self, y: np.ndarray | None = None) -> np.ndarray:
        """The diagonally dominant multipliers tau = rowsum|Q| + |y| (+ a margin), (nw,).

        diag(tau) - Q >= diag(|y|) + margin > 0, so y' S^-1 y <= sum y_i^2 / |y_i| and
        F <= |z|^2 + 2 |y|_1 + sum_ij |Q_ij|: the best bound of this diagonal form (the minimum
        over s of sum(s) + sum y_i^2 / s_i is at s = |y|), a good start far from the target.
        """
        rows = np.abs(self.Q).sum(axis=1)
        margin = 1e-3 * max(1.0, float(rows.max(initial=0.0)))
        return rows + margin + (0.0 if y is None else np.abs(y))

    def bound(self, z: np.ndarray, tau: np.ndarray) -> float:
        """F (*) at cost output z (nz,) and multipliers tau (nw,); +inf unless S > 0."""
        L = self._chol(tau)
        if L is None:
            return np.inf
        c = solve_lower(L, self.Zw.T @ z)
        return float(tau.sum() + z @ z + c @ c)

    def _chol(self, tau: np.ndarray) -> np.ndarray | None:
        """The lower Cholesky factor (nw, nw) of S = diag(tau) - Q, None unless S > 0.

        The last CHOL_KEPT are kept (read only): a planning step asks up to six times for one
        tau's, and goes back to the warm start's after bounding the two starts.
        """
        return self._entry(tau)[0]

    def _entry(self, tau: np.ndarray) -> list:
        """[L, S^-1 or None] of ``tau`` (:meth:`_chol`), made on first use."""
        key = tau.tobytes()
        entry = self._factors.get(key)
        if entry is None:
            try:
                L = np.linalg.cholesky(np.diag(tau) - self.Q)
            except np.linalg.LinAlgError:
                L = None
            if len(self._factors) >= CHOL_KEPT:
                del self._factors[next(iter(self._factors))]  # the oldest
            entry = self._factors[key] = [L, None]
        return entry

    def _inverse(self, tau: np.ndarray) -> np.ndarray:
        """S^-1 (nw, nw) at an iterate from its factor (:meth:`_factor`), kept with it (read only).

        The lower bound and the Newton step of one iteration both need it at the same tau.
        """
        L = self._factor(tau)
        entry = self._entry(tau)
        if entry[1] is None:
            entry[1] = cho_solve((L, True), self._eye)
        return entry[1]

    def _factor(self, tau: np.ndarray) -> np.ndarray:
        """The Cholesky factor of S(tau) at an iterate, which keeps S > 0 (FRACTION)."""
        L = self._chol(tau)
        if L is None:
            raise np.linalg.LinAlgError("S(tau) is not positive definite at an interior iterate")
        return L

    def _merit(self, z0, G, tau, mu, penalty) -> float:
        """F_mu plus the L1 penalty (a function of G) of the soft rows; +inf unless S > 0."""
        z = z0 + self.Zv @ G
        L = self._chol(tau)
        if L is None:
            return np.inf
        c = solve_lower(L, self.Zw.T @ z)
        return float(tau.sum() + z @ z + c @ c - 2.0 * mu * np.log(np.diag(L)).sum() + penalty(G))

    def solve(self, z0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None = None,
              deadline: float | None = None, near: np.ndarray | None = None
              ) -> tuple[QpResult, float]:
        """Minimise the bound from z0 = Z0 e0 (nz,) subject to A G <= b (soft rows: L1 penalty).

        ``near`` (nv,): where the first QP looks for the rows nearest to binding
        (:meth:`_near_solve`), by default the last step's plan; a caller that knows a point
        nearer this problem's optimum (the keep-out stage's least-exposed plan) passes it. The
        optimum is the same either way (to solver tolerance); only the QPs it takes differ.

        Returns the result (G (nv,), status, largest slack) and the bound F; (failed, NaN) if
        even the first QP has no solution (``status`` says why).
        """
        if soft is not None and np.any(soft):
            As, bs = A[soft], b[soft]

            def penalty(G):  # the soft QP's slack cost at its optimal slack s = max(0, A G - b)
                s = np.maximum(As @ G - bs, 0.0)
                return SLACK_PENALTY * float(s.sum() + 0.5 * SLACK_QUADRATIC * s @ s)
        else:
            def penalty(G):
                return 0.0
        first = self._g_step(z0, self.tau, A, b, soft, self._G if near is None else near)
        if first.x is None:
            return first, np.nan
        G = first.x
        z = z0 + self.Zv @ G
        if not np.any(self.Q):  # no disturbance: the nominal problem, F = |z|^2 as tau -> 0
            return first, float(z @ z)
        # Start from the warm start or the diagonal closed form at this z, whichever bounds lower.
        starts = (self.tau, self.initial(self.Zw.T @ z))
        tau, F = min(zip(starts, (self.bound(z, t) for t in starts)), key=lambda start: start[1])
        # relaxed: the slack cost (1e8 per m) drives G, keep the first QP's
        if soft is not None and np.any(soft):
            self.tau = tau
            return QpResult(G, "optimal", first.slack), F
        mu = self._fitted_mu(z, tau, F)
        status, longest = "optimal", 0.0
        for k in range(MAX_NEWTON):
            t_start = time.perf_counter()
            if deadline is not None and t_start + longest > deadline:
                status = "deadline"  # the next iteration would end past the deadline
                break
            mu_start, mu_end = MU_START * F / self.nw, BOUND_TOL * F / self.nw
            mu = min(mu, mu_start)
            # Certified: F is within GAP_TOL F of the relaxation's optimum. The barrier's dual
            # point is nw mu from F even when centred, so with nw mu > GAP_TOL F it is not tried.
            if self.nw * mu <= GAP_TOL * F and \
                    self.certified(z0, G, tau, mu, A, b, soft, penalty, F):
                break
            step = self._newton(z0, G, tau, mu, A, b, soft, penalty)
            if step is None:  # the QP failed: keep the last (valid) iterate
                break
            dG, dtau, decrease = step
            if k == 0 and mu < mu_start and decrease > self.nw * mu:
                # far from centred for the fitted mu: centre from the largest instead
                mu = mu_start
                longest = max(longest, time.perf_counter() - t_start)
                continue
            if decrease <= mu:  # centred for this mu
                if mu <= mu_end:
                    break
                mu = max(MU_SHRINK * mu, mu_end)
                longest = max(longest, time.perf_counter() - t_start)
                continue
            a = self._max_step(tau, dtau)
            m0 = self._merit(z0, G, tau, mu, penalty)
            while a > 1e-10 and (self._merit(z0, G + a * dG, tau + a * dtau, mu, penalty)
                                 > m0 - 0.25 * a * decrease):
                a *= 0.5
            if a <= 1e-10:
                break
            G, tau = G + a * dG, tau + a * dtau
            F = self.bound(z0 + self.Zv @ G, tau)
            longest = max(longest, time.perf_counter() - t_start)
        self.tau, self._G = tau, G
        slack = (0.0 if soft is None
                 else float(np.max(np.maximum(A[soft] @ G - b[soft], 0.0), initial=0.0)))
        return QpResult(G, status, slack), F

    def lower_bound(self, z0, G, tau, mu, A, b, soft, penalty) -> float:
        """A lower bound on the relaxation's optimum (plus slack cost) from the dual of (*).

        The relaxed worst case for fixed G is max over [[1, w'], [w, X]] >= 0, diag X <= 1 of
        L = |z|^2 + 2 z'Zw w + <Q, X> (the Lagrange dual of the S-procedure, strong duality);
        so for any such (w, X), min over feasible G of L is below the optimum. The barrier's own
        dual point is w = u = S^-1 y, X = u u' + mu S^-1 (diag X = 1 exactly when centred),
        scaled by D = diag(max(1, diag X))^-1/2 into the feasible set. One QP in G with the
        constant Hessian 2 Zv'Zv.
        """
        return self._dual_minimum(z0, self._dual_point(z0, G, tau, mu), A, b, soft, penalty, G)

    def certified(self, z0, G, tau, mu, A, b, soft, penalty, F: float) -> bool:
        """Whether F (the bound at G, tau) is within GAP_TOL F of the relaxation's optimum.

        F + penalty(G) - :meth:`lower_bound` <= GAP_TOL F, the lower bound's QP solved only
        when it can succeed: the dual function of the barrier's dual point at the feasible G
        itself is at least its minimum over feasible G (the lower bound), so when even it
        leaves a gap above GAP_TOL F (by more than rounding, CERTIFY_MARGIN), the lower bound
        does too, and the answer (no) is the same without the QP.
        """
        dual = self._dual_point(z0, G, tau, mu)
        at_G = self._dual_value(z0 + self.Zv @ G, dual) + penalty(G)
        if F + penalty(G) - at_G > GAP_TOL * F * (1.0 + CERTIFY_MARGIN):
            return False
        low = self._dual_minimum(z0, dual, A, b, soft, penalty, G)
        return F + penalty(G) - low <= GAP_TOL * F

    def _dual_point(self, z0, G, tau, mu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The barrier's dual point at (G, tau), scaled feasible (:meth:`lower_bound`).

        Returns w (nw,), X (nw, nw) and Zw w (nz,).
        """
        y = self.Zw.T @ (z0 + self.Zv @ G)
        Si = self._inverse(tau)
        u = Si @ y
        X = np.outer(u, u) + mu * Si
        d = np.sqrt(np.maximum(np.diag(X), 1.0))
        w, X = u / d, X / np.outer(d, d)
        return w, X, self.Zw @ w

    def _dual_value(self, z: np.ndarray, dual: tuple) -> float:
        """The dual function |z|^2 + 2 z'Zw w + <Q, X> at cost output z (nz,), no slack cost."""
        _, X, zw = dual
        return float(z @ z + 2.0 * z @ zw + np.sum(self.Q * X))

    def _dual_minimum(self, z0, dual: tuple, A, b, soft, penalty, G) -> float:
        """The dual function plus slack cost minimised over A G <= b (one QP); -inf if none.

        G (nv,): the iterate of the dual point, where the QP looks for its binding rows.
        """
        zw = dual[2]
        res = self._near_solve(self.qp_lb_near, self.qp_lb, self.H_lb,
                               2.0 * self.Zv.T @ (z0 + zw), A, b, soft, G)
        if res.x is None:
            return -np.inf
        return self._dual_value(z0 + self.Zv @ res.x, dual) + penalty(res.x)

    def _fitted_mu(self, z: np.ndarray, tau: np.ndarray, F: float) -> float:
        """The barrier weight for which tau is most nearly centred, within [mu_end, mu_start].

        At a centred tau, g_t = 1 - u*u - mu diag(S^-1) = 0; the least-squares mu of that
        equation is d'(1 - u*u) / d'd with d = diag(S^-1). A warm start close to the optimum
        fits a small mu and needs no long path from a large one. S^-1 is the kept one of tau
        (:meth:`_inverse`), which the first certificate and Newton step ask for again.
        """
        Si = self._inverse(tau)
        u, d = Si @ (self.Zw.T @ z), np.diag(Si)
        fit = float(d @ (1.0 - u * u)) / float(d @ d)
        return min(max(fit, BOUND_TOL * F / self.nw), MU_START * F / self.nw)

    def _g_step(self, z0, tau, A, b, soft, G: np.ndarray | None) -> QpResult:
        """The QP in G for fixed tau: min |z|^2 + |C z|^2 (exact minimiser of F for this tau).

        G (nv,) or None: where its rows nearest to binding are ranked (:meth:`_near_solve`).
        """
        L = self._factor(tau)
        CP = solve_lower(L, self.P)
        Cz0 = solve_lower(L, self.Zw.T @ z0)
        H = 2.0 * (self.ZvZv + CP.T @ CP)
        f = 2.0 * (self.Zv.T @ z0 + CP.T @ Cz0)
        return self._near_solve(self.qp_near, self.qp, H, f, A, b, soft, G)

    def _newton(self, z0, G, tau, mu, A, b, soft, penalty):
        """Joint Newton step (dG, dtau) on F_mu under A (G + dG) <= b, its predicted decrease."""
        z = z0 + self.Zv @ G
        y = self.Zw.T @ z
        Si = self._inverse(tau)
        u = Si @ y
        SiP = Si @ self.P  # (nw, nv)
        g_G = 2.0 * (self.Zv.T @ z + self.P.T @ u)
        g_t = 1.0 - u * u - mu * np.diag(Si)
        H_GG = 2.0 * (self.ZvZv + self.P.T @ SiP)
        H_tG = -2.0 * u[:, None] * SiP  # (nw, nv)
        H_tt = 2.0 * np.outer(u, u) * Si + mu * Si * Si
        K = cho_factor(H_tt)
        if K is None:
            return None
        X = cho_solve(K, np.column_stack([H_tG, g_t]))
        H_red = H_GG - H_tG.T @ X[:, :-1]
        H_red = 0.5 * (H_red + H_red.T)
        g_red = g_G - H_tG.T @ X[:, -1]
        res = self._near_solve(self.qp_near, self.qp, H_red, g_red - H_red @ G, A, b, soft,
                               G)  # in G_new = G + dG
        if res.x is None:
            return None
        dG = res.x - G
        dtau = -(X[:, -1] + X[:, :-1] @ dG)
        decrease = -float(g_G @ dG + g_t @ dtau) - (penalty(res.x) - penalty(G))
        return dG, dtau, decrease

    def _near_solve(self, near: QpWorkspace, full: QpWorkspace, H, f, A, b, soft,
                    G: np.ndarray | None) -> QpResult:
        """``full.solve(H, f, A, b, soft)``, first tried over the rows nearest to binding at G.

        The NEAR_ROWS rows of least slack b - A G (per unit row norm) are solved alone (in the
        workspace ``near``); when their optimum satisfies every other row, it is the full QP's
        optimum (its KKT conditions hold with the other rows' multipliers zero, and H is
        definite: the optimum is unique), the same to solver tolerance. When not, and there
        are more than 4 NEAR_ROWS rows, the rows it violates join (:meth:`_grown`) and that QP
        is tried the same way. When the rows alone are infeasible (DAQP's proof, a dual ray), so
        is the full QP, which has them all: that verdict stands without the full QP. Otherwise,
        with soft rows, without G (nv,) or with few rows, the full QP is solved.
        """
        m = A.shape[0]
        if G is None or G.shape[0] != A.shape[1] or m <= 2 * NEAR_ROWS or \
                (soft is not None and np.any(soft)):
            return full.solve(H, f, A, b, soft)
        if self._rows is not A:  # one A per planning step: its rows' inverse norms, once
            norms = np.sqrt(np.einsum("ij,ij->i", A, A))
            self._rows, self._inv_norms = A, np.divide(1.0, norms, out=np.zeros(m),
                                                       where=norms > 0)
        slack = (b - A @ G) * self._inv_norms
        slack[self._inv_norms == 0] = np.inf  # 0 v <= b: never binding
        rows = np.sort(np.argpartition(slack, NEAR_ROWS)[:NEAR_ROWS])
        for tier in range(2 if m > 4 * NEAR_ROWS else 1):
            res = near.solve(H, f, A[rows], b[rows])
            if res.status == "infeasible":  # a subset of the rows admits no G: neither do all
                return res
            if res.x is None:
                break
            excess = A @ res.x - b
            excess[rows] = 0.0  # held by the solve, to its tolerance
            if float(excess.max()) <= 0.0:
                return res
            if tier == 0:
                rows = self._grown(rows, excess, slack)
        return full.solve(H, f, A, b, soft)

    @staticmethod
    def _grown(rows: np.ndarray, excess: np.ndarray, slack: np.ndarray) -> np.ndarray:
        """The rows (sorted) of a near-binding QP grown once: 2 NEAR_ROWS of them.

        ``rows`` (NEAR_ROWS,), the rows their optimum violates (``excess`` (m,) > 0; the worst
        NEAR_ROWS of them), then the nearest others by ``slack`` (m,). The first QP of a hard
        step (its rows ranked at the last step's plan) misses a binding row in nearly every
        hard step; so grown, about half of those misses need no full QP.
        """
        violated = np.flatnonzero(excess > 0.0)
        if len(violated) > NEAR_ROWS:
            violated = violated[np.argpartition(-excess[violated], NEAR_ROWS)[:NEAR_ROWS]]
        chosen = np.zeros(len(slack), bool)
        chosen[rows] = chosen[violated] = True
        rest = np.flatnonzero(~chosen)
        fill = 2 * NEAR_ROWS - int(chosen.sum())
        chosen[rest[np.argpartition(slack[rest], fill)[:fill]]] = True
        return np.flatnonzero(chosen)

    def _max_step(self, tau: np.ndarray, dtau: np.ndarray) -> float:
        """min(1, FRACTION x the longest step a with diag(tau + a dtau) - Q > 0).

        That is min(1, FRACTION / lam), lam the largest eigenvalue of -L^-1 diag(dtau) L^-T
        (S = L L'), 1 when lam <= FRACTION: so where Gershgorin's discs of that matrix (its
        lower triangle, the one the eigenvalue solver reads) lie below FRACTION by more than
        the solver's rounding, the step is 1 without the eigenvalues.
        """
        L = self._factor(tau)
        M = solve_lower(L, solve_lower(L, np.diag(dtau)).T)
        off = np.abs(np.tril(M, -1))
        radii = off.sum(axis=1) + off.sum(axis=0)  # of -M's lower triangle made symmetric
        diag = np.diag(M)
        if float(np.max(radii - diag)) + 1e-10 * float(np.max(radii + np.abs(diag))) <= FRACTION:
            return 1.0
        lam = float(np.linalg.eigvalsh(-M)[-1])
        return 1.0 if lam <= 0 else min(1.0, FRACTION / lam)
