"""What the three planners share: set-up, constraint assembly, relaxation and fallback.

A planner is built once per structure (horizon, weights, limits); each :meth:`MpcPlanner.plan`
call rebuilds only the enemy half-planes and the data that depend on the current estimate.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..assumptions import (
    DEFAULT_PURSUIT_GAIN,
    ESCAPE_TIME_S,
    ESTIMATION_KAPPA,
    KEEP_OUT_RANGE_WEIGHT,
    KEEP_OUT_STEP_WEIGHT,
    SAFETY_MARGIN_M,
    SCP_MAX_SOLVES,
    SCP_TOLERANCE_M,
    TIME_BUDGET_FRACTION,
    TIME_BUDGET_RESERVE,
)
from ..collector import paused
from ..constraints import EnemyConstraintBuilder, accel_box, along_plan_normals, speed_polygon
from ..model import (
    NU,
    NX,
    POS,
    UPREV,
    VEL,
    ExtendedModel,
    Predictions,
    extended_model,
    open_loop_predictions,
    riccati,
)
from ..rules import (
    CONSTRAINT_CONSTRUCTIONS,
    DEFLECTION,
    DEFLECTION_TRIGGER_DEG,
    HORIZON,
    INFEASIBLE_POLICIES,
    MINMAX_METHODS,
    NONNEGATIVE,
    OPTIONAL_POSITIVE,
    POSITIVE,
    PROPAGATIONS,
    ROUTES,
    SAFETY_FILTERS,
    TRIGGER,
    Rule,
    one_of,
)
from ..scenario import Scenario
from ..threads import blas_limited
from .enemy_motion import predict_platforms, reach_margins
from .envelope import EnvelopeRows
from .escape import best_escape
from .qp import QP_SOLVERS, QpResult, QpWorkspace
from .route import Discs, Route
from .safety import Reach, SafetyFilter, escape_states
from .screening import far_platforms, reach_distances, reachable_rows, reachable_speed_rows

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
    estimation_kappa: float = ESTIMATION_KAPPA  # kappa of the estimation-error tightening
    constraints: str = "along_plan"  # enemy half-planes: along_plan | thesis (5.14-5.16)
    on_infeasible: str = "keep_out"  # hard problem infeasible: keep_out | push_through
    scp_max_solves: int = SCP_MAX_SOLVES  # solves per step of the along-plan linearisation
    route: str = "graph"  # goal layer above the horizon: graph (route.py) | none (the target)
    # The aircraft's envelope (envelope.py): 0 / None leave a row out (the thesis's unicycle).
    speed_min: float = 0.0  # m/s, least airspeed along the track
    air_speed_max: float | None = None  # m/s, most airspeed along the track
    accel_normal_max: float | None = None  # m/s^2, normal to the track (the bank limit)
    accel_forward_max: float | None = None  # m/s^2, along the track (full thrust)
    accel_brake_max: float | None = None  # m/s^2, against the track (idle and drag)
    jerk_max: float | None = None  # m/s^3 per axis: |du| <= jerk_max dt (the roll rate)
    wind: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (2,) m/s ENU, steady, air moves to
    # safety filter: reachable (safety.py) | none (the plan as solved); None: reachable with a
    # route, none without one (the thesis's planner flies as the thesis's)
    safety: str | None = None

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
        # uav.speed_max is the airspeed limit: in wind the ground speed reaches it plus the wind
        wind = float(np.hypot(*s.wind.velocity))
        air_max = s.uav.speed_max if wind > 0 or s.plant.model != "unicycle" else None
        fields = dict(dt=p.dt, horizon=p.horizon, q=p.q, r=p.r, speed_max=s.uav.speed_max + wind,
                      air_speed_max=air_max,
                      accel_max=s.uav.accel_max, target=np.asarray(s.target.position, float),
                      deflection_deg=p.deflection_deg, deflection_trigger_deg=p.deflection_trigger_deg,
                      disturbance_bound=s.disturbance_bound, time_budget=p.time_budget,

                      estimation_kappa=p.estimation_kappa, constraints=p.constraints,
                      on_infeasible=p.on_infeasible, route=p.route, **s.uav.envelope(),
                      wind=s.wind.velocity)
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
    "estimation_kappa": NONNEGATIVE, "constraints": one_of(CONSTRAINT_CONSTRUCTIONS),
    "on_infeasible": one_of(INFEASIBLE_POLICIES),
    "scp_max_solves": Rule("an integer >= 1", lambda v: isinstance(v, int) and v >= 1),
    "route": one_of(ROUTES), "speed_min": NONNEGATIVE, "air_speed_max": OPTIONAL_POSITIVE,
    "accel_normal_max": OPTIONAL_POSITIVE, "accel_forward_max": OPTIONAL_POSITIVE,
    "accel_brake_max": OPTIONAL_POSITIVE, "jerk_max": OPTIONAL_POSITIVE,
    "wind": Rule("two finite numbers (m/s)", _point), "safety": Rule(
        f"None or one of {', '.join(SAFETY_FILTERS)}", lambda v: v is None or v in SAFETY_FILTERS),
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
    pursuit_gain : K_e of its pursuit law (1/s, 4.2), with which ``along_plan`` predicts it.
    speed_max : its top speed if mobile, pursuing or not (m/s); ``along_plan`` keeps the margins
        and escape rows of a dormant mobile platform at this speed (it may wake up). 0: unknown,
        only ``reach_speed`` counts.
        ``thesis`` constraints hold it still and avoid the disc it can reach by step k,
        radius + reach_speed k dt (5.15).
    """

    id: str
    position: np.ndarray
    radius: float
    reach_speed: float = 0.0
    pursuit_gain: float = DEFAULT_PURSUIT_GAIN
    speed_max: float = 0.0

    @property
    def threat_speed(self) -> float:
        """The speed (m/s) at which it may close in within a horizon: max(reach_speed, speed_max)."""
        return max(self.reach_speed, self.speed_max)

    @property
    def usable(self) -> bool:
        """Finite (2,) position, finite radius, reach speed >= 0 and gain > 0: else the picture is corrupt."""
        p = np.asarray(self.position, float)
        # math.isfinite on the scalars: numpy's costs ~1 us each, for every platform every step
        return (p.shape == (2,) and math.isfinite(p[0]) and math.isfinite(p[1])
                and math.isfinite(self.radius) and self.radius >= 0
                and math.isfinite(self.reach_speed) and self.reach_speed >= 0
                and math.isfinite(self.pursuit_gain) and self.pursuit_gain > 0
                and math.isfinite(self.speed_max) and self.speed_max >= 0)


