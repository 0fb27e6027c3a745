"""The planner: its structure built once, each step run through the pipeline (:mod:`.pipeline`).

A planner is built once per structure (horizon, weights, limits): the mode's predictions
(:class:`..model.Predictions`), the cost stacks (:mod:`.costs`), the row builders and the stages.
Each :meth:`MpcPlanner.plan` call makes one :class:`.step.StepData`, steers its goal (the
route's, :mod:`.route`), and runs the stages, which build the problem from the row builders.
The three modes (:mod:`.nominal`, :mod:`.closed_loop`, :mod:`.minmax`) differ only in their
predictions, their constraint tightening and their optimiser.
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from ..assumptions import SCP_TOLERANCE_M, TIME_BUDGET_RESERVE
from ..collector import paused
from ..model import (
    NX,
    POS,
    UPREV,
    VEL,
    ExtendedModel,
    Predictions,
    extended_model,
    riccati,
)
from ..threads import blas_limited
from .costs import cost_stacks
from .fallback import fallback_plan, tail_states
from .observation import EnemyObservation
from .pipeline import ROW_BUILDERS, STAGES
from .plan import Plan
from .qp import QpResult, QpWorkspace
from .route import Route
from .rows.envelope import EnvelopeRows
from .rows.ranges import RangeRows
from .setup import PlannerSetup
from .stages.safety import Safety
from .steering import Steering
from .step import Problem, StepData

log = logging.getLogger(__name__)

__all__ = ["EnemyObservation", "MpcPlanner", "Plan", "PlannerSetup"]


class MpcPlanner:
    """Base class: subclasses choose the predictions and may replace :meth:`_optimise`.

    Attributes
    ----------
    setup : the set-up.
    model : the extended model (5.2);  K : (2, 6) K_cl and P : (6, 6), the DARE's (6.3).
    pred : the mode's predictions over the horizon.
    Z0, Zv, Zw : the cost stacks, J = |Z0 e0 + Zv v + Zw W|^2 (:mod:`.costs`); H = 2 Zv' Zv.
    Se_pos, Te_pos, We_pos : (N, 2, .) the maps of v, e0 and W to the positions p_1..p_N.
    rows : the row builders by name (:attr:`row_builders`, :data:`.pipeline.ROW_BUILDERS`).
    stages : the stages in order (:attr:`stage_classes`, :data:`.pipeline.STAGES`).
    x_ref : (6,) the step's reference state: its position the goal, the rest zero.
    steering : the goal layer above the horizon (:class:`.steering.Steering`), and ``route``
        its route (:class:`.route.Route`), or None.
    route_tube : m, the widest worst-case position deviation over the horizon, zeta (7.28) of
        the position rows in 16 bearings (0 for the planners that do not tighten): the route
        keeps the robust planner's tube out of the ranges too.
    """

    name = "base"
    #: The row builders and stages of this planner's steps (a subclass may extend them).
    row_builders = ROW_BUILDERS
    stage_classes = STAGES
    #: Whether :meth:`tightening_rows` tightens at all: the per-step rows skip it when not.
    tightens = False

    def __init__(self, setup: PlannerSetup):
        self.setup = setup
        self.deadline: float | None = None  # of the step being planned (time.perf_counter() s)
        self._longest_solve = 0.0  # s, the longest solve of the step being planned (past_deadline)
        self.model: ExtendedModel = extended_model(setup.dt, setup.disturbance_bound)
        self.K, self.P = riccati(self.model, setup.q, setup.r)
        self.pred: Predictions = self._predictions()
        self.x_ref = np.concatenate([setup.target, np.zeros(NX - 2)])  # its position: the goal
        self._time = -setup.dt  # mission time of the step being planned (s), counted by plan()
        self.Z0, self.Zv, self.Zw = cost_stacks(self.pred, self.P, setup.q, setup.r,
                                                setup.horizon)
        self.H = 2 * self.Zv.T @ self.Zv
        self._qp = QpWorkspace(setup.solver)  # warm-started from the previous step's active set
        # The last solved plan: states x_0..x_N (N+1, 6) from the step it was made, and the number
        # of steps since (the fallback flies it, along_plan linearises about it).
        self._tail: np.ndarray | None = None
        self._age = 0
        pr = self.pred
        self.Se_pos, self.Te_pos, self.We_pos = (pr.position_rows(M)
                                                 for M in (pr.Se, pr.Te, pr.We))
        bearings = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
        rows = np.einsum("sd,kdw->skw", np.column_stack([np.cos(bearings), np.sin(bearings)]),
                         self.We_pos).reshape(-1, self.We_pos.shape[-1])
        self.route_tube = float(self.tightening_rows(rows).max(initial=0.0))
        self.steering = Steering(setup, self.route_tube)
        self.rows = {cls.name: cls(self) for cls in self.row_builders}
        self.stages = tuple(cls(self) for cls in self.stage_classes)

    # --- hooks --------------------------------------------------------------------------

    def _predictions(self) -> Predictions:
        raise NotImplementedError

    def tightening_rows(self, MW: np.ndarray) -> np.ndarray:
        """Constraint tightening zeta = |M Omega| 1 (7.28); zero for the non-robust planners."""
        return np.zeros(MW.shape[0])

    def _optimise(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None,
                  near: np.ndarray | None = None) -> tuple[QpResult, float]:
        """Minimise the nominal cost |Z0 e0 + Zv v|^2 subject to A v <= b: (result, cost).

        ``near`` (2N,): a point near the optimum, where minmax's QPs look for the rows nearest
        to binding (:meth:`.tau_qp.TauQp.solve`); the one QP here needs none.
        """
        z0 = self.Z0 @ e0
        res = self._qp.solve(self.H, 2 * self.Zv.T @ z0, A, b, soft)
        cost = float(np.sum((z0 + self.Zv @ res.x) ** 2)) if res.x is not None else np.nan
        return res, cost

    # --- the step's problem ---------------------------------------------------------------

    def reference_path(self, x: np.ndarray) -> np.ndarray:
        """The UAV positions p_1..p_N (N, 2) m about which ``along_plan`` linearises.

        The last solved plan shifted to now (held at constant velocity past its end), or,
        without one or when the UAV is more than SCP_TOLERANCE_M from where it predicted, the
        straight line at the current velocity.
        """
        if self._tail is not None:
            tail = self._tail_states(self._age)
            if np.hypot(*(tail[0, POS] - x[POS])) <= SCP_TOLERANCE_M:
                return tail[1:, POS]
        return x[POS] + np.outer(self.setup.dt * np.arange(1, self.setup.horizon + 1), x[VEL])

    def problem(self, step: StepData) -> Problem:
        """The rows of every row builder at ``step``, stacked (:data:`.pipeline.ROW_BUILDERS`)."""
        return Problem.stack([builder.rows(step) for builder in self.rows.values()])

    def constraints(self, x: np.ndarray, enemies: list[EnemyObservation],
                    covariance: np.ndarray | None = None, ref: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray, int]:
        """All rows A v <= b at the estimate x (6,) about the current goal: hard rows first.

        ``ref`` (N, 2) the reference path of the along-plan rows (None: :meth:`reference_path`).
        Returns A (m, 2N), b (m,) and the number of soft rows (the last ones: the enemy rows,
        softened on relaxation).
        """
        step = StepData(np.asarray(x, float), enemies, covariance, time.perf_counter(),
                        x - self.x_ref, ref)
        p = self.problem(step)
        return p.A, p.b, int(p.soft.sum())

    def enemy_halfplanes(self, x: np.ndarray, enemies: list[EnemyObservation],
                         ref: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`.rows.ranges.RangeRows.halfplanes`: normals (nE, N, 2), offsets, margins (m)."""
        return self._ranges.halfplanes(x, enemies, ref)

    def enemy_rows(self, x: np.ndarray, enemies: list[EnemyObservation],
                   covariance: np.ndarray | None = None, ref: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`.rows.ranges.RangeRows.enemy_rows`: A, b, margins, steps, owners."""
        return self._ranges.enemy_rows(x, enemies, covariance, ref)

    @property
    def _ranges(self) -> RangeRows:
        ranges = self.rows["ranges"]
        assert isinstance(ranges, RangeRows)
        return ranges

    # --- the step -----------------------------------------------------------------------

    @paused
    @blas_limited
    def plan(self, x: np.ndarray, enemies: list[EnemyObservation],
             covariance: np.ndarray | None = None) -> Plan:
        """Plan from the state estimate x (6,) = [p, v, u_prev] against the observed platforms.

        ``covariance`` (6, 6) is the estimate's covariance (the Kalman P, m^2 and (m/s)^2 blocks);
        the enemy constraints are tightened by it (:meth:`enemy_rows`); None: no tightening.

        The step runs the stages of :data:`.pipeline.STAGES`: with ``along_plan`` constraints the
        problem is solved about the reference path, and re-linearised about its own solution
        while that moved more than SCP_TOLERANCE_M, at most ``scp_max_solves`` solves
        (:mod:`.stages.solve`); if infeasible, once more about the best escape manoeuvre
        (:mod:`.stages.escape`). When the hard problem has no solution, ``keep_out`` flies the
        least-exposed plan (:mod:`.stages.keep_out`) and ``push_through`` the thesis's
        L1-relaxed one (:mod:`.stages.push_through`); when the solver fails (not infeasible),
        the fallback (:mod:`.fallback`).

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
        # the robust planner stops before the deadline
        self.deadline = t0 + (1 - TIME_BUDGET_RESERVE) * self.setup.budget_s
        self._longest_solve = 0.0
        x = np.asarray(x, float)
        self._age += 1
        self._time += self.setup.dt
        if covariance is not None:
            covariance = np.asarray(covariance, float)
        if (not np.all(np.isfinite(x)) or not all(e.usable for e in enemies)
                or not _usable_covariance(covariance)):
            return self._fallback(x, x - self.x_ref, t0)
        self.x_ref[:2] = self.steering.goal(x, enemies, self._time)
        # the first linearisation's reference, found once
        step = StepData(x, enemies, covariance, t0, x - self.x_ref,
                        self.reference_path(x) if enemies else None)
        for stage in self.stages:
            stage.run(step)
            if step.done:
                break
        if step.plan is None:
            raise RuntimeError(f"{self.name} planner: no stage of the pipeline set the plan")
        return replace(step.plan, solve_ms=1e3 * (time.perf_counter() - t0))

    @property
    def route(self) -> Route | None:
        """The route above the horizon (:attr:`steering`'s), or None."""
        return self.steering.route

    def committed_inputs(self, plan: Plan) -> np.ndarray:
        """The inputs (K, 2) m/s^2 a vehicle flies from now when no later command comes.

        ``plan`` this step's plan. With the safety filter on, its committed trajectory
        (:meth:`.stages.safety.Safety.committed_inputs`: the certified prefix and escape, the
        escape's dash after them); else ``plan.inputs``.
        """
        for stage in self.stages:
            if isinstance(stage, Safety):
                return stage.committed_inputs(plan)
        return plan.inputs

    def committed_path(self, plan: Plan) -> np.ndarray | None:
        """The positions (K+1, 2) m of the trajectory the step of ``plan`` commits to, or None.

        :meth:`.stages.safety.Safety.committed_path`: its certified prefix, then its escape to
        the end of the turn, from the estimate; None without the filter or a step it checked.
        """
        for stage in self.stages:
            if isinstance(stage, Safety):
                return stage.committed_path(plan)
        return None

    @property
    def has_plan(self) -> bool:
        """Whether a solved plan exists, whose tail a fallback flies."""
        return self._tail is not None

    def prepare(self, x_next: np.ndarray | None = None,
                enemies: list[EnemyObservation] | None = None) -> None:
        """The preparation phase of the next step, once the command of :meth:`plan` went out.

        The route's goal for the next step (:meth:`.route.Route.prepare`) from ``x_next`` (6,),
        by default the state the last plan predicts for it (x_1), against ``enemies`` as they
        will be then, by default the platforms of the last plan with each active pursuer moved
        one step by its pursuit law (4.2) towards the UAV's last estimate, as the defences move;
        the next :meth:`plan` keeps that choice and aims from its own estimate if it still
        holds (:meth:`.route.Route.steer`), so the route's search is not part of the command's
        delay (:meth:`.steering.Steering.prepare`). Without a route, platforms or a plan made
        this step (a fallback), nothing is prepared.
        """
        if x_next is None and self._tail is not None and self._age == 0:
            x_next = self._tail[1]
        self.steering.prepare(x_next, enemies, self._time + self.setup.dt)

    def _states(self, e0: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Predicted extended states x_0..x_N (N+1, 6) of the decision vector v (absolute, ENU)."""
        E = (self.pred.Te @ e0 + self.pred.Se @ v).reshape(-1, NX)
        return np.vstack([e0, E]) + self.x_ref

    def past_deadline(self) -> bool:
        """Whether one more solve would end past the step's deadline (:attr:`deadline`).

        A solve is expected to take as long as the longest one of this step so far: a stage
        is skipped before it starts, not found late once it has run.
        """
        return (self.deadline is not None
                and time.perf_counter() + self._longest_solve >= self.deadline)


    def fallback(self, x: np.ndarray, steps: int | None = None) -> Plan:
        """The fallback of :meth:`plan` at the state x (6,), without solving (e.g. stale inputs).

        ``steps``: sample periods since the last :meth:`plan` call (a caller that skipped steps
        says so); None counts this call as one step after the previous call.
        """
        x = np.asarray(x, float)
        self._age = self._age + 1 if steps is None else int(steps)
        self._time += self.setup.dt * (1 if steps is None else int(steps))
        return self._fallback(x, x - self.x_ref, time.perf_counter())

    def _solve(self, e0: np.ndarray, A: np.ndarray, b: np.ndarray, soft: np.ndarray | None,
               near: np.ndarray | None = None) -> tuple[QpResult, float]:
        """:meth:`_optimise`; a solver that raises or returns a non-finite point has failed."""
        start = time.perf_counter()
        try:
            res, cost = self._optimise(e0, A, b, soft, near)
        except (KeyboardInterrupt, SystemExit):
            raise
        # Clarabel's Rust panics arrive as pyo3 PanicException(BaseException)
        except BaseException as exc:
            log.warning("%s planner: the solver raised %s: %s", self.name, type(exc).__name__, exc)
            return QpResult(None, "failed"), np.nan
        finally:
            self._longest_solve = max(self._longest_solve, time.perf_counter() - start)
        if res.x is not None and not np.all(np.isfinite(res.x)):
            return QpResult(None, "failed"), np.nan
        return res, cost


    def _tail_states(self, k: int) -> np.ndarray:
        """States x_k..x_{k+N} (N+1, 6) of the last solved plan, k steps after it was made."""
        assert self._tail is not None
        return tail_states(self._tail, k, self.setup.dt)

    def _fallback(self, x: np.ndarray, e0: np.ndarray, t0: float) -> Plan:
        """Fly the tail of the last solved plan, else du = -K_cl e0 (:mod:`.fallback`).

        With an aircraft's envelope the command is moved into it (:meth:`.rows.envelope.
        EnvelopeRows.project`): the feedback knows no bank limit nor thrust.
        """
        tail = None if self._tail is None else self._tail_states(self._age)
        plan = fallback_plan(self.setup, self.K, tail, x, e0, t0)
        envelope = self.rows.get("envelope")
        if (not isinstance(envelope, EnvelopeRows) or not envelope.active
                or not np.all(np.isfinite(x))):
            return plan
        a = self.setup.accel_max
        u = np.clip(envelope.project(x, plan.u), -a, a)
        return replace(plan, u=u, du=u - x[UPREV])


def _usable_covariance(P: np.ndarray | None) -> bool:
    """None (no tightening) or a finite (6, 6) matrix with a non-negative diagonal."""
    return P is None or (P.shape == (NX, NX) and bool(np.all(np.isfinite(P)))
                         and bool(np.all(np.diag(P) >= 0)))
