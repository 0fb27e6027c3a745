"""Keep out (``on_infeasible='keep_out'``): when no plan keeps out, the one that enters least.

Stage 1 minimises the slacks of the soft rows, one slack per owner (platform) and block of
prediction steps (:func:`keep_out_blocks`; the block's deepest entry), the block from step k on
weighted KEEP_OUT_STEP_WEIGHT^(N - 1 - k) (the nearest steps first; a platform's escape row has
a slack of its own, weighted as step 0: braking in front of a pursuer is no way out), with no
target cost (a 1e-6 regularisation on v); slack past a row's margins, into the planning radius
itself, costs KEEP_OUT_RANGE_WEIGHT times more (so a pursuer's reach margin gives way before
any range), again one slack per owner and block. Stage 2 is the mode's own problem with the
soft rows moved out by the slacks s of stage 1; past the step's deadline it is skipped and the
least-exposed plan itself is flown (as safe: stage 2 only spends the room stage 1 left). Stage
1 always runs: it alone knows the least-exposed way out.

In a fleet, stage 1 first solves the hard rows alone (the smaller problem, without the soft
rows and their slacks). The slacks loosen only the soft rows, and without bound, so stage 1
has a solution exactly when the hard rows have one: when they are proved infeasible (the
separation discs with the speed and acceleration limits admit no plan, most keep-out steps of
a fleet) that is stage 1's verdict and its slack QP is not solved; when they are not, stage 1
solves as before. A single UAV's hard rows (its limits) almost always admit a plan: it solves
stage 1 at once.
"""

from __future__ import annotations

import numpy as np

from ...assumptions import KEEP_OUT_RANGE_WEIGHT, KEEP_OUT_STEP_WEIGHT
from ..qp import QpResult, QpWorkspace
from ..rows.separation import SeparationRows
from ..step import Problem, StepData


class KeepOut:
    """Runs when no solve succeeded and the set-up's ``on_infeasible`` is ``keep_out``."""

    def __init__(self, planner):
        self.planner = planner
        # stage 1: its own workspace (warm-started), its slacks as simple bounds
        self._qp = QpWorkspace(planner.setup.solver)
        self._H = 1e-6 * np.eye(planner.Zv.shape[1])

    def run(self, step: StepData) -> None:
        """``step.best`` the least-exposed plan; ``step.relaxed``."""
        if step.best is not None or self.planner.setup.on_infeasible != "keep_out":
            return
        assert step.problem is not None  # Solve set it: it solved at least once
        step.best, stages = self.least_exposed(step.e0, step.problem)
        step.solves += stages
        step.relaxed = True

    def least_exposed(self, e0: np.ndarray, problem: Problem
                      ) -> tuple[tuple[QpResult, float], int]:
        """((result, cost), QPs solved) of the module docstring's two stages, e0 (6,)."""
        p = self.planner
        A, b, soft = problem.A, problem.b, problem.soft
        separation = p.rows.get("separation")
        if isinstance(separation, SeparationRows) and separation.separation_m is not None:
            hard = self._qp.solve(self._H, np.zeros(p.Zv.shape[1]), A[~soft], b[~soft])
            if hard.status == "infeasible":  # no slack on the soft rows can help
                return (hard, np.nan), 1
        margins, steps, owners = problem.margins, problem.steps, problem.owners
        ranged = np.isfinite(margins)  # the escape rows are no range
        A2 = np.vstack([A, A[soft][ranged]])  # the same rows moved out by their margins
        b2 = np.concatenate([b, b[soft][ranged] + margins[ranged]])
        soft2 = np.concatenate([soft, np.ones(int(ranged.sum()), bool)])
        block = np.where(ranged, keep_out_blocks(steps), -1)
        keys = np.column_stack([np.concatenate([problem.families, problem.families[ranged]]),
                                np.concatenate([owners, owners[ranged]]),
                                np.concatenate([block, block[ranged]]),
                                np.repeat([0, 1], [len(steps), int(ranged.sum())])])
        groups = key_groups(keys)
        row_weight = KEEP_OUT_STEP_WEIGHT ** (p.setup.horizon - 1 - steps)
        row_weight = np.concatenate([row_weight, KEEP_OUT_RANGE_WEIGHT * row_weight[ranged]])
        weights = np.zeros(int(groups.max(initial=-1)) + 1)
        np.maximum.at(weights, groups, row_weight)  # a block weighs as its nearest step
        exposure = self._qp.solve(self._H, np.zeros(p.Zv.shape[1]), A2, b2, soft2, weights,
                                  groups)
        if exposure.x is None:
            return (exposure, np.nan), 1
        res, stages = None, 1
        if not p.past_deadline():
            stages = 2
            s = np.maximum(A[soft] @ exposure.x - b[soft], 0.0)
            loosened = b.copy()
            loosened[soft] += s + 1e-3
            res, cost = p._solve(e0, A, loosened, None, exposure.x)  # its rows binding there
        if res is None or res.x is None:  # past the deadline, or stage 2 failed numerically
            with np.errstate(over="ignore", invalid="ignore"):  # the plan falls back on overflow
                res, cost = exposure, float(np.sum((p.Z0 @ e0 + p.Zv @ exposure.x) ** 2))
        slack = float(np.max(np.maximum(A[soft] @ res.x - b[soft], 0.0), initial=0.0))
        return (QpResult(res.x, res.status, slack), cost), stages


def keep_out_blocks(steps: np.ndarray) -> np.ndarray:
    """The keep-out slack block of each prediction step k = 0..N-1 (int array): blocks double.

    Steps 0 and 1 have a block each, then 2-3, 4-7, 8-15, ... (the block is the bit length of
    k): the nearest steps, the ones flown next, keep a slack of their own. Equal blocks of 4
    steps let the trapped random layouts enter ranges 15-25 m deeper than one slack per row;
    doubling blocks stay within a few metres of it (``assumptions.KEEP_OUT_STEP_WEIGHT``).
    """
    return np.ceil(np.log2(np.asarray(steps, int) + 1.0)).astype(int)


def key_groups(keys: np.ndarray) -> np.ndarray:
    """Each row's index (m,) among the distinct rows of ``keys`` (m, c) int, sorted.

    ``np.unique(keys, axis=0, return_inverse=True)[1]``, the same numbers, a twentieth of its
    time (which sorts the rows as records: ~0.6 ms on a boxed-in step's ~440 rows, a tenth of
    the step): each row read as one integer in the mixed radix of its columns' spans, which
    orders the rows as their columns do. The keys here are small (families, platforms,
    blocks): the codes stay far below 2^63.
    """
    keys = np.asarray(keys, np.int64)
    low = keys.min(axis=0, initial=0)
    span = keys.max(axis=0, initial=0) - low + 1
    code = np.zeros(len(keys), np.int64)
    for c in range(keys.shape[1]):
        code = code * span[c] + (keys[:, c] - low[c])
    return np.unique(code, return_inverse=True)[1].ravel()
