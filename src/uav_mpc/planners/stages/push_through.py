"""Push through (``on_infeasible='push_through'``): the thesis's relaxation.

When the hard problem has no solution, the mode's own problem is solved once more with every
soft row given an L1-penalised slack (:func:`..qp.solve_qp`, weight SLACK_PENALTY): the plan
enters the ranges where that is cheapest for the cost.
"""

from __future__ import annotations

from ..step import StepData


class PushThrough:
    """Runs when no solve succeeded and the set-up's ``on_infeasible`` is ``push_through``."""

    def __init__(self, planner):
        self.planner = planner

    def run(self, step: StepData) -> None:
        """``step.best`` the L1-relaxed plan; ``step.relaxed``."""
        p = self.planner
        if step.best is not None or p.setup.on_infeasible != "push_through":
            return
        problem = step.problem
        assert problem is not None  # Solve set it: it solved at least once
        step.best = p._solve(step.e0, problem.A, problem.b, problem.soft)
        step.solves += 1
        step.relaxed = True
