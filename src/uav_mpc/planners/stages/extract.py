"""Extract: the step's plan from its best solution, or the fallback when there is none.

The command is u_0 of the predicted states x_0..x_N, clipped to the acceleration limit (the
solver's tolerance may overshoot it by ~1e-7). No solution, a non-finite cost, command or
state (numbers that overflowed) all give the fallback (:mod:`..fallback`), or, with the safety
filter on, its escape (:meth:`.safety.Safety.on_fallback`).
"""

from __future__ import annotations

import numpy as np

from ...model import POS, UPREV
from ..plan import Plan
from ..step import StepData
from .safety import Safety


class Extract:
    """Sets ``step.plan`` and ``step.states``; the solved plan becomes the fallback's tail."""

    def __init__(self, planner):
        self.planner = planner

    def _fallback(self, step: StepData) -> Plan:
        """The fallback of the step, or the safety filter's escape when the filter is on."""
        plan = self.planner._fallback(step.x, step.e0, step.t0)
        for stage in self.planner.stages:
            if isinstance(stage, Safety):
                plan = stage.on_fallback(step, plan)
        return plan

    def run(self, step: StepData) -> None:
        """The plan of ``step.best``; status relaxed, deadline or optimal."""
        p = self.planner
        if step.best is None:  # the relaxation failed too
            step.end(self._fallback(step))
            return
        res, cost = step.best
        if res.x is None or not np.isfinite(cost):  # no solution, or numbers that overflowed
            step.end(self._fallback(step))
            return
        states = p._states(step.e0, res.x)
        a = p.setup.accel_max
        u = np.clip(states[1, UPREV], -a, a)
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(states))):
            step.end(self._fallback(step))
            return
        p._tail, p._age = states, 0
        if step.relaxed and p.route is not None:
            p.route.alarm()  # no plan kept out: turn away from the pursuers for a while
        status = "relaxed" if step.relaxed else "deadline" if step.cut else "optimal"
        step.states = states
        step.plan = Plan(u=u, du=u - step.x[UPREV], path=states[1:, POS], cost=cost,
                         status=status, solve_ms=0.0, slack=res.slack, v=res.x,
                         inputs=states[1:, UPREV], solves=step.solves, goal=p.x_ref[:2].copy(),
                         route=p.steering.kind, terminal=step.terminal,
                         terminal_centre=step.terminal_centre)