@dataclass(frozen=True)
class Plan:
    """One planning step's result.

    Attributes
    ----------
    u : (2,) acceleration command to apply from now (m/s^2, ENU).
    du : (2,) its increment over the previous input.
    path : (N, 2) predicted positions p_1..p_N (m).
    cost : the optimal objective (for minmax the worst-case bound t), NaN on fallback.
    status : optimal | deadline (a plan that keeps out, returned when the step's time budget ran
        out: minmax's best valid bound, or the last along-plan linearisation) | relaxed (the hard
        problem had no solution: the least-exposed plan, or the thesis's push-through with
        ``on_infeasible='push_through'``) | fallback (the tail of the last solved plan, or the
        clamped K_cl feedback when there is none) | escape (the safety filter found no escape
        certified from where the plan leads: the command is the filter's escape, :mod:`.safety`).
    solve_ms : wall time of the whole step: constraint build, solve, extraction (ms).
    slack : largest enemy-constraint slack used (m), 0 unless relaxed.
    v : (2N,) the decision vector (dU for nominal, G for closed_loop and minmax).
    inputs : (N, 2) planned accelerations u_0..u_{N-1} (m/s^2, ENU), u_0 = ``u`` before clamping.
    solves : QP problems solved this step (along-plan re-linearisations, keep-out stages).
    goal : (2,) the point the step steered to (m, ENU): the target, or the route's goal.
    route : how that goal was chosen (:mod:`.route`: direct | route | flee), "" without a route.
    """

    u: np.ndarray
    du: np.ndarray
    path: np.ndarray
    cost: float
    status: str
    solve_ms: float
    slack: float = 0.0
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inputs: np.ndarray = field(default_factory=lambda: np.zeros((0, NU)))
    solves: int = 0
    goal: np.ndarray | None = None
    route: str = ""


