"""Dash: while a certified dash through the target is flown, the plan is that dash itself.

The route takes a dash (:mod:`..lure`) only when it is certified against every platform's
**reachable disc**: the unicycle's turn to the target at accel_max, straight on to it, then an
escape from there. The MPC's own range rows predict the pursuers by their law with a reach
margin, and near the target they push its plan round it, so that the dash runs out. This stage
flies the dash instead of solving: the committed states are the dash aimed at the target from
the step's estimate (:func:`dash_states`) up to the step nearest it, and the safety stage checks
them as it checks every plan (:class:`.safety.Safety`: the states against the reachable discs,
then an escape from the last), so what the filter covers is unchanged; when it certifies none
of them, its escape is flown and the dash is over. The unicycle only (the lure's model).

In a fleet the dash is no part of the MPC's separation rows: it is flown only while it keeps
clear of every other UAV's plan as the rows would (:func:`dash_apart`); else the MPC plans the
step, with its rows. Nor is it part of the pacing rows (``arrival: together``): it is flown
only while the fleet does not pace the UAV (:attr:`..rows.pace.PaceRows.cap` None); a UAV
told to slow down or hold for the others' arrival waits for them and dashes in its slot.
"""

from __future__ import annotations

import numpy as np

from ...assumptions import FLEET_ESCAPE_LOOK_DT
from ...model import POS, UPREV
from ..apart import escape_apart
from ..plan import Plan
from ..safety import escape_states
from ..step import StepData
from .safety import Safety


def dash_states(x: np.ndarray, heading: np.ndarray, target: np.ndarray, dt: float,
                horizon: int, escapes) -> tuple[np.ndarray, int]:
    """The dash's states x_0..x_M (M+1, 6) [p, v, u] from x (6,) along ``heading`` (2,) unit.

    The unicycle's escape towards ``heading`` (:func:`..safety.escape_states`: accel_max
    towards speed_max ``heading``) until its velocity is reached, then straight on at it. M is
    at least ``horizon``; also returned is the step k <= M nearest the point of the line
    nearest ``target`` (2,) m (>= 1): where the dash arrives.
    """
    w = escapes.speed_max * np.asarray(heading, float)
    turn = int(np.ceil(np.hypot(*(w - x[2:4])) / (escapes.accel_max * dt))) + 1
    head = escape_states(x, heading, dt, turn, escapes)
    rest = max(float((np.asarray(target, float) - head[-1, POS]) @ w) / escapes.speed_max**2,
               0.0)  # s from the turn's end to the point nearest the target
    arrive = max(turn + int(round(rest / dt)), 1)
    extra = max(arrive, horizon) - turn
    if extra <= 0:
        return head, min(arrive, len(head) - 1)
    tail = np.repeat(head[-1:], extra, axis=0)
    tail[:, :2] += dt * np.arange(1, extra + 1)[:, None] * w
    tail[:, 2:4], tail[:, UPREV] = w, 0.0
    return np.vstack([head, tail]), arrive


def dash_apart(states: np.ndarray, arrive: int, dt: float, rows) -> bool:
    """Whether the dash ``states`` (M+1, 6) keeps clear of every other UAV of a fleet.

    Its positions up to ``arrive`` (every FLEET_ESCAPE_LOOK_DT between the steps of ``dt`` s),
    then on at its velocity there, scored as an escape is (:func:`..apart.escape_apart`: at
    least separation_m + the other's tube from its plan, until it has arrived): clear of every
    UAV. True outside a fleet (``rows`` None, or no other UAV).
    """
    apart = escape_apart(rows)
    if apart is None:
        return True
    samples = max(int(np.floor(arrive * dt / FLEET_ESCAPE_LOOK_DT + 1e-9)), 1)
    times = FLEET_ESCAPE_LOOK_DT * np.arange(1, samples + 1)
    grid = dt * np.arange(arrive + 1)
    pos = np.column_stack([np.interp(times, grid, states[:arrive + 1, i]) for i in (0, 1)])
    level, _ = apart(pos[None], states[arrive, 2:4][None], times)
    return bool(level[0] == 2)


def fly_dash(planner, step: StepData, states: np.ndarray, end: int, safety: Safety) -> None:
    """End ``step`` with the dash ``states`` (M+1, 6) as its plan (status ``dash``).

    The states x_0..x_end are the committed trajectory (the filter's escape starts from x_end),
    checked by the ``safety`` stage as every plan is; the planner's next step linearises about
    the first horizon + 1 of them.
    """
    p, s = planner, planner.setup
    p._tail, p._age = states[:s.horizon + 1], 0
    u = states[1, UPREV]
    step.states = states[:end + 1]
    step.plan = Plan(u=u, du=u - step.x[UPREV], path=states[1:s.horizon + 1, POS], cost=np.nan,
                     status="dash", solve_ms=0.0, inputs=states[1:s.horizon + 1, UPREV],
                     goal=p.x_ref[:2].copy(), route=p.steering.kind)
    safety.run(step)
    step.end(step.plan)


class Dash:
    """Runs first: flies the route's certified dash (:meth:`..route.Route.dash_heading`)."""

    def __init__(self, planner):
        self.planner = planner

    def run(self, step: StepData) -> None:
        """End the step with the dash's plan, checked by the safety stage, while one is flown."""
        p = self.planner
        route, s = p.route, p.setup
        heading = None if route is None or not step.enemies else route.dash_heading(step.x[POS])
        safety = next((stage for stage in p.stages if isinstance(stage, Safety)), None)
        pace = p.rows.get("pace")
        if (heading is None or safety is None or safety.filter is None
                or safety.filter.escapes.arc or not np.all(np.isfinite(step.x))
                or (pace is not None and pace.cap is not None)):
            return
        states, arrive = dash_states(step.x, heading, route.target, s.dt, s.horizon,
                                     safety.filter.escapes)
        if not dash_apart(states, arrive, s.dt, p.rows.get("separation")):
            return
        fly_dash(p, step, states, arrive, safety)
