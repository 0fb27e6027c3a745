"""The data one planning step passes through the pipeline (:mod:`.pipeline`).

As Nav2's MPPI hands one ``CriticData`` to each of its critics, the planner hands one
:class:`StepData` to each row builder (which returns the rows of its constraint family as a
:class:`RowBlock`) and then to each stage (which reads and updates it). The rows of all
builders, stacked in the order the builders are listed, are the step's :class:`Problem`
``A v <= b`` in the decision vector v (2N,).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .observation import EnemyObservation
from .plan import Plan
from .qp import QpResult


@dataclass(frozen=True)
class RowBlock:
    """The rows A v <= b one constraint family adds to a step's problem.

    Attributes
    ----------
    A : (m, 2N) rows in the decision vector v.
    b : (m,) right-hand sides, in error coordinates (every tightening applied).
    soft : whether a relaxation may loosen these rows (the enemy ranges) or never (the limits).
    margins : (m,) m, soft rows only: how far each b lies inside the range itself (reach,
        estimation and disturbance tightening); inf where the row is no range at all. The
        keep-out stage gives the margins way before the ranges (:mod:`.keep_out`).
    steps : (m,) int, soft rows only: each row's prediction step 0..N-1.
    owners : (m,) int, soft rows only: what each row keeps out of (a platform's index): the
        keep-out stage gives one slack per owner and block of steps.
    """

    A: np.ndarray
    b: np.ndarray
    soft: bool = False
    margins: np.ndarray | None = None
    steps: np.ndarray | None = None
    owners: np.ndarray | None = None


@dataclass(frozen=True)
class Problem:
    """The stacked rows A v <= b of one step, and what the relaxation needs of the soft ones.

    Attributes
    ----------
    A : (m, 2N);  b : (m,)
    soft : (m,) bool, the rows a relaxation may loosen.
    margins, steps, owners : (s,) over the soft rows in order (:class:`RowBlock`).
    families : (s,) int, which soft block each soft row came from (slacks never span two).
    """

    A: np.ndarray
    b: np.ndarray
    soft: np.ndarray
    margins: np.ndarray
    steps: np.ndarray
    owners: np.ndarray
    families: np.ndarray

    @classmethod
    def stack(cls, blocks: list[RowBlock]) -> "Problem":
        """The problem of ``blocks`` (at least one): the hard blocks in order, then the soft ones.

        The soft rows come last whatever the builders' order, so a caller that only knows
        their number (:meth:`..base.MpcPlanner.constraints`) finds them.
        """
        soft = [blk for blk in blocks if blk.soft]
        blocks = [blk for blk in blocks if not blk.soft] + soft
        return cls(
            np.vstack([blk.A for blk in blocks]),
            np.concatenate([blk.b for blk in blocks]),
            np.concatenate([np.full(len(blk.b), blk.soft) for blk in blocks]),
            np.concatenate([blk.margins for blk in soft] or [np.zeros(0)]),
            np.concatenate([blk.steps for blk in soft] or [np.zeros(0, int)]),
            np.concatenate([blk.owners for blk in soft] or [np.zeros(0, int)]),
            np.concatenate([np.full(len(blk.b), i) for i, blk in enumerate(soft)]
                           or [np.zeros(0, int)]),
        )

    @property
    def finite(self) -> bool:
        """Whether every number of A and b is finite (not so when |x| nears the float limit)."""
        return bool(np.all(np.isfinite(self.A)) and np.all(np.isfinite(self.b)))


@dataclass
class StepData:
    """One planning step's state, read and updated by the stages in order.

    Attributes
    ----------
    x : (6,) the state estimate [p, v, u_prev] (m, m/s, m/s^2, ENU).
    enemies : the platforms observed.
    covariance : (6, 6) the estimate's covariance, or None (no estimation tightening).
    t0 : time.perf_counter() at the step's start (s): ``Plan.solve_ms`` counts from it.
    e0 : (6,) the error x - x_ref about the step's goal (set once the goal is steered).
    ref : (N, 2) m, the reference path the along-plan rows are linearised about (None: no
        platforms, or the ``thesis`` rows, which need none).
    problem : the problem a relaxation softens: the first linearisation's, or the escape's.
    best : (result, cost) of the best solve so far, or None while no solve succeeded.
    verdict : the status of the last failed solve (infeasible | failed | deadline).
    solves : QP problems solved so far.
    cut : whether the deadline cut a stage short (the plan's status is then ``deadline``).
    relaxed : whether the hard problem had no solution and a relaxation planned instead.
    states : (N+1, 6) the predicted states x_0..x_N of ``plan`` once it is extracted.
    plan : the step's result so far (a later stage may replace it).
    done : whether the step is over (:meth:`end`): no later stage runs.
    terminal : the terminal constraint (:mod:`.stages.terminal`): "" (not due), due (its rows
        are in the problem), met (a solution had them), dropped (none did: solved without).
    terminal_centre : (2,) m, the terminal set's centre once it is due.
    """

    x: np.ndarray
    enemies: list[EnemyObservation]
    covariance: np.ndarray | None
    t0: float
    e0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ref: np.ndarray | None = None
    problem: Problem | None = None
    best: tuple[QpResult, float] | None = None
    verdict: str = "infeasible"
    solves: int = 0
    cut: bool = False
    relaxed: bool = False
    states: np.ndarray | None = None
    plan: Plan | None = None
    done: bool = False
    terminal: str = ""
    terminal_centre: np.ndarray | None = None

    def end(self, plan: Plan) -> None:
        """End the step with ``plan`` (the fallback's, say): no later stage runs."""
        self.plan, self.done = plan, True
