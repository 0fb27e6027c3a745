"""What the three planners share: set-up, constraint assembly, relaxation and fallback.

A planner is built once per structure (horizon, weights, limits); each :meth:`MpcPlanner.plan`
call rebuilds only the enemy half-planes and the data that depend on the current estimate.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..assumptions import TIME_BUDGET_FRACTION, TIME_BUDGET_RESERVE
from ..constraints import EnemyConstraintBuilder, accel_box, speed_polygon
from ..model import NU, NX, POS, UPREV, VEL, ExtendedModel, Predictions, extended_model, riccati
from ..rules import (
    DEFLECTION,
    DEFLECTION_TRIGGER_DEG,
    HORIZON,
    MINMAX_METHODS,
    NONNEGATIVE,
    POSITIVE,
    PROPAGATIONS,
    TRIGGER,
    Rule,
    one_of,
)
from ..scenario import Scenario
from ..threads import blas_limited
from .qp import QP_SOLVERS, QpResult, QpWorkspace
from .screening import reach_distances, reachable_rows

log = logging.getLogger(__name__)


def _point(v) -> bool:
    return np.shape(v) == (2,) and bool(np.all(np.isfinite(v)))


@dataclass(frozen=True)
class PlannerSetup:
    """Everything a planner needs that does not change during a mission.

    Units: dt s, speed m/s, accel and disturbance bound m/s^2 per axis, angles degrees,
    target (2,) m ENU.
    """

    dt: float
    horizon: int
    q: float
    r: float
    speed_max: float
    accel_max: float
    target: np.ndarray
    deflection_deg: float = 0.0
    deflection_trigger_deg: float = DEFLECTION_TRIGGER_DEG
    disturbance_bound: float = 0.0
    solver: str = "daqp"
    minmax_method: str = "tau_qp"  # how minmax solves its relaxation: tau_qp (fast) | sdp (exact reference); minmax.py
    propagation: str = "closed_loop"  # disturbance propagation of minmax: closed_loop | open_loop
    time_budget: float | None = None  # s per planning step; None: TIME_BUDGET_FRACTION dt
    blas_threads: int | None = 1  # BLAS threads while planning (None: leave BLAS alone); threads.py

    def __post_init__(self):
        """Check every field against its rule (:data:`FIELD_RULES`); raise ValueError naming it."""
        for name in FIELD_RULES:
            reason = self.problem(name, getattr(self, name))
            if reason:
                raise ValueError(f"{name}: {reason}")

    @staticmethod
    def problem(name: str, value) -> str | None:
        """Why ``value`` is not valid for the field ``name`` (``expected ..., got ...``), or None."""
        return FIELD_RULES[name].reason(value)

    @property
    def budget_s(self) -> float:
        """The time budget of one step (s): ``time_budget``, else TIME_BUDGET_FRACTION dt."""
        return TIME_BUDGET_FRACTION * self.dt if self.time_budget is None else self.time_budget

    @classmethod
    def from_scenario(cls, s: Scenario, **overrides) -> "PlannerSetup":
        """The set-up of scenario ``s``, with ``overrides`` (None values ignored) replacing fields."""
        p = s.planner
        fields = dict(dt=p.dt, horizon=p.horizon, q=p.q, r=p.r, speed_max=s.uav.speed_max,
                      accel_max=s.uav.accel_max, target=np.asarray(s.target.position, float),
                      deflection_deg=p.deflection_deg, deflection_trigger_deg=p.deflection_trigger_deg,
                      disturbance_bound=s.disturbance_bound, time_budget=p.time_budget)
        fields.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**fields)


#: The rule of each PlannerSetup field.
FIELD_RULES: dict[str, Rule] = {
    "dt": POSITIVE, "horizon": HORIZON, "q": POSITIVE, "r": POSITIVE, "speed_max": POSITIVE,
    "accel_max": POSITIVE, "target": Rule("two finite numbers (m)", _point),
    "deflection_deg": DEFLECTION, "deflection_trigger_deg": TRIGGER,
    "disturbance_bound": NONNEGATIVE, "solver": one_of(QP_SOLVERS),
    "minmax_method": one_of(MINMAX_METHODS), "propagation": one_of(PROPAGATIONS),
    "time_budget": Rule("None or a finite number of seconds > 0", lambda v: v is None or POSITIVE.holds(v)),
    "blas_threads": Rule("None or an integer >= 1",
                         lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 1)),
}


@dataclass(frozen=True)
class EnemyObservation:
    """A platform as the planner sees it.

    Attributes
    ----------
    id : unique name (the deflection side is remembered per id).
    position : (2,) m, ENU.
    radius : planning radius r'_e = range + buffer (m).
    reach_speed : how fast it can close in (m/s): its speed limit while it pursues, else 0.
        The planner avoids the disc it can reach by prediction step k, radius + reach_speed k dt.
    """

    id: str
    position: np.ndarray
    radius: float
    reach_speed: float = 0.0

    @property
    def usable(self) -> bool:
        """Finite (2,) position, finite radius and reach speed >= 0: else the picture is corrupt."""
        p = np.asarray(self.position, float)
        return (p.shape == (2,) and bool(np.all(np.isfinite(p))) and np.isfinite(self.radius) and self.radius >= 0
                and np.isfinite(self.reach_speed) and self.reach_speed >= 0)


@dataclass(frozen=True)
class Plan:
    """One planning step's result.

    Attributes
    ----------
    u : (2,) acceleration command to apply from now (m/s^2, ENU).
    du : (2,) its increment over the previous input.
    path : (N, 2) predicted positions p_1..p_N (m).
    cost : the optimal objective (for minmax the worst-case bound t), NaN on fallback.
    status : optimal | deadline (minmax: best valid bound at the time budget) | relaxed (slack on
        enemy constraints) | fallback (clamped K_cl feedback).
    solve_ms : wall time of the whole step: constraint build, solve, extraction (ms).
    slack : largest enemy-constraint slack used (m), 0 unless relaxed.
    v : (2N,) the decision vector (dU for nominal, G for closed_loop and minmax).
    """

    u: np.ndarray
    du: np.ndarray
    path: np.ndarray
    cost: float
    status: str
    solve_ms: float
    slack: float = 0.0
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))


class MpcPlanner:
    """Base class: subclasses choose the predictions and may replace :meth:`_optimise`."""

    name = "base"

    def __init__(self, setup: PlannerSetup):
        self.setup = setup
        self.deadline: float | None = None  # of the step being planned (time.perf_counter() s)
        N = setup.horizon
        self.model: ExtendedModel = extended_model(setup.dt, setup.disturbance_bound)
        self.K, self.P = riccati(self.model, setup.q, setup.r)
        self.pred: Predictions = self._predictions()
        self.x_ref = np.concatenate([setup.target, np.zeros(NX - 2)])
        self.enemies = EnemyConstraintBuilder(np.deg2rad(setup.deflection_deg),
                                              np.deg2rad(setup.deflection_trigger_deg))
        pr = self.pred
        # Cost output z = Z0 e0 + Zv v + Zw W with J = |z|^2 (5.7/6.8 with terminal cost on e_N).
        L = np.linalg.cholesky(self.P)
        last = slice((N - 1) * NX, N * NX)

        def stack(M_e: np.ndarray, M_u: np.ndarray) -> np.ndarray:
            pos = pr.position_rows(M_e).reshape(2 * N, -1)
            return np.vstack([np.sqrt(setup.q) * pos, np.sqrt(setup.r) * M_u, L.T @ M_e[last]])

        self.Z0, self.Zv, self.Zw = stack(pr.Te, pr.Tu), stack(pr.Se, pr.Su), stack(pr.We, pr.Wu)
        self.H = 2 * self.Zv.T @ self.Zv
        self._qp = QpWorkspace(setup.solver)  # warm-started from the previous step's active set
        # Static state constraints over the horizon (speed polygon on v_k, accel box on u_{k-1}).
        self.Se_pos, self.Te_pos, self.We_pos = (pr.position_rows(M) for M in (pr.Se, pr.Te, pr.We))
        sp_a, sp_b = speed_polygon(setup.speed_max)
        ac_a, ac_b = accel_box(setup.accel_max)
        rows, offs = [], []
        for k in range(N):
            for a_blk, b_blk, part in ((sp_a, sp_b, VEL), (ac_a, ac_b, UPREV)):
                M = np.zeros((len(b_blk), N * NX))
                M[:, k * NX + part.start:k * NX + part.stop] = a_blk
                rows.append(M)
                offs.append(b_blk)
        Ms = np.vstack(rows)
        self.static_v, self.static_e0 = Ms @ pr.Se, Ms @ pr.Te
        self.static_b = np.concatenate(offs) - self.tightening_rows(Ms @ pr.We)

    # --- hooks --------------------------------------------------------------------------

    def _predictions(self) -> Predictions:
        raise NotImplementedError

    def tightening_rows(self, MW: np.ndarray) -> np.ndarray:
        """Constraint tightening zeta = |M Omega| 1 (7.28); zero for the non-robust planners."""
        return np.zeros(MW.shape[0])

    def _optimise(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None) -> tuple[QpResult, float]:
        """Minimise the nominal cost |Z0 e0 + Zv v|^2 subject to A v <= b. Returns (result, cost)."""
        z0 = self.Z0 @ e0
        res = self._qp.solve(self.H, 2 * self.Zv.T @ z0, A, b, soft)
        cost = float(np.sum((z0 + self.Zv @ res.x) ** 2)) if res.x is not None else np.nan
        return res, cost

    # --- the step -----------------------------------------------------------------------

    def enemy_halfplanes(self, x: np.ndarray, enemies: list[EnemyObservation]) -> tuple[np.ndarray, np.ndarray]:
        """Enemy half-planes n_j . p_k <= c_jk on p_1..p_N (5.14-5.16): normals (nE, 2), offsets (nE, N) m."""
        N = self.setup.horizon
        planes = [self.enemies.build(x[POS], x[VEL], e.id, np.asarray(e.position, float), e.radius)
                  for e in enemies]
        normals = np.array([h.normal for h in planes]).reshape(-1, 2)  # (nE, 2)
        # A pursuer closes in by up to reach_speed per second; the UAV needs at most
        # (speed_max + reach_speed) / accel_max to turn its own closing speed around, so the
        # half-plane at step k is shifted out by reach_speed min(k dt, that time) (5.15).
        vr = np.array([e.reach_speed for e in enemies])[:, None]
        t_turn = (self.setup.speed_max + vr) / self.setup.accel_max
        reach = vr * np.minimum(self.setup.dt * np.arange(1, N + 1), t_turn)  # (nE, N) m
        return normals, np.array([h.offset for h in planes]).reshape(-1, 1) - reach

    def enemy_rows(self, x: np.ndarray, enemies: list[EnemyObservation]) -> tuple[np.ndarray, np.ndarray]:
        """Enemy half-planes (5.14-5.16) held over the horizon, as rows in v: (m, 2N), (m,).

        Only the m <= nE N rows the UAV can reach within the horizon (:mod:`.screening`).
        """
        N = self.setup.horizon
        if not enemies:
            return np.zeros((0, NU * N)), np.zeros(0)
        normals, offsets = self.enemy_halfplanes(x, enemies)
        zeta = self.tightening_rows(np.einsum("jd,kdw->jkw", normals, self.We_pos).reshape(len(enemies) * N, -1))
        keep = reachable_rows(normals, offsets - zeta.reshape(-1, N), x[POS],
                              reach_distances(x[VEL], self.setup.speed_max, self.setup.dt, N)).ravel()
        offsets = offsets - (normals @ self.setup.target)[:, None]  # error coords
        e0 = x - self.x_ref
        A = np.einsum("jd,kdv->jkv", normals, self.Se_pos).reshape(-1, NU * N)
        free = np.einsum("jd,kdv,v->jk", normals, self.Te_pos, e0)
        return A[keep], ((offsets - free).ravel() - zeta)[keep]

    def constraints(self, x: np.ndarray, enemies: list[EnemyObservation]) -> tuple[np.ndarray, np.ndarray, int]:
        """All rows A v <= b at the estimate x (6,): static rows first, then the enemy rows.

        Returns A (m, 2N), b (m,) and the number of enemy rows (the last ones, softened on relaxation).
        """
        Ae, be = self.enemy_rows(x, enemies)
        A = np.vstack([self.static_v, Ae])
        b = np.concatenate([self.static_b - self.static_e0 @ (x - self.x_ref), be])
        return A, b, len(be)

    @blas_limited
    def plan(self, x: np.ndarray, enemies: list[EnemyObservation]) -> Plan:
        """Plan from the state estimate x (6,) = [p, v, u_prev] against the observed platforms.

        Never raises on bad numbers and never returns a non-finite or out-of-limit command: a
        non-finite estimate, an unusable platform (:attr:`EnemyObservation.usable`), problem data
        that overflow, a solver that fails, raises or returns non-finite values all give the
        clamped K_cl fallback.
        """
        t0 = time.perf_counter()
        self.deadline = t0 + (1 - TIME_BUDGET_RESERVE) * self.setup.budget_s  # the robust planner stops before it
        x = np.asarray(x, float)
        e0 = x - self.x_ref
        if not np.all(np.isfinite(x)) or not all(e.usable for e in enemies):
            return self._fallback(x, e0, t0)
        A, b, n_enemy = self.constraints(x, enemies)
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):  # |x| near the float limit
            return self._fallback(x, e0, t0)
        res, cost = self._solve(e0, A, b, None)
        status = "deadline" if res.status == "deadline" else "optimal"
        if res.x is None:
            soft = np.concatenate([np.zeros(len(self.static_b), bool), np.ones(n_enemy, bool)])
            res, cost = self._solve(e0, A, b, soft)
            status = "relaxed"
        if res.x is None:
            return self._fallback(x, e0, t0)
        v = res.x
        dU = self.pred.Tu @ e0 + self.pred.Su @ v
        E = self.pred.Te @ e0 + self.pred.Se @ v
        path = E.reshape(-1, NX)[:, POS] + self.setup.target
        a = self.setup.accel_max  # the solver's tolerance may overshoot the limit by ~1e-7
        u = np.clip(x[UPREV] + dU[:NU], -a, a)
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(path))):
            return self._fallback(x, e0, t0)
        return Plan(u, u - x[UPREV], path, cost, status, 1e3 * (time.perf_counter() - t0), res.slack, v)

    def fallback(self, x: np.ndarray) -> Plan:
        """The clamped K_cl fallback of :meth:`plan` at the state x (6,), without solving (e.g. stale inputs)."""
        x = np.asarray(x, float)
        return self._fallback(x, x - self.x_ref, time.perf_counter())

    def _solve(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None) -> tuple[QpResult, float]:
        """:meth:`_optimise`; a solver that raises or returns a non-finite point counts as failed."""
        try:
            res, cost = self._optimise(e0, A, b, soft)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:  # Clarabel's Rust panics arrive as pyo3 PanicException(BaseException)
            log.warning("%s planner: the solver raised %s: %s", self.name, type(exc).__name__, exc)
            return QpResult(None, "failed"), np.nan
        if res.x is not None and not np.all(np.isfinite(res.x)):
            return QpResult(None, "failed"), np.nan
        return res, cost

    def _fallback(self, x: np.ndarray, e0: np.ndarray, t0: float) -> Plan:
        """The stabilising feedback du = -K_cl e0, clamped to the limits.

        First to the per-axis acceleration limit; then, if that would take the next velocity
        v + dt u past speed_max, to the acceleration that brings it back onto the speed circle
        (clipped again): the saturated feedback alone accelerates towards the target without
        bound, and a speed beyond the planner's reach leaves every later step infeasible.
        Zero acceleration if the estimate is not finite or the feedback overflows.
        """
        a, dt, vmax = self.setup.accel_max, self.setup.dt, self.setup.speed_max
        u = np.zeros(NU)
        if np.all(np.isfinite(x)):
            with np.errstate(over="ignore", invalid="ignore"):  # overflow is caught below
                u = np.clip(x[UPREV] - self.K @ e0, -a, a)
            v_next = x[VEL] + dt * u
            speed = float(np.hypot(*v_next))
            if speed > vmax:
                with np.errstate(over="ignore", invalid="ignore"):
                    u = np.clip((v_next * (vmax / speed) - x[VEL]) / dt, -a, a)
            if not np.all(np.isfinite(u)):  # the feedback overflowed
                u = np.zeros(NU)
        prev = x[UPREV] if np.all(np.isfinite(x[UPREV])) else np.zeros(NU)
        path = np.tile(x[POS], (self.setup.horizon, 1))
        return Plan(u, u - prev, path, np.nan, "fallback", 1e3 * (time.perf_counter() - t0))
