"""Safety: fly the extracted plan only while an escape from where it leads is certified.

The filter of :mod:`..safety` checks the plan's states against every platform's reachable disc
(planning radius, top speed: any motion), with SAFETY_MARGIN_M plus the estimate's kappa sigma
at p_1 as margin. When it certifies no prefix of the plan, the step's plan becomes the
filter's escape (status ``escape``): the escape flown becomes the last plan (the next step
linearises about it) and the route flees. On with ``safety='reachable'``, or by default when
the planner has a route (``safety=None``); off otherwise (the thesis's planner).
"""

from __future__ import annotations

import numpy as np

from ...assumptions import SAFETY_MARGIN_M
from ...model import POS, UPREV
from ..apart import escape_apart
from ..plan import Plan
from ..safety import Escapes, Reach, SafetyFilter, escape_states
from ..step import StepData


class Safety:
    """Runs after :class:`.extract.Extract` on a solved plan (a fallback: :meth:`on_fallback`)."""

    def __init__(self, planner):
        self.planner = planner
        s = planner.setup
        filtered = s.safety == "reachable" or (s.safety is None and planner.route is not None)
        escapes = Escapes(s.speed_max, s.accel_max, s.speed_min, s.accel_normal_max,
                          s.accel_forward_max, s.wind, jerk_max=s.jerk_max, dt=s.dt,
                          lag=s.roll_lag_s or 0.0)  # the aircraft's envelope, rate and lag
        self.filter = SafetyFilter(s.dt, escapes) if filtered else None
        # (the planner's step time, the estimate) of the last step the filter checked
        self._checked: tuple[float, np.ndarray] | None = None

    def run(self, step: StepData) -> None:
        """Replace ``step.plan`` by the filter's escape when no prefix of it is certified."""
        if self.filter is None or not step.enemies or step.states is None:
            return
        states = step.states  # the steps the aircraft can fly: the plan it commits to
        envelope = self.planner.rows.get("envelope")
        if envelope is not None:
            states = states[:envelope.flyable(states) + 1]
        self.filter.apart = escape_apart(self.planner.rows.get("separation"))
        u = self.filter.check(states, step.x, *self._reach(step), self.planner.x_ref[:2])
        self._checked = (self.planner._time, step.x)
        if u is not None:
            step.plan = self._escape(step, u)

    def on_fallback(self, step: StepData, plan: Plan) -> Plan:
        """The fallback's ``plan``, or the filter's escape (status ``escape``) when it is on.

        A fallback (no solution) flies no certified plan: the filter's escape, or the rest of
        its last committed trajectory, is flown instead, so that an escape interrupted by
        unsolved steps is still the one certified (an aircraft's escape rolls in and out over
        many steps).
        """
        if self.filter is None or not step.enemies or not np.all(np.isfinite(step.x)):
            return plan
        self.filter.apart = escape_apart(self.planner.rows.get("separation"))
        u = self.filter.check(None, step.x, *self._reach(step), self.planner.x_ref[:2])
        self._checked = (self.planner._time, step.x)
        return self._escape(step, u)

    def committed_inputs(self, plan: Plan) -> np.ndarray:
        """The inputs (K, 2) m/s^2 to fly from now while no new command comes: the commitment.

        When the filter checked this step (``plan`` its plan): the committed trajectory's
        (:meth:`..safety.SafetyFilter.committed`: the certified prefix, then the escape until
        its turn is over; zero acceleration after it is its dash), the first ``plan.u``, the
        command sent. Else (no filter, no platforms, a step it did not check) ``plan.inputs``.
        A UAV whose planner falls silent then flies a trajectory certified against every
        platform's reachable disc instead of the plan's tail and a straight line.
        """
        if (self.filter is None or self._checked is None
                or self._checked[0] != self.planner._time):
            return plan.inputs
        states = self.filter.committed(self._checked[1])
        if states is None:
            return plan.inputs
        a = self.planner.setup.accel_max  # the escape's law, to the box's last bit (a gate)
        inputs = np.clip(states[1:, UPREV], -a, a)
        inputs[0] = plan.u
        return inputs

    def committed_path(self, plan: Plan) -> np.ndarray | None:
        """The positions (K+1, 2) m of the trajectory ``plan`` commits to, to its escape's end.

        When the filter checked this step (``plan`` its plan, accepted or its escape): the
        committed trajectory from the estimate (:meth:`..safety.SafetyFilter.committed`: the
        plan's certified prefix, or what is left of it, then the escape's turn; past it the
        dash goes on at its velocity), p_0 the estimate, at the planner's dt: what the UAV flies
        if it plans nothing more that is certified. The plan's own path is its first N steps
        only, and held at their last velocity it says nothing of the escape that follows (a
        turn of up to 2 speed_max / accel_max = 6 s, N dt = 2 s). None for a step the filter
        did not check (no filter, no platforms).
        """
        if (self.filter is None or self._checked is None
                or self._checked[0] != self.planner._time):
            return None
        states = self.filter.committed(self._checked[1])
        if states is None:
            return None
        path = states[:, POS].copy()
        path[0] = self._checked[1][POS]
        return path

    def _reach(self, step: StepData) -> tuple[Reach, float]:
        """The platforms' reachable discs now and the margin (m) the filter keeps from them."""
        enemies = step.enemies
        reach = Reach(np.array([e.position for e in enemies], float),
                      np.array([e.radius for e in enemies], float),
                      np.array([e.threat_speed for e in enemies], float))
        ranges = self.planner.rows["ranges"]
        est = ranges.estimation_bound(step.covariance, ranges.Tcov_first)
        return reach, SAFETY_MARGIN_M + float(est[0])

    def _escape(self, step: StepData, u: np.ndarray) -> Plan:
        """The plan of the filter's escape whose first command is ``u`` (2,) m/s^2."""
        p, x, s = self.planner, step.x, self.planner.setup
        tail = escape_states(x, self.filter.last.heading, s.dt, s.horizon, self.filter.escapes)
        tail[1, UPREV] = u
        p._tail, p._age = tail, 0
        if p.route is not None:
            p.route.alarm()
        return Plan(u=u, du=u - x[UPREV], path=tail[1:, POS], cost=np.nan, status="escape",
                    solve_ms=0.0, inputs=tail[1:, UPREV], solves=step.solves,
                    goal=p.x_ref[:2].copy(), route=p.steering.kind)
