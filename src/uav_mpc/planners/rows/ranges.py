"""Range rows: keep every predicted position p_1..p_N out of every platform's planning radius.

Each platform j adds half-planes a_jk . p_k <= c_jk (a unit normal, c in m), one per step k
(:meth:`RangeRows.halfplanes`: the thesis's tangents 5.14-5.16 or the along-plan tangents to
the predicted discs of :mod:`..enemy_motion`), written in the decision vector v through the
position predictions p_k = x_ref + Te_pos e0 + Se_pos v + We_pos W:

    a_jk' Se_pos,k v <= c_jk - a_jk . x_ref - a_jk' Te_pos,k e0 - zeta_jk
                        - kappa sqrt(a' Sigma_k a),

zeta the mode's disturbance tightening (7.28) and the last term the estimation tightening.
These are the soft rows: on relaxation the keep-out stage enters them least (:mod:`..keep_out`).
Only the rows the UAV can reach within the horizon are kept (:mod:`..screening`).
"""

from __future__ import annotations

import numpy as np

from ...assumptions import ESCAPE_TIME_S
from ...constraints import EnemyConstraintBuilder, along_plan_normals
from ...model import NU, NX, POS, VEL, open_loop_predictions
from ..enemy_motion import predict_platforms, reach_margins
from ..observation import EnemyObservation
from ..screening import far_platforms, reach_distances, reachable_rows
from ..step import RowBlock, StepData