class MpcPlanner:
    """Base class: subclasses choose the predictions and may replace :meth:`_optimise`."""

    name = "base"
    #: Whether :meth:`tightening_rows` tightens at all: the per-step rows skip it when not.
    tightens = False

    def __init__(self, setup: PlannerSetup):
        self.setup = setup
        self.deadline: float | None = None  # of the step being planned (time.perf_counter() s)
        self._longest_solve = 0.0  # s, the longest solve of the step being planned (past_deadline)
        N = setup.horizon
        self.model: ExtendedModel = extended_model(setup.dt, setup.disturbance_bound)
        self.K, self.P = riccati(self.model, setup.q, setup.r)
        self.pred: Predictions = self._predictions()
        self.x_ref = np.concatenate([setup.target, np.zeros(NX - 2)])  # its position: the goal
        self.route = (None if setup.route == "none"
                      else Route(setup.target, setup.speed_max, setup.accel_max))
        filtered = setup.safety == "reachable" or (setup.safety is None and self.route is not None)
        self.safety = (SafetyFilter(setup.dt, setup.speed_max, setup.accel_max) if filtered
                       else None)
        self._time = -setup.dt  # mission time of the step being planned (s), counted by plan()
        # the platforms of the last plan, and the UAV's position (2,) m then (prepare's default)
        self._seen: list[EnemyObservation] = []
        self._seen_from = np.zeros(2)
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
        # The keep-out stage 1 (least exposure): its own workspace, its slacks as simple bounds.
        self._qp_exposure = QpWorkspace(setup.solver)
        self._H_exposure = 1e-6 * np.eye(self.Zv.shape[1])
        # The last solved plan: states x_0..x_N (N+1, 6) from the step it was made, and the number
        # of steps since (the fallback flies it, along_plan linearises about it).
        self._tail: np.ndarray | None = None
        self._age = 0
        # Static state constraints over the horizon (speed polygon on v_k, accel box on u_{k-1}).
        self.Se_pos, self.Te_pos, self.We_pos = (pr.position_rows(M) for M in (pr.Se, pr.Te, pr.We))
        # The route keeps the robust planner's tube out of the ranges too: the widest worst-case
        # position deviation over the horizon, zeta (7.28) of the position rows in 16 bearings
        # (m; 0 for the planners that do not tighten by the disturbance).
        bearings = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        rows = np.einsum("sd,kdw->skw", np.column_stack([np.cos(bearings), np.sin(bearings)]),
                         self.We_pos).reshape(-1, self.We_pos.shape[-1])
        self.route_tube = float(self.tightening_rows(rows).max(initial=0.0))
        # The escape rows act on p_N + ESCAPE_TIME_S v_N: (2, .) maps of e0, v and W.
        last = slice((N - 1) * NX, N * NX)
        coast = np.hstack([np.eye(2), ESCAPE_TIME_S * np.eye(2), np.zeros((2, NX - 4))])
        self.Se_esc, self.Te_esc, self.We_esc = (coast @ M[last] for M in (pr.Se, pr.Te, pr.We))
        # The estimation error is carried over the horizon open loop, T_k = A^k, in every mode:
        # the same tightening for nominal and closed_loop keeps their common minimiser (Sec. 6.4).
        free = open_loop_predictions(self.model, N).Te
        self.Tcov_pos, self.Tcov_esc = pr.position_rows(free), coast @ free[last]
        # The largest disturbance tightening of any unit row on p_k (N,) and on the escape point:
        # |n' w_i| <= |w_i| column by column (the platform screening's bound).
        self._zeta_bound = self.tightening_rows(np.linalg.norm(self.We_pos, axis=1))
        self._zeta_esc_bound = float(self.tightening_rows(np.linalg.norm(self.We_esc, axis=0)[None])[0])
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
        # Each static row's velocity normal and step k = 1..N (speed rows; 0 and no normal for
        # the acceleration rows, always kept), for :func:`.screening.reachable_speed_rows`.
        per_step = len(sp_b) + len(ac_b)
        speed = np.tile(np.arange(per_step) < len(sp_b), N)
        self._static_normals = np.tile(np.vstack([sp_a, np.zeros_like(ac_a)]), (N, 1))
        self._static_steps = np.where(speed, np.repeat(np.arange(1, N + 1), per_step), 0)
        self.envelope = EnvelopeRows(setup, pr)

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

    def reference_path(self, x: np.ndarray) -> np.ndarray:
        """The UAV positions p_1..p_N (N, 2) m about which ``along_plan`` linearises.

        The last solved plan shifted to now (held at constant velocity past its end), or, without one or
        when the UAV is more than SCP_TOLERANCE_M from where it predicted, the straight line at
        the current velocity.
        """
        if self._tail is not None:
            tail = self._tail_states(self._age)
            if np.hypot(*(tail[0, POS] - x[POS])) <= SCP_TOLERANCE_M:
                return tail[1:, POS]
        return x[POS] + np.outer(self.setup.dt * np.arange(1, self.setup.horizon + 1), x[VEL])

    def enemy_halfplanes(self, x: np.ndarray, enemies: list[EnemyObservation],
                         ref: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Enemy half-planes a_jk . p_k <= c_jk on p_1..p_N, and their margins.

        Returns normals (nE, N, 2), offsets (nE, N) m, and the reach margins (nE, N) m included
        in the offsets (what is not the range itself).

        ``thesis``: one tangent per platform at the current position (5.14), held over the
        horizon, the platform held still and its half-plane shifted out by what it can reach
        (5.15). ``along_plan``: per step, the tangent at the reference path ``ref`` (N, 2)
        (default :meth:`reference_path`) to the platform's predicted disc (:mod:`.enemy_motion`).
        """
        N = self.setup.horizon
        if self.setup.constraints == "thesis":
            planes = [self.enemies.build(x[POS], x[VEL], e.id, np.asarray(e.position, float), e.radius)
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
        ref = self.reference_path(x) if ref is None else ref
        positions = np.array([e.position for e in enemies], float).reshape(-1, 2)
        centres, margins = predict_platforms(
            positions,
            np.array([e.reach_speed for e in enemies], float), np.array([e.threat_speed for e in enemies], float),
            np.array([e.pursuit_gain for e in enemies], float),
            np.vstack([x[POS], ref[:-1]]), self.setup.dt)
        radii = np.array([e.radius for e in enemies], float)[:, None] + margins
        angles = self.enemies.angles(x[POS], x[VEL], [e.id for e in enemies], positions)
        n = along_plan_normals(x[POS], ref, centres, radii, angles)
        return -n, -(np.einsum("jkd,jkd->jk", n, centres) + radii), margins

    def enemy_rows(self, x: np.ndarray, enemies: list[EnemyObservation], covariance: np.ndarray | None = None,
                   ref: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Enemy half-planes (:meth:`enemy_halfplanes`) as rows in v, with their margins.

        Returns A (m, 2N), b (m,), each row's margin (m,) m: how far its b lies inside the
        planning radius (reach, estimation and disturbance tightening; inf for the escape rows,
        which are no range at all), each row's prediction step (m,) int, 0..N-1 (escape
        rows 0: as urgent as the first step, :meth:`_least_exposed`) and each row's platform
        (m,) int, its index in ``enemies``.

        Only the rows the UAV can reach within the horizon (:mod:`.screening`), each screened
        with every shift and tightening applied; an escape row bounds p_N + T v_N, which lies
        within D_N + T max(speed_max, |v_0|) of p_0. ``along_plan`` drops a platform's step rows
        only all together (none reachable): dropping single implied steps leaves the same
        feasible set but changes the solver's path by its tolerance, and that tipped the
        head-on-0 mission's symmetric stall (the thesis's Fig. 5.6) into a pass.

        Each row is tightened by the disturbance (:meth:`tightening_rows`) and by the estimation
        error: kappa sqrt(a' Sigma_k a), Sigma_k = T_k P T_k' the covariance ``covariance`` (6, 6)
        of the estimate carried to p_k open loop, T_k = A^k.

        With ``along_plan`` each mobile platform adds an escape row after the nE N step rows:
        coasting on from p_N at v_N for ESCAPE_TIME_S must stay outside its step-N half-plane
        moved out by what it can close in that time, threat_speed ESCAPE_TIME_S (m).

        With ``along_plan`` the platforms :func:`.screening.far_platforms` finds out of reach
        are dropped before their rows are built (the same rows as without, to the bit).
        """
        if self.setup.constraints == "along_plan" and enemies:
            ref = self.reference_path(x) if ref is None else ref
            near = self._near_platforms(x, enemies, covariance, ref)
            if len(near) < len(enemies):
                A, b, margins, steps, owners = self._enemy_rows(x, [enemies[j] for j in near], covariance, ref)
                return A, b, margins, steps, near[owners]
        return self._enemy_rows(x, enemies, covariance, ref)

    def _near_platforms(self, x: np.ndarray, enemies: list[EnemyObservation], covariance: np.ndarray | None,
                        ref: np.ndarray) -> np.ndarray:
        """Indices of the platforms :func:`.screening.far_platforms` keeps, the reference ref (N, 2)."""
        s, N = self.setup, self.setup.horizon
        positions = np.array([e.position for e in enemies], float).reshape(-1, 2)
        reach = np.array([e.reach_speed for e in enemies], float)
        threat = np.array([e.threat_speed for e in enemies], float)
        radii = np.array([e.radius for e in enemies], float)[:, None] + reach_margins(threat, s.dt, N)
        angles = self.enemies.angles(x[POS], x[VEL], [e.id for e in enemies], positions)
        est = self._estimation_bound(covariance, self.Tcov_pos)
        est_esc = self._estimation_bound(covariance, self.Tcov_esc[None])[0]
        D = reach_distances(x[VEL], s.speed_max, s.dt, N)
        need = radii + est + self._zeta_bound + D
        coast = self._coast_reach(x, D)
        escape = radii[:, -1] + threat * ESCAPE_TIME_S + est_esc + self._zeta_esc_bound + coast
        need[:, -1] = np.where(threat > 0, np.maximum(need[:, -1], escape), need[:, -1])
        drift = reach[:, None] * (s.dt * np.arange(1, N + 1))
        spread = float(np.max(np.hypot(*(ref - x[POS]).T)))
        return np.flatnonzero(~far_platforms(x[POS], positions, drift, spread, angles, radii, need))

    def _coast_reach(self, x: np.ndarray, D: np.ndarray) -> float:
        """How far p_N + ESCAPE_TIME_S v_N can be from p_0 (m), D the reach D_1..D_N (N,)."""
        return float(D[-1] + ESCAPE_TIME_S * max(self.setup.speed_max, float(np.hypot(*x[VEL]))))

    @staticmethod
    def _carried(covariance: np.ndarray, T: np.ndarray) -> np.ndarray:
        """Sigma_k = T_k P T_k' (K, 2, 2): the estimate's covariance P (6, 6) carried by each T (K, 2, 6)."""
        return np.einsum("kdv,vw,kew->kde", T, covariance, T)

    def _estimation_bound(self, covariance: np.ndarray | None, T: np.ndarray) -> np.ndarray:
        """The largest estimation tightening kappa sqrt(a' T P T' a) of a unit row a, each T (K, 2, 6): (K,) m."""
        if covariance is None or self.setup.estimation_kappa <= 0:
            return np.zeros(len(T))
        sigma = self._carried(covariance, T)
        a, c, off = sigma[:, 0, 0], sigma[:, 1, 1], 0.5 * (sigma[:, 0, 1] + sigma[:, 1, 0])
        top = 0.5 * (a + c) + np.hypot(0.5 * (a - c), off)  # the largest eigenvalue, symmetric part
        return self.setup.estimation_kappa * np.sqrt(np.maximum(top, 0.0))

    def _enemy_rows(self, x: np.ndarray, enemies: list[EnemyObservation], covariance: np.ndarray | None,
                    ref: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`enemy_rows` of every platform in ``enemies``."""
        N = self.setup.horizon
        if not enemies:
            return np.zeros((0, NU * N)), np.zeros(0), np.zeros(0), np.zeros(0, int), np.zeros(0, int)
        normals, offsets, margins = self.enemy_halfplanes(x, enemies, ref)
        to_abs = _dot2(normals, self.x_ref[:2])  # (nE, N): absolute bound = error-coords bound + this
        offsets = offsets - to_abs  # error coords
        Se, Te, We = self.Se_pos, self.Te_pos, self.We_pos  # (N, 2, .) maps to p_1..p_N
        if self.setup.constraints == "along_plan":
            vr = np.array([e.threat_speed for e in enemies])
            chasing = np.flatnonzero(vr > 0)
            esc_n = normals[chasing, -1]
            esc_b = offsets[chasing, -1] - vr[chasing] * ESCAPE_TIME_S
        e0 = x - self.x_ref
        A = np.einsum("jkd,kdv->jkv", normals, Se).reshape(-1, NU * N)
        free = _dot2(normals, np.einsum("kdv,v->kd", Te, e0))
        zeta = (self.tightening_rows(np.einsum("jkd,kdw->jkw", normals, We).reshape(len(enemies) * N, -1))
                if self.tightens else np.zeros(len(enemies) * N))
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
            b_esc = esc_b - free_esc - self.tightening_rows(np.einsum("jd,dw->jw", esc_n, self.We_esc))
            if covariance is not None and self.setup.estimation_kappa > 0:
                sigma_esc = self._carried(covariance, self.Tcov_esc[None])[0]
                spread = _dot2(esc_n, np.einsum("de,je->jd", sigma_esc, esc_n))
                b_esc = b_esc - self.setup.estimation_kappa * np.sqrt(np.maximum(spread, 0.0))
            coast = self._coast_reach(x, D)
            bound = b_esc + free_esc + _dot2(esc_n, self.x_ref[:2])  # on p_N + T v_N
            near = reachable_rows(esc_n, bound[:, None], x[POS], np.array([coast])).ravel()
            A, b = np.vstack([A, A_esc[near]]), np.concatenate([b, b_esc[near]])
            margins = np.concatenate([margins, np.full(int(near.sum()), np.inf)])
            steps = np.concatenate([steps, np.zeros(int(near.sum()), int)])
            owners = np.concatenate([owners, chasing[near]])
        return A, b, margins, steps, owners

    def constraints(self, x: np.ndarray, enemies: list[EnemyObservation], covariance: np.ndarray | None = None,
                    ref: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int]:
        """All rows A v <= b at the estimate x (6,): static rows first, then the enemy rows.

        The speed rows the acceleration limit keeps out of reach are left out
        (:func:`.screening.reachable_speed_rows`): the same feasible set.

        Returns A (m, 2N), b (m,) and the number of enemy rows (the last ones, softened on relaxation).
        """
        A, b, n_enemy, _ = self._constraints(x, enemies, covariance, ref)
        return A, b, n_enemy

    def _constraints(self, x, enemies, covariance, ref) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
        """:meth:`constraints` and the enemy rows' (margins, steps, owners) (:meth:`enemy_rows`)."""
        Ae, be, *rows = self.enemy_rows(x, enemies, covariance, ref)
        keep = reachable_speed_rows(self._static_normals, self._static_steps, self.static_b,
                                    x[VEL], self.setup.dt, self.setup.accel_max)
        Av, bv = self._envelope_rows(x, ref)
        A = np.vstack([self.static_v[keep], Av, Ae])
        b = np.concatenate([(self.static_b - self.static_e0 @ (x - self.x_ref))[keep], bv, be])
        return A, b, len(be), tuple(rows)

    def _envelope_rows(self, x: np.ndarray, ref: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The aircraft's envelope rows (:mod:`.envelope`) along ``ref`` (default: the reference path)."""
        if not self.envelope.active:
            return np.zeros((0, self.Zv.shape[1])), np.zeros(0)
        ref = self.reference_path(x) if ref is None else ref
        return self.envelope.rows(x, x - self.x_ref, ref, self.x_ref[:2])

    @paused
    @blas_limited
    def plan(self, x: np.ndarray, enemies: list[EnemyObservation], covariance: np.ndarray | None = None) -> Plan:
        """Plan from the state estimate x (6,) = [p, v, u_prev] against the observed platforms.

        ``covariance`` (6, 6) is the estimate's covariance (the Kalman P, m^2 and (m/s)^2 blocks);
        the enemy constraints are tightened by it (:meth:`enemy_rows`); None: no tightening.

        With ``along_plan`` constraints the problem is solved about the reference path, and
        re-linearised about its own solution while that moved more than SCP_TOLERANCE_M, at most
        ``scp_max_solves`` solves; if infeasible, once more about the best escape manoeuvre
        (:mod:`.escape`). When the hard problem has no solution, ``keep_out`` flies the
        least-exposed plan (:meth:`_least_exposed`) and ``push_through`` the thesis's L1-relaxed one;
        when the solver fails (not infeasible), the fallback.

        Time budget: no further stage starts that would end past the step's :attr:`deadline`
        (one as long as the step's longest solve so far, :meth:`past_deadline`): no
        re-linearisation (the last solution keeps out: status ``deadline``), no escape re-solve,
        no keep-out stage 2 (the least-exposed plan itself is flown); minmax's iterations stop
        at their best valid bound (``deadline``). The keep-out stage 1 (one QP) always runs when
        the hard problem had no solution: it alone knows the least-exposed way out.

        Never raises on bad numbers and never returns a non-finite or out-of-limit command: a
        non-finite estimate or covariance, an unusable platform (:attr:`EnemyObservation.usable`),
        problem data that overflow, a solver that fails, raises or returns non-finite values all
        give the fallback (:meth:`fallback`).
        """
        t0 = time.perf_counter()
        self.deadline = t0 + (1 - TIME_BUDGET_RESERVE) * self.setup.budget_s  # the robust planner stops before it
        self._longest_solve = 0.0
        x = np.asarray(x, float)
        self._age += 1
        self._time += self.setup.dt
        if covariance is not None:
            covariance = np.asarray(covariance, float)
        if not np.all(np.isfinite(x)) or not all(e.usable for e in enemies) or not _usable_covariance(covariance):
            return self._fallback(x, x - self.x_ref, t0)
        self._steer(x, enemies)
        e0 = x - self.x_ref
        ref = self.reference_path(x) if enemies else None  # the first linearisation's, found once
        best, solves, verdict, cut = None, 0, "infeasible", False
        for i in range(1 if self.setup.constraints == "thesis" else self.setup.scp_max_solves):
            if i and self.past_deadline():  # no time to re-linearise: the last plan keeps out too
                cut = True
                break
            A, b, n_enemy, rows = self._constraints(x, enemies, covariance, ref)
            if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):  # |x| near the float limit
                return self._fallback(x, e0, t0)
            if best is None:
                first = (A, b, n_enemy, rows)
            res, cost = self._solve(e0, A, b, None)
            solves += 1
            if res.x is None:
                verdict = res.status
                break
            best = (res, cost)
            if res.status == "deadline":  # minmax stopped at its best valid bound
                cut = True
                break
            if not enemies:  # nothing to linearise
                break
            path = self._states(e0, res.x)[1:, POS]
            if np.max(np.hypot(*(path - ref).T)) <= SCP_TOLERANCE_M:
                break
            ref = path
        if best is None and verdict != "infeasible":  # the solver failed: no relaxation either
            return self._fallback(x, e0, t0)
        if best is None and self.setup.constraints == "along_plan" and enemies and not self.past_deadline():
            first = self._constraints(x, enemies, covariance, self._escape_reference(x, enemies))
            res, cost = self._solve(e0, *first[:2], None)
            solves += 1
            best = (res, cost) if res.x is not None else None
            cut = res.status == "deadline"
        status = "deadline" if cut else "optimal"
        if best is None:
            A, b, n_enemy, rows = first
            soft = np.arange(len(b)) >= len(b) - n_enemy  # the enemy rows, last
            if self.setup.on_infeasible == "keep_out":
                best, stages = self._least_exposed(e0, A, b, soft, rows)
                solves += stages
            else:
                best = self._solve(e0, A, b, soft)
                solves += 1
            status = "relaxed"
        res, cost = best
        if res.x is None or not np.isfinite(cost):  # no solution, or one whose numbers overflowed
            return self._fallback(x, e0, t0)
        v = res.x
        states = self._states(e0, v)
        a = self.setup.accel_max  # the solver's tolerance may overshoot the limit by ~1e-7
        u = np.clip(states[1, UPREV], -a, a)
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(states))):
            return self._fallback(x, e0, t0)
        self._tail, self._age = states, 0
        if status == "relaxed" and self.route is not None:
            self.route.alarm()  # no plan kept out: turn away from the pursuers for a while
        escape = self._escape(states, x, enemies, covariance)
        if escape is not None:
            return replace(escape, solve_ms=1e3 * (time.perf_counter() - t0), solves=solves)
        return Plan(u, u - x[UPREV], states[1:, POS], cost, status, 1e3 * (time.perf_counter() - t0), res.slack, v,
                    states[1:, UPREV], solves, self.x_ref[:2].copy(), self._route_kind())

    def _escape(self, states: np.ndarray, x: np.ndarray, enemies: list[EnemyObservation],
                covariance: np.ndarray | None) -> Plan | None:
        """The safety filter's verdict on the plan of ``states`` (N+1, 6): None, or the escape.

        :class:`.safety.SafetyFilter` against every platform's reachable disc (planning radius,
        top speed), with SAFETY_MARGIN_M plus the estimate's kappa sigma as margin. The escape
        flown becomes the last plan (the next step linearises about it) and the route flees.
        """
        if self.safety is None or not enemies:
            return None
        reach = Reach(np.array([e.position for e in enemies], float),
                      np.array([e.radius for e in enemies], float),
                      np.array([e.threat_speed for e in enemies], float))
        margin = SAFETY_MARGIN_M + float(self._estimation_bound(covariance, self.Tcov_pos[:1])[0])
        u = self.safety.check(states, x, reach, margin, self.x_ref[:2])
        if u is None:
            return None
        s = self.setup
        tail = escape_states(x, self.safety.last.heading, s.dt, s.horizon, s.speed_max, s.accel_max)
        tail[1, UPREV] = u
        self._tail, self._age = tail, 0
        if self.route is not None:
            self.route.alarm()
        return Plan(u, u - x[UPREV], tail[1:, POS], np.nan, "escape", 0.0, inputs=tail[1:, UPREV],
                    goal=self.x_ref[:2].copy(), route=self._route_kind())

    def prepare(self, x_next: np.ndarray | None = None,
                enemies: list[EnemyObservation] | None = None) -> None:
        """The preparation phase of the next step: call it once the command of :meth:`plan` went out.

        The route's goal for the next step (:meth:`.route.Route.prepare`) from ``x_next`` (6,),
        by default the state the last plan predicts for it (x_1), against ``enemies`` as they
        will be then, by default the platforms of the last plan with each active pursuer moved
        one step by its pursuit law (4.2) towards the UAV's last estimate, as the defences move;
        the next :meth:`plan` keeps that choice and aims from its own estimate if it still
        holds (:meth:`.route.Route.steer`), so the route's search is not part of the command's
        delay. Without a route, platforms or
        a plan made this step (a fallback), nothing is prepared.
        """
        if x_next is None and self._tail is not None and self._age == 0:
            x_next = self._tail[1]
        seen = self._seen if enemies is None else enemies
        if self.route is None or not seen or x_next is None:
            return
        discs = self._discs(seen)
        if enemies is None:  # where the pursuers will be at the next step
            centres, _ = predict_platforms(discs.centres, discs.chasing, discs.speeds, discs.gains,
                                           self._seen_from[None], self.setup.dt)
            discs = replace(discs, centres=centres[:, 0])
        x_next = np.asarray(x_next, float)
        self.route.prepare(x_next[POS], x_next[VEL], discs, self._time + self.setup.dt,
                           tuple(e.id for e in seen))

    def _steer(self, x: np.ndarray, enemies: list[EnemyObservation]) -> None:
        """Set this step's goal (the position part of :attr:`x_ref`): the route's, else the target."""
        self._seen, self._seen_from = enemies, x[POS].copy()
        if self.route is None or not enemies:
            self.x_ref[:2] = self.setup.target
            return
        self.x_ref[:2] = self.route.steer(x[POS], x[VEL], self._discs(enemies), self._time,
                                          tuple(e.id for e in enemies))

    def _discs(self, enemies: list[EnemyObservation]) -> Discs:
        """The platforms as the route sees them (planning radii widened by the route's tube)."""
        return Discs(np.array([e.position for e in enemies], float),
                     np.array([e.radius for e in enemies], float) + self.route_tube,
                     np.array([e.threat_speed for e in enemies], float),
                     np.array([e.reach_speed for e in enemies], float),
                     np.array([e.pursuit_gain for e in enemies], float))

    def _route_kind(self) -> str:
        return "" if self.route is None else self.route.kind

    def _escape_reference(self, x: np.ndarray, enemies: list[EnemyObservation]) -> np.ndarray:
        """The reference (N, 2) of :func:`.escape.best_escape`: the way out with most clearance."""
        s = self.setup
        path, _ = best_escape(x[POS], x[VEL], s.dt, s.speed_max, s.accel_max,
                              np.array([e.position for e in enemies], float),
                              np.array([e.radius for e in enemies], float),
                              np.array([e.reach_speed for e in enemies], float),
                              np.array([e.threat_speed for e in enemies], float),
                              np.array([e.pursuit_gain for e in enemies], float), s.horizon)
        return path

    def _states(self, e0: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Predicted extended states x_0..x_N (N+1, 6) of the decision vector v (absolute, ENU)."""
        E = (self.pred.Te @ e0 + self.pred.Se @ v).reshape(-1, NX)
        return np.vstack([e0, E]) + self.x_ref

    def past_deadline(self) -> bool:
        """Whether one more solve would end past the step's deadline (:attr:`deadline`).

        A solve is expected to take as long as the longest one of this step so far: a stage
        is skipped before it starts, not found late once it has run.
        """
        return self.deadline is not None and time.perf_counter() + self._longest_solve >= self.deadline

    def _least_exposed(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray,
                       rows: tuple[np.ndarray, np.ndarray, np.ndarray]
                       ) -> tuple[tuple[QpResult, float], int]:
        """Safety first: the plan entering the enemy rows least, best for the target.

        ``rows`` are the enemy rows' margins, prediction steps and platforms (:meth:`enemy_rows`).
        Stage 1 minimises the slacks of the soft rows, one slack per platform and block of
        prediction steps (:func:`keep_out_blocks`; the block's deepest entry), the block from
        step k on weighted KEEP_OUT_STEP_WEIGHT^(N - k) (the nearest steps first; a platform's
        escape row has a slack of its own, weighted as step 1: braking in front of a pursuer is
        no way out), with no
        target cost (a 1e-6 regularisation on v); slack past a row's margins, into the planning
        radius itself, costs KEEP_OUT_RANGE_WEIGHT times more (so a pursuer's reach margin gives
        way before any range), again one slack per platform and block. Stage 2 is the mode's own problem with the rows moved out by s;
        past the step's deadline it is skipped and the least-exposed plan itself is flown (as
        safe: stage 2 only spends the room stage 1 left). Returns ((result, cost), QPs solved).
        """
        margins, steps, owners = rows
        ranged = np.isfinite(margins)  # the escape rows are no range
        A2 = np.vstack([A, A[soft][ranged]])  # the same rows moved out by their margins
        b2 = np.concatenate([b, b[soft][ranged] + margins[ranged]])
        soft2 = np.concatenate([soft, np.ones(int(ranged.sum()), bool)])
        block = np.where(ranged, keep_out_blocks(steps), -1)
        keys = np.column_stack([np.concatenate([owners, owners[ranged]]),
                                np.concatenate([block, block[ranged]]),
                                np.repeat([0, 1], [len(steps), int(ranged.sum())])])
        _, groups = np.unique(keys, axis=0, return_inverse=True)
        groups = groups.ravel()
        row_weight = KEEP_OUT_STEP_WEIGHT ** (self.setup.horizon - 1 - steps)
        row_weight = np.concatenate([row_weight, KEEP_OUT_RANGE_WEIGHT * row_weight[ranged]])
        weights = np.zeros(int(groups.max(initial=-1)) + 1)
        np.maximum.at(weights, groups, row_weight)  # a block weighs as its nearest step
        exposure = self._qp_exposure.solve(self._H_exposure, np.zeros(self.Zv.shape[1]), A2, b2,
                                           soft2, weights, groups)
        if exposure.x is None:
            return (exposure, np.nan), 1
        res, stages = None, 1
        if not self.past_deadline():
            stages = 2
            s = np.maximum(A[soft] @ exposure.x - b[soft], 0.0)
            loosened = b.copy()
            loosened[soft] += s + 1e-3
            res, cost = self._solve(e0, A, loosened, None)
        if res is None or res.x is None:  # past the deadline, or stage 2 failed numerically
            with np.errstate(over="ignore", invalid="ignore"):  # plan() falls back on an overflow
                res, cost = exposure, float(np.sum((self.Z0 @ e0 + self.Zv @ exposure.x) ** 2))
        slack = float(np.max(np.maximum(A[soft] @ res.x - b[soft], 0.0), initial=0.0))
        return (QpResult(res.x, res.status, slack), cost), stages

    def fallback(self, x: np.ndarray, steps: int | None = None) -> Plan:
        """The fallback of :meth:`plan` at the state x (6,), without solving (e.g. stale inputs).

        ``steps``: sample periods since the last :meth:`plan` call (a caller that skipped steps
        says so); None counts this call as one step after the previous call.
        """
        x = np.asarray(x, float)
        self._age = self._age + 1 if steps is None else int(steps)
        self._time += self.setup.dt * (1 if steps is None else int(steps))
        return self._fallback(x, x - self.x_ref, time.perf_counter())

    def _solve(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None) -> tuple[QpResult, float]:
        """:meth:`_optimise`; a solver that raises or returns a non-finite point counts as failed."""
        start = time.perf_counter()
        try:
            res, cost = self._optimise(e0, A, b, soft)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:  # Clarabel's Rust panics arrive as pyo3 PanicException(BaseException)
            log.warning("%s planner: the solver raised %s: %s", self.name, type(exc).__name__, exc)
            return QpResult(None, "failed"), np.nan
        finally:
            self._longest_solve = max(self._longest_solve, time.perf_counter() - start)
        if res.x is not None and not np.all(np.isfinite(res.x)):
            return QpResult(None, "failed"), np.nan
        return res, cost

    def _tail_states(self, k: int) -> np.ndarray:
        """States x_k..x_{k+N} (N+1, 6) of the last solved plan, k steps after it was made.

        Past its end the plan continues at its last velocity with zero input.
        """
        N, dt = self.setup.horizon, self.setup.dt
        tail = self._tail
        last = tail[-1]
        kept = max(N + 1 - k, 0)  # x_k..x_N still in the plan: copied as slices (every step)
        out = np.empty_like(tail)
        out[:kept] = tail[k:]
        out[kept:, POS] = last[POS] + np.outer(dt * np.arange(max(k, N + 1) - N, k + 1), last[VEL])
        out[kept:, VEL] = last[VEL]
        out[kept:, UPREV] = 0.0
        return out

    def _fallback(self, x: np.ndarray, e0: np.ndarray, t0: float) -> Plan:
        """Fly the tail of the last solved plan, else the stabilising feedback du = -K_cl e0.

        With a last plan made k steps ago: du = (u_k - u_{k-1}) - K_cl (x - x_k) about
        its states x_k and inputs u_k (shifted; K_cl on the deviation), so the UAV keeps to the
        path that plan kept out of the ranges; past its end it holds its last velocity. Without
        one: du = -K_cl e0 towards the target (blind to the ranges).

        Clamped first to the per-axis acceleration limit; then, if that would take the next
        velocity v + dt u past speed_max, to the acceleration that brings it back onto the speed
        circle (clipped again): the saturated feedback alone accelerates without bound, and a
        speed beyond the planner's reach leaves every later step infeasible. Zero acceleration if
        the estimate is not finite or the feedback overflows.
        """
        a, dt, vmax = self.setup.accel_max, self.setup.dt, self.setup.speed_max
        u = np.zeros(NU)
        tail = None if self._tail is None else self._tail_states(self._age)
        if np.all(np.isfinite(x)):
            with np.errstate(over="ignore", invalid="ignore"):  # overflow is caught below
                if tail is None:
                    du = -self.K @ e0
                else:
                    du = tail[1, UPREV] - tail[0, UPREV] - self.K @ (x - tail[0])
                u = np.clip(x[UPREV] + du, -a, a)
            v_next = x[VEL] + dt * u
            speed = float(np.hypot(*v_next))
            if speed > vmax:
                with np.errstate(over="ignore", invalid="ignore"):
                    u = np.clip((v_next * (vmax / speed) - x[VEL]) / dt, -a, a)
            if not np.all(np.isfinite(u)):  # the feedback overflowed
                u = np.zeros(NU)
            elif self.envelope.active:  # what the aircraft can fly
                u = np.clip(self.envelope.project(x, u), -a, a)
        prev = x[UPREV] if np.all(np.isfinite(x[UPREV])) else np.zeros(NU)
        if tail is None:
            path, inputs = np.tile(x[POS], (self.setup.horizon, 1)), np.tile(u, (self.setup.horizon, 1))
        else:
            path, inputs = tail[1:, POS], tail[1:, UPREV]
        return Plan(u, u - prev, path, np.nan, "fallback", 1e3 * (time.perf_counter() - t0), inputs=inputs)


def _dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot product a . b over the last axis, of length 2 (broadcast): the same bits whatever the batch.

    A platform's rows must not depend on which other platforms are in the batch (platform
    screening); a matrix product may round differently with the number of rows.
    """
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def keep_out_blocks(steps: np.ndarray) -> np.ndarray:
    """The keep-out slack block of each prediction step k = 0..N-1 (int array): blocks double.

    Steps 0 and 1 have a block each, then 2-3, 4-7, 8-15, ... (the block is the bit length of
    k): the nearest steps, the ones flown next, keep a slack of their own. Equal blocks of 4
    steps let the trapped random layouts enter ranges 15-25 m deeper than one slack per row;
    doubling blocks stay within a few metres of it (``assumptions.KEEP_OUT_STEP_WEIGHT``).
    """
    return np.ceil(np.log2(np.asarray(steps, int) + 1.0)).astype(int)


def _usable_covariance(P: np.ndarray | None) -> bool:
    """None (no tightening) or a finite (6, 6) matrix with a non-negative diagonal."""
    return P is None or (P.shape == (NX, NX) and bool(np.all(np.isfinite(P))) and bool(np.all(np.diag(P) >= 0)))
