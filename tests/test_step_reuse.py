"""What a planning step keeps between the calls that ask for it again is what they would compute.

Claims: the estimation tightening the range rows keep per covariance is the one of the
covariance asked about, also when the caller changes its matrix in place or comes back to an
earlier one; the escape scores an aircraft's filter keeps from its last question are those
of the question asked, whatever the caller did with the last answer; the Cholesky factors
and inverses minmax keeps per multiplier vector tau are those of that tau, also after more
taus than it keeps; the work minmax skips (a certificate that cannot succeed, the
eigenvalues of a full Newton step, the rows far from binding) would have given the answers
it uses instead. (That plans are unchanged, to the bit,
is tests/test_pipeline.py's claim.)
"""

import numpy as np
import pytest

from uav_mpc.layouts import draw_layouts
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.qp import QpWorkspace, solve_qp
from uav_mpc.planners.safety import Escapes, Reach, escape_margins
from uav_mpc.planners.tau_qp import CHOL_KEPT, FRACTION, GAP_TOL, TauQp, solve_lower
from uav_mpc.simulation import simulate


def spd(rng, n=6):
    """A random symmetric positive definite (n, n) matrix."""
    M = rng.normal(size=(n, n))
    return M @ M.T + n * np.eye(n)


def fresh_bound(kappa, P, T):
    """kappa sqrt(largest eigenvalue of T_k P T_k'), per k: the tightening from scratch."""
    return np.array([kappa * np.sqrt(np.linalg.eigvalsh(Tk @ P @ Tk.T)[-1]) for Tk in T])


def test_the_kept_estimation_bound_is_that_of_the_covariance_asked_about(scenario):
    planner = make_planner("nominal", PlannerSetup.from_scenario(scenario("thesis-7.1")))
    ranges = planner.rows["ranges"]
    kappa = planner.setup.estimation_kappa
    assert kappa > 0
    rng = np.random.default_rng(3)
    P1, P2 = spd(rng), 4.0 * spd(rng)
    for P in (P1, P2, P1):
        for T in (ranges.Tcov_pos, ranges.Tcov_first):
            got = ranges.estimation_bound(P, T)
            np.testing.assert_allclose(got, fresh_bound(kappa, P, T), rtol=1e-9)
    before = ranges.estimation_bound(P1, ranges.Tcov_pos).copy()
    P1 *= 9.0  # the same array changed in place: its bound triples
    np.testing.assert_allclose(ranges.estimation_bound(P1, ranges.Tcov_pos), 3.0 * before,
                               rtol=1e-9)


def test_the_kept_escape_scores_are_those_of_the_question_asked():
    """An aircraft's escapes (rate-limited, roll lag, wind): asked again the same question, the
    scores and headings are the ones computed afresh, new arrays; any other question (each
    argument changed in turn) is answered afresh."""
    def escapes():
        return Escapes(46.0, 20.0, 25.0, 8.0, 0.6, np.array([3.0, -4.0]), jerk_max=6.0,
                       dt=0.2, lag=0.5)

    kept = escapes()
    p, v, u = np.array([0.0, 0.0]), np.array([30.0, 5.0]), np.array([0.5, -2.0])
    reach = Reach(np.array([[400.0, 100.0], [-300.0, 250.0]]), np.array([150.0, 120.0]),
                  np.array([0.0, 15.0]))
    asked = dict(p=p, v=v, t0=1.0, reach=reach, margin=12.0, u=u, air_top=33.0)
    first = escape_margins(escapes=kept, **asked)
    for a in first:
        a[:] = np.nan  # what a caller does with its answer is not kept
    again = escape_margins(escapes=kept, **asked)
    fresh = escape_margins(escapes=escapes(), **asked)
    assert all(np.array_equal(a, b) for a, b in zip(again, fresh))
    changed = dict(p=p + 1.0, v=v + 1.0, t0=2.0, margin=11.0, u=None, air_top=None,
                   reach=Reach(reach.centres, reach.radii, np.array([0.0, 14.0])))
    for name, value in changed.items():
        question = {**asked, name: value}
        got = escape_margins(escapes=kept, **question)
        want = escape_margins(escapes=escapes(), **question)
        assert all(np.array_equal(a, b) for a, b in zip(got, want)), name
        if name != "margin":  # (the margin counts only where a dash meets a disc: not here)
            assert not np.array_equal(got[0], fresh[0]), name


