"""The terminal constraint's stages: the goal the set's centre when due, dropped if infeasible.

``TerminalGoal`` runs before :class:`.solve.Solve`: when ``planner.terminal`` is ``ellipsoid``,
the step's goal is the target (no route, or the route flies straight at it) and the set's centre
(the target, or where the move rule of :mod:`uav_mpc.terminal_target` puts it against the
platforms observed) is within the horizon's reach, the goal becomes that centre and the terminal
rows (:mod:`..rows.terminal`) join the problem (``step.terminal = "due"``).

``TerminalRelease`` runs after it: a solution with the rows met the constraint (``met``); no
solution (infeasible) drops it for this step (``dropped``: the route's goal back, solved again
without the rows), so the constraint never costs a plan the step would have had. Once met,
minmax stays feasible with it for every disturbance of the box (:mod:`..rows.terminal`).
"""

from __future__ import annotations

import numpy as np

from ...model import POS, VEL
from ..step import StepData
from .solve import Solve


class TerminalGoal:
    """Makes the terminal constraint due at ``step`` when it applies (module docstring)."""

    def __init__(self, planner):
        self.planner = planner
        self.rows = planner.rows["terminal"]

    def run(self, step: StepData) -> None:
        """Set ``step.terminal`` to due and the goal to the set's centre, or leave both."""
        p, rows = self.planner, self.rows
        if not rows.available or not np.array_equal(p.x_ref[:2], p.setup.target):
            return
        centres = np.array([e.position for e in step.enemies], float).reshape(-1, 2)
        radii = np.array([e.radius for e in step.enemies], float)
        centre = rows.centre(p.setup.target, centres, radii)
        if not rows.within_reach(step.x[POS], step.x[VEL], centre):
            return
        p.x_ref[:2] = centre
        step.e0 = step.x - p.x_ref
        step.terminal, step.terminal_centre = "due", centre


class TerminalRelease:
    """Met, or dropped for this step and solved again without it (module docstring)."""

    def __init__(self, planner):
        self.planner = planner
        self.solve = Solve(planner)

    def run(self, step: StepData) -> None:
        """Mark a due constraint met or dropped; re-solve without it when dropped."""
        if step.terminal != "due":
            return
        if step.best is not None:
            step.terminal = "met"
            return
        p = self.planner
        step.terminal = "dropped"
        p.x_ref[:2] = p.setup.target  # the goal it was due at (TerminalGoal)
        step.e0 = step.x - p.x_ref
        step.problem, step.verdict = None, "infeasible"
        self.solve.run(step)
