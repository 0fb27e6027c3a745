"""Solve: the mode's problem with hard rows, re-linearised about its own solution.

With ``along_plan`` rows the problem is solved about the step's reference path and solved
again about the solution's path while that moved more than SCP_TOLERANCE_M from the reference,
at most ``scp_max_solves`` solves (sequential convex programming); ``thesis`` rows need one
solve. No re-linearisation starts that would end past the deadline: the last solution keeps
out too (status ``deadline``), as does minmax's best valid bound when its iterations stop.
"""

from __future__ import annotations

import numpy as np

from ...assumptions import SCP_TOLERANCE_M
from ...model import POS
from ..step import StepData


class Solve:
    """The first stage: ``step.best`` the last solution, or None with ``step.verdict`` why."""

    def __init__(self, planner):
        self.planner = planner

    def run(self, step: StepData) -> None:
        """Solve, re-linearise; fall back if the problem overflows or the solver failed."""
        p = self.planner
        for i in range(1 if p.setup.constraints == "thesis" else p.setup.scp_max_solves):
            if i and p.past_deadline():  # no time to re-linearise: the last plan keeps out too
                step.cut = True
                break
            problem = p.problem(step)
            if not problem.finite:  # |x| near the float limit
                step.end(p._fallback(step.x, step.e0, step.t0))
                return
            if step.best is None:
                step.problem = problem
            res, cost = p._solve(step.e0, problem.A, problem.b, None)
            step.solves += 1
            if res.x is None:
                step.verdict = res.status
                break
            step.best = (res, cost)
            if res.status == "deadline":  # minmax stopped at its best valid bound
                step.cut = True
                break
            if not step.enemies:  # nothing to linearise
                break
            path = p._states(step.e0, res.x)[1:, POS]
            if np.max(np.hypot(*(path - step.ref).T)) <= SCP_TOLERANCE_M:
                break
            step.ref = path
        if step.best is None and step.verdict != "infeasible":  # failed: no relaxation either
            step.end(p._fallback(step.x, step.e0, step.t0))