class RangeRows:
    """The range rows of a planner; remembers each platform's deflection side between steps.

    Attributes
    ----------
    deflection : the head-on deflection and its sticky sides (5.17).
    Se_esc, Te_esc, We_esc : (2, .) maps of v, e0 and W to the escape point p_N + T v_N,
        T = ESCAPE_TIME_S.
    Tcov_pos : (N, 2, 6), Tcov_esc : (2, 6): the estimate carried open loop, T_k = A^k, to
        p_k and to the escape point (the same estimation tightening in every mode, Sec. 6.4).
    Tcov_first : (1, 2, 6) the map to p_1 alone (the safety filter's margin).
    """

    name = "ranges"

    def __init__(self, planner):
        setup, pr, N = planner.setup, planner.pred, planner.setup.horizon
        self.planner, self.setup = planner, setup
        self.deflection = EnemyConstraintBuilder(np.deg2rad(setup.deflection_deg),
                                                 np.deg2rad(setup.deflection_trigger_deg))
        # The escape rows act on p_N + ESCAPE_TIME_S v_N: (2, .) maps of e0, v and W.
        last = slice((N - 1) * NX, N * NX)
        coast = np.hstack([np.eye(2), ESCAPE_TIME_S * np.eye(2), np.zeros((2, NX - 4))])
        self.Se_esc, self.Te_esc, self.We_esc = (coast @ M[last] for M in (pr.Se, pr.Te, pr.We))
        # The estimation error is carried over the horizon open loop, T_k = A^k, in every mode:
        # the same tightening for nominal and closed_loop keeps their common minimiser (Sec. 6.4).
        free = open_loop_predictions(planner.model, N).Te
        self.Tcov_pos, self.Tcov_esc = pr.position_rows(free), coast @ free[last]
        self.Tcov_first, self._Tcov_esc = self.Tcov_pos[:1], self.Tcov_esc[None]
        # what _carried and estimation_bound gave for these maps at the last covariance (bytes):
        # a step asks for them at every problem build and in the safety filter
        self._memo_key: bytes = b""
        self._memo: dict[tuple[str, int], np.ndarray] = {}
        # The largest disturbance tightening of any unit row on p_k (N,) and on the escape point:
        # |n' w_i| <= |w_i| column by column (the platform screening's bound).
        self._zeta_bound = planner.tightening_rows(np.linalg.norm(planner.We_pos, axis=1))
        self._zeta_esc_bound = float(
            planner.tightening_rows(np.linalg.norm(self.We_esc, axis=0)[None])[0])

    def rows(self, step: StepData) -> RowBlock:
        """The range rows at ``step.x`` about ``step.ref``, soft."""
        A, b, margins, steps, owners = self.enemy_rows(step.x, step.enemies, step.covariance,
                                                       step.ref)
        return RowBlock(A, b, True, margins, steps, owners)

    def halfplanes(self, x: np.ndarray, enemies: list[EnemyObservation],
                   ref: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Enemy half-planes a_jk . p_k <= c_jk on p_1..p_N, and their margins.

        Returns normals (nE, N, 2), offsets (nE, N) m, and the reach margins (nE, N) m included
        in the offsets (what is not the range itself).

        ``thesis``: one tangent per platform at the current position (5.14), held over the
        horizon, the platform held still and its half-plane shifted out by what it can reach
        (5.15). ``along_plan``: per step, the tangent at the reference path ``ref`` (N, 2)
        (default :meth:`..base.MpcPlanner.reference_path`) to the predicted disc
        (:mod:`..enemy_motion`).
        """
        N = self.setup.horizon
        if self.setup.constraints == "thesis":
            planes = [self.deflection.build(x[POS], x[VEL], e.id, np.asarray(e.position, float),
                                            e.radius)
                      for e in enemies]
            normals = np.array([h.normal for h in planes]).reshape(-1, 1, 2)
            # A pursuer closes in by up to reach_speed per second; the UAV needs at most
            # (speed_max + reach_speed) / accel_max to turn its own closing speed around, so the
            # half-plane at step k is shifted out by reach_speed min(k dt, that time) (5.15).
            vr = np.array([e.reach_speed for e in enemies])[:, None]
            t_turn = (self.setup.speed_max + vr) / self.setup.accel_max
            reach = vr * np.minimum(self.setup.dt * np.arange(1, N + 1), t_turn)  # (nE, N) m
            offsets = np.array([h.offset for h in planes]).reshape(-1, 1) - reach
            return np.repeat(normals, N, axis=1), offsets, reach
        ref = self.planner.reference_path(x) if ref is None else ref
        positions = np.array([e.position for e in enemies], float).reshape(-1, 2)
        centres, margins = predict_platforms(
            positions,
            np.array([e.reach_speed for e in enemies], float),
            np.array([e.threat_speed for e in enemies], float),
            np.array([e.pursuit_gain for e in enemies], float),
            np.vstack([x[POS], ref[:-1]]), self.setup.dt)
        radii = np.array([e.radius for e in enemies], float)[:, None] + margins
        angles = self.deflection.angles(x[POS], x[VEL], [e.id for e in enemies], positions)
        n = along_plan_normals(x[POS], ref, centres, radii, angles)
        return -n, -(np.einsum("jkd,jkd->jk", n, centres) + radii), margins

    def enemy_rows(self, x: np.ndarray, enemies: list[EnemyObservation],
                   covariance: np.ndarray | None = None, ref: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Enemy half-planes (:meth:`halfplanes`) as rows in v, with their margins.

        Returns A (m, 2N), b (m,), each row's margin (m,) m: how far its b lies inside the
        planning radius (reach, estimation and disturbance tightening; inf for the escape rows,
        which are no range at all), each row's prediction step (m,) int, 0..N-1 (escape
        rows 0: as urgent as the first step, :mod:`..stages.keep_out`) and each row's platform
        (m,) int, its index in ``enemies``.

        Only the rows the UAV can reach within the horizon (:mod:`..screening`), each screened
        with every shift and tightening applied; an escape row bounds p_N + T v_N, which lies
        within D_N + T max(speed_max, |v_0|) of p_0. ``along_plan`` drops a platform's step rows
        only all together (none reachable): dropping single implied steps leaves the same
        feasible set but changes the solver's path by its tolerance, and that tipped the
        head-on-0 mission's symmetric stall (the thesis's Fig. 5.6) into a pass.

        Each row is tightened by the disturbance (the mode's ``tightening_rows``) and by the
        estimation error: kappa sqrt(a' Sigma_k a), Sigma_k = T_k P T_k' the covariance
        ``covariance`` (6, 6) of the estimate carried to p_k open loop, T_k = A^k.

        With ``along_plan`` each mobile platform adds an escape row after the nE N step rows:
        coasting on from p_N at v_N for ESCAPE_TIME_S must stay outside its step-N half-plane
        moved out by what it can close in that time, threat_speed ESCAPE_TIME_S (m).

        With ``along_plan`` the platforms :func:`..screening.far_platforms` finds out of reach
        are dropped before their rows are built (the same rows as without, to the bit).
        """
        if self.setup.constraints == "along_plan" and enemies:
            ref = self.planner.reference_path(x) if ref is None else ref
            near = self.near_platforms(x, enemies, covariance, ref)
            if len(near) < len(enemies):
                A, b, margins, steps, owners = self.all_rows(x, [enemies[j] for j in near],
                                                             covariance, ref)
                return A, b, margins, steps, near[owners]
        return self.all_rows(x, enemies, covariance, ref)

    def near_platforms(self, x: np.ndarray, enemies: list[EnemyObservation],
                       covariance: np.ndarray | None, ref: np.ndarray) -> np.ndarray:
        """Indices of the platforms :func:`..screening.far_platforms` keeps.

        About the reference ref (N, 2).
        """
        s, N = self.setup, self.setup.horizon
        positions = np.array([e.position for e in enemies], float).reshape(-1, 2)
        reach = np.array([e.reach_speed for e in enemies], float)
        threat = np.array([e.threat_speed for e in enemies], float)
        radii = (np.array([e.radius for e in enemies], float)[:, None]
                 + reach_margins(threat, s.dt, N))
        angles = self.deflection.angles(x[POS], x[VEL], [e.id for e in enemies], positions)
        est = self.estimation_bound(covariance, self.Tcov_pos)
        est_esc = self.estimation_bound(covariance, self._Tcov_esc)[0]
        D = reach_distances(x[VEL], s.speed_max, s.dt, N)
        need = radii + est + self._zeta_bound + D
        coast = self._coast_reach(x, D)
        escape = radii[:, -1] + threat * ESCAPE_TIME_S + est_esc + self._zeta_esc_bound + coast
        need[:, -1] = np.where(threat > 0, np.maximum(need[:, -1], escape), need[:, -1])
        drift = reach[:, None] * (s.dt * np.arange(1, N + 1))
        spread = float(np.max(np.hypot(*(ref - x[POS]).T)))
        return np.flatnonzero(~far_platforms(x[POS], positions, drift, spread, angles, radii,
                                             need))

    def _coast_reach(self, x: np.ndarray, D: np.ndarray) -> float:
        """How far p_N + ESCAPE_TIME_S v_N can be from p_0 (m), D the reach D_1..D_N (N,)."""
        return float(D[-1] + ESCAPE_TIME_S * max(self.setup.speed_max, float(np.hypot(*x[VEL]))))

    def _kept(self, what: str, covariance: np.ndarray, T: np.ndarray, compute) -> np.ndarray:
        """``compute()``, kept (read only) per covariance for the maps T of this object.

        Within a step the covariance is the same at every problem build; the result is the one
        ``compute`` gives, bit for bit. Other maps T (not the attributes) are computed each time.
        """
        if not any(T is M for M in (self.Tcov_pos, self._Tcov_esc, self.Tcov_first)):
            return compute()
        key = covariance.tobytes()
        if key != self._memo_key:
            self._memo_key, self._memo = key, {}
        out = self._memo.get((what, id(T)))
        if out is None:
            out = self._memo[(what, id(T))] = compute()
            out.flags.writeable = False
        return out

    def _carried(self, covariance: np.ndarray, T: np.ndarray) -> np.ndarray:
        """Sigma_k = T_k P T_k' (K, 2, 2): the covariance P (6, 6) carried by each T (K, 2, 6)."""
        return self._kept("carried", covariance, T,
                          lambda: np.einsum("kdv,vw,kew->kde", T, covariance, T))

    def estimation_bound(self, covariance: np.ndarray | None, T: np.ndarray) -> np.ndarray:
        """The largest estimation tightening kappa sqrt(a' T P T' a) of a unit row a: (K,) m.

        One per T (K, 2, 6).
        """
        if covariance is None or self.setup.estimation_kappa <= 0:
            return np.zeros(len(T))

        def bound() -> np.ndarray:
            sigma = self._carried(covariance, T)
            a, c, off = sigma[:, 0, 0], sigma[:, 1, 1], 0.5 * (sigma[:, 0, 1] + sigma[:, 1, 0])
            # the largest eigenvalue of the symmetric part
            top = 0.5 * (a + c) + np.hypot(0.5 * (a - c), off)
            return self.setup.estimation_kappa * np.sqrt(np.maximum(top, 0.0))
        return self._kept("bound", covariance, T, bound)

    def all_rows(self, x: np.ndarray, enemies: list[EnemyObservation],
                 covariance: np.ndarray | None, ref: np.ndarray | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`enemy_rows` of every platform in ``enemies``."""
        N = self.setup.horizon
        if not enemies:
            return (np.zeros((0, NU * N)), np.zeros(0), np.zeros(0), np.zeros(0, int),
                    np.zeros(0, int))
        normals, offsets, margins = self.halfplanes(x, enemies, ref)
        # (nE, N): absolute bound = error-coords bound + this
        to_abs = _dot2(normals, self.planner.x_ref[:2])
        offsets = offsets - to_abs  # error coords
        # (N, 2, .) maps to p_1..p_N
        Se, Te, We = self.planner.Se_pos, self.planner.Te_pos, self.planner.We_pos
        if self.setup.constraints == "along_plan":
            vr = np.array([e.threat_speed for e in enemies])
            chasing = np.flatnonzero(vr > 0)
            esc_n = normals[chasing, -1]
            esc_b = offsets[chasing, -1] - vr[chasing] * ESCAPE_TIME_S
        e0 = x - self.planner.x_ref
        A = np.einsum("jkd,kdv->jkv", normals, Se).reshape(-1, NU * N)
        free = _dot2(normals, np.einsum("kdv,v->kd", Te, e0))
        zeta = (self.planner.tightening_rows(
                    np.einsum("jkd,kdw->jkw", normals, We).reshape(len(enemies) * N, -1))
                if self.planner.tightens else np.zeros(len(enemies) * N))
        b = offsets - free
        if covariance is not None and self.setup.estimation_kappa > 0:
            sigma = self._carried(covariance, self.Tcov_pos)  # (N, 2, 2)
            spread = _dot2(normals, np.einsum("kde,jke->jkd", sigma, normals))
            tightened = self.setup.estimation_kappa * np.sqrt(np.maximum(spread, 0.0))
            b, margins = b - tightened, margins + tightened
        b, margins = b.ravel() - zeta, margins.ravel() + zeta
        D = reach_distances(x[VEL], self.setup.speed_max, self.setup.dt, N)
        keep = reachable_rows(normals, b.reshape(free.shape) + free + to_abs, x[POS], D)
        if self.setup.constraints == "along_plan":  # whole platforms only (docstring)
            keep = np.repeat(keep.any(axis=1, keepdims=True), N, axis=1)
        keep = keep.ravel()
        A, b, margins = A[keep], b[keep], margins[keep]
        row = np.arange(len(enemies) * N)  # row j N + k: platform j, step k
        steps, owners = (row % N)[keep], (row // N)[keep]
        if self.setup.constraints == "along_plan" and len(chasing):
            A_esc = np.einsum("jd,dv->jv", esc_n, self.Se_esc)
            free_esc = _dot2(esc_n, self.Te_esc @ e0)
            b_esc = esc_b - free_esc - self.planner.tightening_rows(
                np.einsum("jd,dw->jw", esc_n, self.We_esc))
            if covariance is not None and self.setup.estimation_kappa > 0:
                sigma_esc = self._carried(covariance, self._Tcov_esc)[0]
                spread = _dot2(esc_n, np.einsum("de,je->jd", sigma_esc, esc_n))
                b_esc = b_esc - self.setup.estimation_kappa * np.sqrt(np.maximum(spread, 0.0))
            coast = self._coast_reach(x, D)
            bound = b_esc + free_esc + _dot2(esc_n, self.planner.x_ref[:2])  # on p_N + T v_N
            near = reachable_rows(esc_n, bound[:, None], x[POS], np.array([coast])).ravel()
            A, b = np.vstack([A, A_esc[near]]), np.concatenate([b, b_esc[near]])
            margins = np.concatenate([margins, np.full(int(near.sum()), np.inf)])
            steps = np.concatenate([steps, np.zeros(int(near.sum()), int)])
            owners = np.concatenate([owners, chasing[near]])
        return A, b, margins, steps, owners


def _dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot product a . b over the last axis, of length 2 (broadcast).

    The same bits whatever the batch.

    A platform's rows must not depend on which other platforms are in the batch (platform
    screening); a matrix product may round differently with the number of rows.
    """
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