def test_minmax_keeps_the_factors_of_each_tau_it_is_asked_about(scenario):
    planner = make_planner("minmax", PlannerSetup.from_scenario(scenario("thesis-7.1"),
                                                                horizon=5))
    tq = planner._tau_qp
    rng = np.random.default_rng(4)
    taus = [tq.initial(rng.uniform(0.0, 50.0, tq.nw)) for _ in range(CHOL_KEPT + 2)]
    for tau in taus + taus[::-1]:  # more than are kept, then back to the evicted ones
        S = np.diag(tau) - tq.Q
        np.testing.assert_allclose(tq._chol(tau) @ tq._chol(tau).T, S, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(tq._inverse(tau) @ S, np.eye(tq.nw), atol=1e-8)
    assert tq._chol(np.diag(tq.Q) - 1.0) is None  # S not positive definite: no factor


@pytest.mark.slow
def test_the_work_minmax_skips_would_have_given_the_same_answers():
    """On a ringed mission (steps near pursuers and the target, many Newton iterations): the
    certificate decided without its QP is the one the QP gives, and the Newton step length
    found without the eigenvalues is the one they give, to the bit; both shortcuts are taken."""
    asked = {"certified": [], "step": []}
    solved, spectra = [], []  # the certificates' QPs, the step lengths' eigenvalue solves
    original_certified, original_step = TauQp.certified, TauQp._max_step
    original_minimum, eigvalsh = TauQp._dual_minimum, np.linalg.eigvalsh

    def certified(self, z0, G, tau, mu, A, b, soft, penalty, F):
        got = original_certified(self, z0, G, tau, mu, A, b, soft, penalty, F)
        qps = len(solved)
        low = self.lower_bound(z0, G, tau, mu, A, b, soft, penalty)
        asked["certified"].append((got, F + penalty(G) - low <= GAP_TOL * F))
        del solved[qps:]  # the check's QP, not the certificate's
        return got

    def max_step(self, tau, dtau):
        with pytest.MonkeyPatch.context() as counted:
            counted.setattr(np.linalg, "eigvalsh", lambda M: spectra.append(1) or eigvalsh(M))
            got = original_step(self, tau, dtau)
        L = self._factor(tau)
        lam = float(eigvalsh(-solve_lower(L, solve_lower(L, np.diag(dtau)).T))[-1])
        asked["step"].append((got, 1.0 if lam <= 0 else min(1.0, FRACTION / lam)))
        return got

    s = draw_layouts(3, 104, "ringed")[2]  # lured a long time: most steps iterate
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(TauQp, "certified", certified)
        mp.setattr(TauQp, "_max_step", max_step)
        mp.setattr(TauQp, "_dual_minimum", lambda *a: solved.append(1) or original_minimum(*a))
        simulate(s, mode="minmax", horizon=20, time_budget=1e6)
    for name, pairs in asked.items():
        assert pairs and all(got == full for got, full in pairs), name
    # taken: certificates refused without their QP, and full steps without the eigenvalues
    assert len(asked["certified"]) - len(solved) > 10
    assert len(asked["step"]) - len(spectra) > 10


def _fly_watching_near_solves(scenario, watch) -> None:
    """Fly `scenario` in minmax (N = 20, no time budget), calling `watch(near, full, H, f, A, b,
    soft, got, used)` after every `TauQp._near_solve`; `used` lists the QP workspaces it solved
    (`near`, and `full` where it fell back to every row)."""
    original, solve = TauQp._near_solve, QpWorkspace.solve

    def near_solve(self, near, full, H, f, A, b, soft, G):
        used = []
        with pytest.MonkeyPatch.context() as seen:
            seen.setattr(QpWorkspace, "solve", lambda ws, *a: used.append(ws) or solve(ws, *a))
            got = original(self, near, full, H, f, A, b, soft, G)
        watch(near, full, H, f, A, b, soft, got, used)
        return got

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(TauQp, "_near_solve", near_solve)
        simulate(scenario, mode="minmax", horizon=20, time_budget=1e6)


@pytest.mark.slow
def test_a_qp_solved_over_the_rows_nearest_to_binding_is_the_full_qps_optimum():
    """On a ringed mission: every QP of minmax's path that is solved over the rows nearest to
    binding has the optimum of the full QP (every row, solved from scratch) to solver
    tolerance and keeps every row; most are settled so, and the full QP is solved where a row
    left out would be violated."""
    errors, settled = [], []

    def watch(near, full, H, f, A, b, soft, got, used):
        if near in used and got.x is not None:
            settled.append(full not in used)
            exact = solve_qp(H, f, A, b, "daqp", soft)
            errors.append(float(np.max(np.abs(got.x - exact.x)))
                          / max(1.0, float(np.max(np.abs(exact.x)))))
            assert np.all(A @ got.x <= b + 1e-6 * np.maximum(1.0, np.abs(b)))

    _fly_watching_near_solves(draw_layouts(3, 104, "ringed")[2], watch)
    assert len(settled) > 100 and max(errors) < 1e-6
    assert 0.5 * len(settled) < sum(settled) < len(settled)  # mostly, not always


@pytest.mark.slow
def test_where_the_rows_nearest_to_binding_admit_no_plan_neither_do_all_the_rows():
    """On a ringed mission boxed in for minutes: every verdict "infeasible" that minmax's path
    took from the rows nearest to binding alone (the full QP not solved) is the full QP's."""
    proved = []

    def watch(near, full, H, f, A, b, soft, got, used):
        if got.status == "infeasible" and full not in used:
            proved.append(solve_qp(H, f, A, b, "daqp", soft).status)

    _fly_watching_near_solves(draw_layouts(2, 9633, "ringed")[1], watch)
    assert proved and all(status == "infeasible" for status in proved)
