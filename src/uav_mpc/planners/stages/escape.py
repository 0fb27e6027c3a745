"""Escape: when the linearised problem has no solution, solve it once about a way out.

The along-plan tangents are taken about a reference path; about a path that runs into a trap
they can be infeasible although a way out exists. This stage linearises once more about the
best escape manoeuvre (:func:`..escape.best_escape`: the full-acceleration turn with the most
clearance), if the deadline leaves room for one solve.
"""

from __future__ import annotations

import numpy as np

from ...model import POS, VEL
from ..escape import best_escape
from ..observation import EnemyObservation
from ..step import StepData


class Escape:
    """Runs when no solve succeeded, ``along_plan`` rows, platforms in sight, time left."""

    def __init__(self, planner):
        self.planner = planner

    def run(self, step: StepData) -> None:
        """Re-solve about :meth:`reference`; its problem becomes the one a relaxation softens."""
        p = self.planner
        if (step.best is not None or p.setup.constraints != "along_plan" or not step.enemies
                or p.past_deadline()):
            return
        step.ref = self.reference(step.x, step.enemies)
        step.problem = p.problem(step)
        res, cost = p._solve(step.e0, step.problem.A, step.problem.b, None)
        step.solves += 1
        step.best = (res, cost) if res.x is not None else None
        step.cut = res.status == "deadline"

    def reference(self, x: np.ndarray, enemies: list[EnemyObservation]) -> np.ndarray | None:
        """The way out (N, 2) m with most clearance (:func:`..escape.best_escape`), or None."""
        s = self.planner.setup
        path, _ = best_escape(x[POS], x[VEL], s.dt, s.speed_max, s.accel_max,
                              np.array([e.position for e in enemies], float),
                              np.array([e.radius for e in enemies], float),
                              np.array([e.reach_speed for e in enemies], float),
                              np.array([e.threat_speed for e in enemies], float),
                              np.array([e.pursuit_gain for e in enemies], float), s.horizon)
        return path
